"""Output grids and exact zero-order-hold propagation of augmented linear systems z' = M z.

Every model of inspro is linear with constant (or piecewise-constant) inputs carried as extra
states of zero derivative, so the transition over a step of length dt is exp(M dt): exact for
any dt. Two schemes, both driven by ``lax.scan``:

- uniform grid, constant M: powers Phi^0..Phi^(B-1) of the one-step transition are formed by
  doubling, the output at B consecutive times is one batched product with the state at the
  start of the block, and ``lax.scan`` carries the state from block to block with the exact
  block transition exp(M B dt). Cost per step: one small matrix-vector product, no per-step
  loop overhead beyond 1/B of a scan iteration.
- any grid or piecewise-constant M: one transition per interval, exp(M_k dt_k) computed
  vectorised (``vmap``), then scanned.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .._config import DTYPE
from .series import expm


class Grid(NamedTuple):
    """Static description of the output grid (hashable: a jit static argument)."""

    uniform: bool
    n: int
    block: int
    scalar: bool


def grid_for(t: np.ndarray | None, shape: tuple[int, ...]) -> tuple[Grid, tuple]:
    """Choose the scheme for output times ``t`` (None when traced); returns the static grid
    and its dynamic parameters: ``(t0, dt)`` for a uniform grid, ``(t,)`` otherwise."""
    n = 1 if len(shape) == 0 else shape[0]
    scalar = len(shape) == 0
    if t is not None and n >= 2:
        flat = np.atleast_1d(t).astype(np.float64)
        dt = (flat[-1] - flat[0]) / (n - 1)
        ideal = flat[0] + dt * np.arange(n)
        if np.max(np.abs(flat - ideal)) <= 1e-12 * max(abs(flat[-1]), dt):
            block = max(1, min(n, math.isqrt(n - 1) + 1))
            return Grid(True, n, block, scalar), (np.float64(flat[0]), np.float64(dt))
    times = np.zeros(n) if t is None else np.reshape(np.asarray(t, np.float64), (n,))
    return Grid(False, n, 0, scalar), (times,)


def powers(phi, count: int):
    """phi^0 .. phi^(count-1) stacked, by doubling (log2(count) batched products)."""
    out = jnp.eye(phi.shape[0], dtype=phi.dtype)[None]
    step = phi
    while out.shape[0] < count:
        out = jnp.concatenate([out, out @ step], axis=0)
        step = step @ step
    return out[:count]


def scan_uniform(m, z0, t0, dt, grid: Grid, n_out: int):
    """Outputs z[:n_out] at t0 + k dt (k < n) for initial states z0 (b, N) at t = 0.

    Returns (n, b, n_out)."""
    start = z0 @ expm(m * t0).T
    pw = powers(expm(m * dt), grid.block)[:, :n_out, :]  # only the output rows
    phi_block = expm(m * (dt * grid.block))
    n_blocks = -(-grid.n // grid.block)

    def step(z, _):
        return z @ phi_block.T, jnp.einsum("kij,bj->kbi", pw, z)

    _, out = lax.scan(step, start, None, length=n_blocks)
    return out.reshape((n_blocks * grid.block, *out.shape[2:]))[: grid.n]


def interval_lengths(t):
    """dt_k = t_k - t_{k-1} with t_{-1} = 0 (the errors start at t = 0)."""
    t = jnp.asarray(t, DTYPE)
    return jnp.diff(t, prepend=jnp.zeros((1,), t.dtype))


def scan_intervals(ms, z0, dts, n_out: int):
    """Outputs z[:n_out] after each interval: ``ms`` (N, N) constant or (n, N, N) one per
    interval, ``dts`` (n,) interval lengths, ``z0`` (b, N). Returns (n, b, n_out)."""
    if ms.ndim == 2:
        phis = jax.vmap(lambda d: expm(ms * d))(dts)
    else:
        phis = jax.vmap(lambda m, d: expm(m * d))(ms, dts)

    def step(z, phi):
        z = z @ phi.T
        return z, z[:, :n_out]

    _, out = lax.scan(step, z0, phis, unroll=8)
    return out


def propagate_outputs(m, z0, tparams, grid: Grid, n_out: int):
    """The first ``n_out`` states at the grid's times for initial states z0 (b, N): the
    blocked scheme on a uniform grid (constant ``m`` (N, N)), one transition per interval
    otherwise (``m`` (N, N) or (n, N, N)). Returns (n, b, n_out)."""
    if grid.uniform:
        return scan_uniform(m, z0, tparams[0], tparams[1], grid, n_out)
    return scan_intervals(m, z0, interval_lengths(tparams[0]), n_out)


def grid_indices(t: np.ndarray, times: np.ndarray, rtol: float = 1e-9) -> np.ndarray | None:
    """Indices of ``times`` in the increasing grid ``t`` when every one is a grid point
    (within ``rtol`` of the grid's span), else None: values wanted at times the grid already
    holds are read from it instead of propagating again."""
    t = np.asarray(t, dtype=float)
    times = np.asarray(times, dtype=float)
    idx = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    lower = np.clip(idx - 1, 0, len(t) - 1)
    idx = np.where(np.abs(t[lower] - times) < np.abs(t[idx] - times), lower, idx)
    tol = rtol * max(float(t[-1] - t[0]), 1.0)
    return idx if bool(np.all(np.abs(t[idx] - times) <= tol)) else None
