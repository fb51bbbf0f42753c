"""Test configuration: float64 on, strict dtype promotion, shared grids, and one persistent
JAX compilation cache for the whole run (the xdist workers, the notebook kernels and the CLI
subprocesses compile many of the same programs; the cache starts empty on a clean clone)."""

import os
import pathlib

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
