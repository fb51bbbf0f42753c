"""Exact discretisation of a linear system with white process noise (Van Loan 1978).

For z' = F z + w with E[w(t) w(s)^T] = Q_c delta(t - s), over a step dt:

    expm([[-F, Q_c], [0, F^T]] dt) = [[., Phi^-1 Q_d], [0, Phi^T]],
    Phi = exp(F dt),  Q_d = int_0^dt exp(F s) Q_c exp(F s)^T ds.

Reference: C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE
Trans. AC-23(3), 1978.
"""

from __future__ import annotations

import math

import jax.numpy as jnp

from .._config import DTYPE
from .series import expm


def van_loan(f, qc, dt, doublings: int = 0):
    """(Phi, Q_d) over ``dt`` [s] for F (N, N) [1/s] and Q_c (N, N). The Van Loan block holds
    exp(-F h): for a fast mode (a short Gauss-Markov time) it overflows the cancellation, so
    it is evaluated on h = dt / 2^k with ||F|| h <= 1/2 and doubled back:
    Q_2h = Phi_h Q_h Phi_h^T + Q_h, Phi_2h = Phi_h^2. Pure JAX (jit / vmap over dt)."""
    n = f.shape[0]
    h = dt / (2.0**doublings)
    m = jnp.zeros((2 * n, 2 * n), DTYPE)
    m = m.at[:n, :n].set(-f).at[:n, n:].set(qc).at[n:, n:].set(f.T)
    e = expm(m * h)
    phi = e[n:, n:].T
    q = phi @ e[:n, n:]
    for _ in range(doublings):
        q = phi @ q @ phi.T + q
        phi = phi @ phi
    return phi, 0.5 * (q + q.T)


def doublings(norm_f: float, dt: float) -> int:
    """How many halvings bring ||F||_1 dt to <= 1/2 (the ``doublings`` of :func:`van_loan`)."""
    x = norm_f * max(dt, 0.0)
    return 0 if x <= 0.5 else math.ceil(math.log2(x / 0.5))
