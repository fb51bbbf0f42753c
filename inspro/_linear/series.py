r"""Exact discretisation by series, batched over steps and source groups.

For the short steps of an IMU (||F dt|| small in scaled coordinates) the transition and the
process noise of every source group are sums of rapidly converging series:

    Phi = sum_k (F h)^k / k!,
    Q_d = sum_k h^(k+1) / (k+1)! L_k,   L_0 = Q_c,  L_k = F L_(k-1) + L_(k-1) F^T,

(the Taylor series of Van Loan's block exponential), evaluated on h = dt / 2^s with
x = ||F h||_1 <= 1/8 and doubled back, Phi_2h = Phi_h^2, Q_2h = Phi_h Q_h Phi_h^T + Q_h. The
series stops at the first order N with x^(N+1) / (N+1)! <= 1e-18 (14 terms at x = 1/8, 5 for
an IMU step of 1 s, where x ~ 1e-3 in scaled coordinates): as exact as an ``expm`` in
float64, at the cost of a few matrix products per group instead of a 2N x 2N exponential
per group (Moler & Van Loan, "Nineteen dubious ways to compute the exponential of a matrix",
SIAM Review 45(1), 2003, method 3 with scaling and squaring).
"""

from __future__ import annotations

import math

import jax.numpy as jnp
from jax import lax

_NORM = 0.125
_TOL = 1e-18


def series_plan(norm_f: float, dt: float) -> tuple[int, int]:
    """(squarings s, order N): halvings that bring x = ||F||_1 dt / 2^s to <= 1/8, and the
    first order with x^(N+1) / (N+1)! <= 1e-18 (at least 2)."""
    x = norm_f * max(dt, 0.0)
    s = 0 if x <= _NORM else math.ceil(math.log2(x / _NORM))
    x = x / 2.0**s
    order, term = 1, x
    while order < 2 or term * x / (order + 1) > _TOL:
        order += 1
        term = term * x / order
    return s, order


def discretize_series(f, qcs, dt, squarings: int, order: int):
    """(Phi (N, N), Q_d (G, N, N)) over ``dt`` for F (N, N) and the groups' Q_c (G, N, N);
    F may be one per group (G, N, N), Phi then too. Pure JAX (vmap over steps);
    ``squarings`` and ``order`` static (:func:`series_plan`)."""
    n = f.shape[-1]
    h = dt / (2.0**squarings)
    eye = jnp.eye(n, dtype=f.dtype)
    fh = f * h
    phi, term = eye, eye
    lk, qd = qcs, qcs * h
    coef = h
    for k in range(1, order + 1):
        term = term @ fh / k
        phi = phi + term
        lk = f @ lk + jnp.swapaxes(f @ lk, -1, -2)  # F L + L F^T (L symmetric)
        coef = coef * h / (k + 1)
        qd = qd + coef * lk
    for _ in range(squarings):
        qd = phi @ qd @ jnp.swapaxes(phi, -1, -2) + qd
        phi = phi @ phi
    return phi, 0.5 * (qd + jnp.swapaxes(qd, -1, -2))


#: Squarings :func:`expm` can apply: ||A||_1 up to 2^60 / 8.
_MAX_SQUARINGS = 60
#: Taylor order of :func:`expm` at ||A / 2^s||_1 <= 1/8: the first dropped term is below
#: 0.125^13 / 13! ~ 8e-22 of the sum, far under float64's resolution.
_EXPM_ORDER = 12


def expm(a):
    """exp(A) of a (N, N) matrix (or a batch (..., N, N)) by Taylor series and squaring, with
    the scaling chosen from the traced ||A||_1 (x = ||A||_1 / 2^s <= 1/8, order 12, relative
    truncation below 1e-21). Unlike ``jax.scipy.linalg.expm`` it needs no LU solve (and so no
    LAPACK call, whose lowering imports SciPy: ~0.3 s of a command's start-up) and no
    ``lax.cond``; the squarings are a fixed-length masked ``lax.scan``, so it stays
    differentiable forward and in reverse."""
    a = jnp.asarray(a)
    norm = jnp.max(jnp.sum(jnp.abs(a), axis=-2), axis=-1)  # ||A||_1, per matrix
    s = jnp.clip(jnp.ceil(jnp.log2(jnp.maximum(norm, 1e-300) / _NORM)), 0, _MAX_SQUARINGS)
    s = lax.stop_gradient(s)  # the scaling is a choice, not a function of A
    ah = a / (2.0**s)[..., None, None]
    eye = jnp.broadcast_to(jnp.eye(a.shape[-1], dtype=a.dtype), a.shape)
    phi, term = eye, eye
    for k in range(1, _EXPM_ORDER + 1):
        term = term @ ah / k
        phi = phi + term

    def square(p, k):
        return jnp.where((k < s)[..., None, None], p @ p, p), None

    phi, _ = lax.scan(square, phi, jnp.arange(_MAX_SQUARINGS, dtype=a.dtype))
    return phi
