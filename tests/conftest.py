"""Test configuration: float64 on, strict dtype promotion, shared grids."""

import jax
import numpy as np
import pytest

import inspro  # noqa: F401  (turns on float64)

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")


@pytest.fixture(scope="session")
def rng():
    return np.random.default_rng(20261213)
