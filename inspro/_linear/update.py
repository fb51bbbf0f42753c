r"""The measurement update of a Kalman filter, for the filtered (aided) analyses.

With a measurement z = H x + v, v ~ N(0, R), the gain K = P H^T (H P H^T + R)^-1 and the
Joseph form P+ = (I - K H) P (I - K H)^T + K R K^T, which stays symmetric positive
semi-definite in floating point and holds for *any* gain K, not only the optimal one: it
is the update of the true covariance of a suboptimal filter (Maybeck 1979, vol. 1, ch. 6;
Gelb 1974, ch. 7). Pure JAX (jit / vmap / grad).
"""

from __future__ import annotations

import jax.numpy as jnp


def kalman_gain(p, h, r):
    """K (n, m) = P H^T (H P H^T + R)^-1 for P (n, n), H (m, n), R (m, m)."""
    s = h @ p @ h.T + r
    return jnp.linalg.solve(s, h @ p).T  # S symmetric: (S^-1 H P)^T = P H^T S^-1


def joseph_update(p, h, r, k):
    """P+ = (I - K H) P (I - K H)^T + K R K^T for any gain K (n, m); symmetrised."""
    a = jnp.eye(p.shape[0], dtype=p.dtype) - k @ h
    out = a @ p @ a.T + k @ r @ k.T
    return 0.5 * (out + out.T)


def masked(h, r, mask):
    """(H, R) with the rows not measured this step (``mask`` 0) removed from effect: their
    rows of H zeroed, R the identity there (a row of zeros and a unit variance: no gain)."""
    keep = mask[:, None] * mask[None, :]
    eye = jnp.eye(r.shape[-1], dtype=r.dtype)
    return h * mask[:, None], r * keep + eye * (1.0 - mask)[:, None] * (1.0 - mask)[None, :]


def filter_update(p, h, r, mask):
    """The filter's own update on its measured rows: (P+ (Joseph form), K, H masked, R
    masked) for P (n, n), H (m, n), R (m, m), mask (m,) of 0 / 1. The one update of the
    linear covariance analysis and of the Monte Carlo of the actual filter."""
    h, r = masked(h, r, mask)
    k = kalman_gain(p, h, r)
    return joseph_update(p, h, r, k), k, h, r


def gauss_markov_psd(sigma, tau):
    """q_c = 2 sigma^2 / tau: the driving-noise density of a first-order Gauss-Markov process
    x' = -x / tau + w of steady-state standard deviation ``sigma`` and correlation time
    ``tau`` (sigma^2 = q_c tau / 2 in steady state). NumPy or JAX."""
    return 2 * sigma**2 / tau
