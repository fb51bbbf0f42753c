"""Exact discrete-time simulation of a linear system driven by white noise, in blocks.

z_{k+1} = Phi z_k + L w_k with Q_d = L L^T (Van Loan) is exact in distribution at any step;
:func:`block_matrix` applies K such steps as one matrix product (BLAS-3 instead of K
BLAS-2 products), :func:`psd_factor` gives L on Q_d's numerical rank (the Cholesky factor:
unique, so the samples do not depend on the machine's LAPACK).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

# a state fixed by those before it has a pivot of round-off (exactly 0 for the noise-free
# states of the examples' Q_d, measured); the others' were >= 0.25 of their variance
_RANK_TOL = 1e-10


def block_matrix(phi, lq, horiz: int, k: int):
    """The exact K-step map of z_{j+1} = Phi z_j + L w_j as one matrix (NumPy, float64).

    Rows: the state z (N) then the K noise vectors w_0 .. w_(K-1) (m each); columns: the
    horizontal output o at step j+1 (index o K + j, for j < K), then the state after K steps:
        e_o(j + 1) = [Phi^(j+1) z]_o + sum_(i <= j) [Phi^(j-i) L w_i]_o,
        z_K = Phi^K z + sum_i Phi^(K-1-i) L w_i.
    One product per block replaces K small sequential ones (BLAS-3 instead of BLAS-2)."""
    n, m = lq.shape
    pw = [np.eye(n)]
    for _ in range(k):
        pw.append(phi @ pw[-1])
    mat = np.zeros((n + k * m, horiz * k + n))
    for j in range(k):
        for o in range(horiz):
            mat[:n, o * k + j] = pw[j + 1][o, :]
            for i in range(j + 1):
                mat[n + i * m : n + (i + 1) * m, o * k + j] = (pw[j - i] @ lq)[o, :]
    mat[:n, horiz * k :] = pw[k].T
    for i in range(k):
        mat[n + i * m : n + (i + 1) * m, horiz * k :] = (pw[k - 1 - i] @ lq).T
    return mat


def cholesky_factor(m, rank_tol: float = _RANK_TOL) -> jax.Array:
    r"""The Cholesky factor of a symmetric positive semi-definite m (n, n): L lower
    triangular with a non-negative diagonal and L L^T = m (JAX: jit, vmap).

    Computed in the fixed state order, with no pivoting: state k gets a column only where
    its variance given the states before it (the pivot) exceeds ``rank_tol`` x its own
    variance m_kk (a scale-free test: a state that receives no noise, or is fixed by the
    states before it, gets a zero column). Unlike an eigen-factor V sqrt(W), which is
    unique only up to an orthogonal mix of a degenerate eigenvalue's vectors (three
    identical gyro axes make one), L is unique and continuous in m, so the same m gives the
    same factor to round-off on every CPU and LAPACK kernel: the samples a Monte Carlo
    draws with it do not depend on the machine.
    """
    m = 0.5 * (m + jnp.swapaxes(m, -1, -2))
    n = m.shape[-1]
    rows = jnp.arange(n)
    own = jnp.diagonal(m)

    def column(k, carry):
        a, lower = carry
        pivot = a[k, k]
        keep = pivot > rank_tol * own[k]
        col = jnp.where(keep & (rows >= k), a[:, k] / jnp.sqrt(jnp.where(keep, pivot, 1.0)), 0.0)
        return a - jnp.outer(col, col), lower.at[:, k].set(col)

    _, lower = jax.lax.fori_loop(0, n, column, (m, jnp.zeros_like(m)))
    return lower


_cholesky_jit = jax.jit(cholesky_factor)


def psd_factor(m, *, reduced: bool = False) -> np.ndarray:
    """:func:`cholesky_factor` of m (NumPy, float64), n x n; with ``reduced`` only its
    non-zero columns (n x rank: a process noise Q_d has rank < n because the random-constant
    states receive none)."""
    lower = np.asarray(_cholesky_jit(jnp.asarray(m, jnp.float64)))
    return lower[:, np.diagonal(lower) > 0] if reduced else lower
