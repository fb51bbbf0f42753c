"""The typed description of a linear stochastic system that models hand to the engine."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks
from .._config import DTYPE


class LinearSystem(NamedTuple):
    """z' = F z + w, w white with density Q_c, z(0) ~ N(0, P0), split into independent
    source groups whose covariances add (the error budget). SI units throughout.

    Attributes:
        F: (N, N) system matrix [1/s]: the navigation error states first, then the
            sensor-error states that drive them.
        groups: ``{name: (P0 (N, N), Q_c (N, N))}`` per independent source group.
        scale: (N,) diagonal scaling d to well-conditioned coordinates (d z is O(1) rad for
            the errors of interest); the engine works on d F / d and un-scales its outputs.
        n_out: the first ``n_out`` states are the outputs (navigation errors).
        outputs: their names.
    """

    F: np.ndarray
    groups: dict[str, tuple[np.ndarray, np.ndarray]]
    scale: np.ndarray
    n_out: int
    outputs: tuple[str, ...]

    def scaled(self) -> tuple[np.ndarray, tuple[str, ...], np.ndarray, np.ndarray]:
        """(d F / d, group names, scaled P0s (G, N, N), scaled Q_cs (G, N, N)) in NumPy."""
        d = np.asarray(self.scale, dtype=float)
        names = tuple(self.groups)
        fs = d[:, None] * self.F / d[None, :]
        p0s = np.stack([d[:, None] * self.groups[g][0] * d[None, :] for g in names])
        qcs = np.stack([d[:, None] * self.groups[g][1] * d[None, :] for g in names])
        return fs, names, p0s, qcs


def skew(w):
    """[w x]: (..., 3) -> (..., 3, 3) cross-product matrices (JAX or NumPy input)."""
    w = jnp.asarray(w)
    z = jnp.zeros_like(w[..., 0])
    return jnp.stack(
        [
            jnp.stack([z, -w[..., 2], w[..., 1]], -1),
            jnp.stack([w[..., 2], z, -w[..., 0]], -1),
            jnp.stack([-w[..., 1], w[..., 0], z], -1),
        ],
        -2,
    )


def as_f64(tree):
    """Leaves as float64: NumPy for concrete values (cheapest to hand to a jitted function),
    dtype-cast tracers otherwise. Python floats would be weakly typed and cost a second
    compilation."""

    def cast(x):
        arr = _checks.concrete(x)
        return jnp.asarray(x, DTYPE) if arr is None else arr.astype(np.float64, copy=False)

    return jax.tree.map(cast, tree)
