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
