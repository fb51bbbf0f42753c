"""Test configuration: float64 on, strict dtype promotion, shared grids, and one persistent
JAX compilation cache for the whole run (the xdist workers, the notebook kernels and the CLI
subprocesses compile many of the same programs; the cache starts empty on a clean clone)."""

import json
import os
import pathlib
import subprocess
import sys

_CACHE = pathlib.Path(__file__).resolve().parent.parent / ".pytest_cache" / "jax-cache"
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


@pytest.fixture(scope="session")
def rng():
    return np.random.default_rng(20261213)


def _on_four_host_devices(code: str) -> dict:
    """Run ``code`` in a fresh interpreter with 4 host devices (XLA's flag must be set before
    JAX starts) and return the JSON object its last printed line holds."""
    env = {
        "XLA_FLAGS": "--xla_force_host_platform_device_count=4",
        "JAX_PLATFORMS": "cpu",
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
