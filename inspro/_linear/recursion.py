r"""Covariance of a linear stochastic system, source group by source group.

For each independent group (P0, Q_c) of a :class:`~.system.LinearSystem` the recursion
P_{k+1} = Phi_k P_k Phi_k^T + Q_d,k (exact Phi, Q_d from :func:`~.van_loan.van_loan`) gives
that group's covariance; the groups' covariances add to the total (the error budget).

- Random-constant groups (no process noise) need no recursion: with P0 = L L^T (diagonal),
  P(t) = (R(t) L)(R(t) L)^T where R(t) are the output rows of the transition, i.e. the
  deterministic responses to the columns of L (exact, one batched propagation for all).
- Noisy groups on a uniform grid with constant dynamics: with Phi^m and
  S_m = sum_{i<m} Phi^i Q_d Phi^iT precomputed for m < B, the outputs at the B times of a
  block are one batched product, and ``lax.scan`` carries the full covariance from block to
  block. On any other grid: one (Phi, Q_d) per interval, vectorised, then scanned.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .. import _programs
from .._config import DTYPE
from .propagation import Grid, grid_for, interval_lengths, powers, propagate_outputs
from .system import LinearSystem
from .van_loan import doublings, van_loan


def _cov_uniform(f, p0, qc, t0, dt, grid: Grid, n_out: int, k0: int, k1: int):
    """Blocked recursion for one group on a uniform grid. Returns (T, o, o) scaled."""
    phi0, q0 = van_loan(f, qc, t0, k0)
    start = phi0 @ p0 @ phi0.T + q0
    phi, qd = van_loan(f, qc, dt, k1)
    pw = powers(phi, grid.block)  # (B, N, N)

    def acc(s, p):
        return s + p @ qd @ p.T, s

    s_end, s_m = lax.scan(acc, jnp.zeros_like(qd), pw)  # S_m, m < B; S_B
    phi_b = pw[-1] @ phi
    rows = pw[:, :n_out, :]
    s_out = s_m[:, :n_out, :n_out]
    n_blocks = -(-grid.n // grid.block)

    def step(p, _):
        out = (rows @ p) @ jnp.swapaxes(rows, 1, 2) + s_out
        return phi_b @ p @ phi_b.T + s_end, out

    _, out = lax.scan(step, start, None, length=n_blocks)
    return out.reshape((n_blocks * grid.block, n_out, n_out))[: grid.n]


def _cov_intervals(f, p0, qc, t, n_out: int, k1: int):
    """One (Phi, Q_d) per interval (t_{-1} = 0), scanned. Returns (T, o, o) scaled."""
    dts = interval_lengths(t)
    phis, qds = jax.vmap(lambda d: van_loan(f, qc, d, k1))(dts)

    def step(p, pq):
        phi, qd = pq
        p = phi @ p @ phi.T + qd
        return p, p[:n_out, :n_out]

    _, out = lax.scan(step, p0, (phis, qds))
    return out


def _noisy_group(f, p0, qc, tparams, inv_d, grid: Grid, n_out: int, k0: int, k1: int):
    if grid.uniform:
        out = _cov_uniform(f, p0, qc, tparams[0], tparams[1], grid, n_out, k0, k1)
    else:
        out = _cov_intervals(f, p0, qc, tparams[0], n_out, k1)
    return out * inv_d[:, None] * inv_d[None, :]


# Groups are looped over in Python, not vmapped: a vmap of this scan over groups hung
# intermittently in XLA's CPU runtime (jax 0.10.2), so each group is its own call of the one
# compiled function.
_noisy_jit = jax.jit(_noisy_group, static_argnames=("grid", "n_out", "k0", "k1"))


def noisy_group_covariance(fs, p0, qc, tparams, inv_d, grid: Grid, n_out: int, k0: int, k1: int):
    """One noisy source group in scaled coordinates: F, P0, Q_c (N, N), the grid's parameters,
    1/d of the outputs (o,) and the Van Loan doublings of the first and later steps ->
    (T, o, o) output covariance [SI] (jitted)."""
    return _programs.call_jitted(  # the CLI keeps it (a repeat command skips tracing it)
        "noisy-group", _noisy_group, _noisy_jit, (fs, p0, qc, tparams, inv_d),
        grid=grid, n_out=n_out, k0=k0, k1=k1,
    )  # fmt: skip


def _outer(y, inv_d, spans):
    """Covariance (G, T, o, o) [SI] of random-constant groups from the responses y (T, r, o)
    to their one-sigma columns; group g owns the columns spans[g] = (start, stop). Summed
    column by column (a few fused products; a one-hot einsum was 5x slower on a CPU)."""
    ys = y * inv_d
    out = []
    for a, b in spans:
        acc = ys[:, a, :, None] * ys[:, a, None, :]
        for r in range(a + 1, b):
            acc = acc + ys[:, r, :, None] * ys[:, r, None, :]
        out.append(acc)
    return jnp.stack(out)


_outer_jit = jax.jit(_outer, static_argnames=("spans",))
_responses_jit = jax.jit(propagate_outputs, static_argnames=("grid", "n_out"))


def responses(m, z0, tparams, grid: Grid, n_out: int):
    """Jitted :func:`~.propagation.propagate_outputs`: (T, b, n_out) responses to z0 (b, N)
    (kept by the CLI, :mod:`inspro._programs`)."""
    return _programs.call_jitted(
        "responses", propagate_outputs, _responses_jit, (m, z0, tparams), grid=grid, n_out=n_out
    )


def constant_group_covariances(fs, p0s, tparams, grid: Grid, inv_d):
    """Covariances (G, T, o, o) [SI] of random-constant groups (diagonal scaled P0s (G, N, N))
    from one batched propagation of their one-sigma columns."""
    cols: list[np.ndarray] = []
    spans: list[tuple[int, int]] = []
    for p0 in p0s:
        diag = np.diag(p0)
        start = len(cols)
        for j in np.flatnonzero(diag > 0):
            col = np.zeros(len(diag))
            col[j] = math.sqrt(diag[j])
            cols.append(col)
        spans.append((start, len(cols)))
    n_out = int(inv_d.shape[0])
    # float64 NumPy with its dtype: a transfer (without it JAX compiles a `stage` program)
    y = responses(jnp.asarray(fs, DTYPE), jnp.asarray(np.array(cols), DTYPE), tparams, grid, n_out)
    return _programs.call_jitted("outer", _outer, _outer_jit, (y, inv_d), spans=tuple(spans))


def source_covariances(system: LinearSystem, t: np.ndarray) -> dict[str, np.ndarray]:
    """``{group: (T, o, o)}`` output covariance [SI] of each source group at the times ``t``
    [s] (concrete, strictly increasing, t[0] >= 0; exact at any step). They add to the total.

    Calls are dispatched for every group first (JAX runs them asynchronously) and collected
    after."""
    fs, names, p0s, qcs = system.scaled()
    d = np.asarray(system.scale, dtype=float)
    n_out = system.n_out
    grid, tparams = grid_for(t, np.shape(t))
    const = [i for i in range(len(names)) if not np.any(qcs[i])]
    noisy = [i for i in range(len(names)) if i not in const]
    t_len = 1 if grid.scalar else grid.n
    inv_d = jnp.asarray(1.0 / d[:n_out], DTYPE)
    pending = []
    if const:
        pc = constant_group_covariances(fs, p0s[const], tparams, grid, inv_d)
        pending += [(i, (pc, k)) for k, i in enumerate(const)]  # indexed once collected
    if noisy:
        norm_f = float(np.linalg.norm(fs, 1))
        flat = np.atleast_1d(t)
        steps = np.diff(np.concatenate([[0.0], flat]))
        k0 = doublings(norm_f, float(flat[0]))
        k1 = doublings(norm_f, float(steps[1:].max()) if steps.size > 1 else float(steps[0]))
        k1 = max(k1, k0) if not grid.uniform else k1
        for i in noisy:
            res = noisy_group_covariance(
                jnp.asarray(fs, DTYPE), jnp.asarray(p0s[i], DTYPE), jnp.asarray(qcs[i], DTYPE),
                tparams, inv_d, grid, n_out, k0, k1,
            )  # fmt: skip
            pending.append((i, res.reshape((t_len, n_out, n_out))))

    def collected(p):  # a constant group's block of the batch, cut in NumPy (no program)
        return np.asarray(p[0])[p[1]] if isinstance(p, tuple) else np.asarray(p)

    return {names[i]: collected(p) for i, p in sorted(pending, key=lambda x: x[0])}
