"""Test configuration: float64 on, strict dtype promotion, shared grids, and one persistent
JAX compilation cache for the whole run (the xdist workers, the notebook kernels and the CLI
subprocesses compile many of the same programs; the cache starts empty on a clean clone)."""

import importlib.metadata
import json
import os
import pathlib
import subprocess
import sys

_ROOT = pathlib.Path(__file__).resolve().parent.parent
_CACHE = _ROOT / ".pytest_cache" / "jax-cache"

# The suite's XLA compiler settings: most of its time is XLA compiling (hundreds of small
# programs, each run once or twice), so it compiles the way a debug build does: XLA's older
# elemental emitters instead of the fusion emitters (-44 % compile time, the same run time)
# and LLVM at -O0 (another -55 %, programs ~1.5x slower). The numbers are the product's to
# round-off (test_reproducible.py compares a seeded run against the default compiler at
# 1e-7; the goldens hold every number to its printed digit), and each program as one LLVM
# module instead of parallel parts (on 2 cores the split costs more than it saves: -8 % of
# the compile time, measured on the aided runs and their gradients). Only for the jaxlib
# series the flags were checked on: XLA aborts on a flag it does not know.
# INSPRO_TEST_XLA_FLAGS="" runs the suite with XLA's default compiler.
SUITE_XLA_FLAGS = os.environ.setdefault(
    "INSPRO_TEST_XLA_FLAGS",
    "--xla_cpu_use_fusion_emitters=false --xla_backend_optimization_level=0"
    " --xla_cpu_parallel_codegen_split_count=1"
    if importlib.metadata.version("jaxlib").split(".")[:2] == ["0", "10"]
    else "",
)
if SUITE_XLA_FLAGS and SUITE_XLA_FLAGS not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} {SUITE_XLA_FLAGS}".strip()
for _name, _value in (
    ("JAX_COMPILATION_CACHE_DIR", str(_CACHE)),
    ("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0"),
    ("JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES", "0"),
):
    os.environ.setdefault(_name, _value)  # inherited by subprocesses and notebook kernels

import jax  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import inspro  # noqa: E402, F401  (turns on float64)

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")
jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


# The longest tests first (a notebook's kernel, a module's doctests that design or tune, the
# tuning and the seeded runs in subprocesses), so that the two workers finish together
# rather than one running the last long test alone.
_FIRST = ("test_notebooks.py", "inspro", "test_tune.py", "test_reproducible.py", "test_docs.py")


def _rank(item) -> int:
    rel = item.path.resolve().relative_to(_ROOT).parts
    key = "inspro" if rel[0] == "inspro" else rel[-1]
    return _FIRST.index(key) if key in _FIRST else len(_FIRST)


def pytest_collection_modifyitems(items):
    items.sort(key=_rank)  # stable: the order within each rank stays the collection's


@pytest.fixture(scope="session")
def rng():
    return np.random.default_rng(20261213)


def _on_four_host_devices(code: str) -> dict:
    """Run ``code`` in a fresh interpreter with 4 host devices (XLA's flag must be set before
    JAX starts) and return the JSON object its last printed line holds."""
    env = {
        "XLA_FLAGS": f"--xla_force_host_platform_device_count=4 {SUITE_XLA_FLAGS}".strip(),
        "JAX_PLATFORMS": "cpu",
        "JAX_COMPILATION_CACHE_DIR": os.environ["JAX_COMPILATION_CACHE_DIR"],
        "PATH": "/usr/bin:/bin",
    }
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="session")
def on_four_host_devices():
    return _on_four_host_devices
