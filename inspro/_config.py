"""float64 everywhere.

Position errors of metres on an Earth radius of 6.4e6 m lose every significant digit in
float32, so inspro turns on JAX's 64-bit mode when it is imported, and every public entry
point re-asserts it (a caller who switched it off after importing inspro gets it back,
with a warning, rather than silently wrong numbers).
"""

from __future__ import annotations

import warnings

import jax
import jax.numpy as jnp

jax.config.update("jax_enable_x64", True)

DTYPE = jnp.float64


def ensure_x64() -> None:
    """Re-enable float64 if the caller switched it off after importing inspro."""
    if not jax.config.read("jax_enable_x64"):
        warnings.warn(
            "jax_enable_x64 was switched off after importing inspro; inspro computes in "
            "float64 and has switched it back on.",
            RuntimeWarning,
            stacklevel=3,
        )
        jax.config.update("jax_enable_x64", True)
