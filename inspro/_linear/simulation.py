"""Exact discrete-time simulation of a linear system driven by white noise, in blocks.

z_{k+1} = Phi z_k + L w_k with Q_d = L L^T (Van Loan) is exact in distribution at any step;
:func:`block_matrix` applies K such steps as one matrix product (BLAS-3 instead of K
BLAS-2 products), :func:`psd_factor` gives L on Q_d's numerical rank.
"""

from __future__ import annotations

import numpy as np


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


def psd_factor(m, rank_tol: float | None = None):
    """A factor L with L L^T = m (symmetric PSD). With ``rank_tol``, only the eigen-directions
    above rank_tol x the largest eigenvalue are kept (the numerical rank: a process noise Q_d
    has rank < N because the random-constant states receive none)."""
    w, v = np.linalg.eigh(0.5 * (m + m.T))
    w = np.clip(w, 0.0, None)
    if rank_tol is not None:
        keep = w > rank_tol * max(float(w.max()), 1e-300)
        v, w = v[:, keep], w[keep]
    return v * np.sqrt(w)[None, :]
