r"""True covariance of a Kalman filter's estimation error when the filter's model is not the
truth (linear covariance analysis of a suboptimal filter; Maybeck 1979, vol. 1, ch. 6).

Truth x (n) and filter estimate x^ (m) form y = [x; x^]. With the filter's gains K_k from its
own Riccati recursion (its model Phi_f, Q_f, H_f, R_f), one step is

    propagate  y <- A y + [w; 0],            A = blkdiag(Phi, Phi_f)
    update     y <- B y + [0; K v],          B = [[I, 0], [K H, I - K H_f]]

(H, v the true measurement matrix and noise), so the covariance of y follows exactly:
P_y <- A P_y A^T + blkdiag(Q_d, 0), then P_y <- B P_y B^T + [0; K] R [0; K]^T. The estimation
error e = T x - x^ (T: which truth states the filter's states estimate) has covariance
[T, -I] P_y [T, -I]^T. For fixed gains P_y is linear in every independent source's
covariance (initial errors, each process noise, each measurement noise), so the recursion is
run per source group (a batch axis) and the groups add exactly: the error budget.

Measurements are masked per step (``mask`` 0 rows contribute nothing: H rows zeroed, R rows
set to 1, so the gain's columns for them vanish). Everything here is pure JAX: jit, and
``jax.jacfwd`` through it (a re-tuned filter: differentiate through the Riccati recursion).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax import lax


class FilteredSteps(NamedTuple):
    """Inputs of one step of :func:`advance` (scaled coordinates; stacked with a leading
    step axis for :func:`filtered_covariance`). Truth n states, filter m states, r
    measurement rows, G source groups.

    Attributes:
        phi: (n, n) truth transition; qd: (G, n, n) truth process noise per group.
        phi_f: (m, m) filter transition; qd_f: (m, m) the filter's process noise.
        h: (r, n) true measurement rows; h_f: (r, m) the filter's.
        r: (G, r, r) true measurement noise per group; r_f: (r, r) the filter's.
        mask: (r,) 1 where a row is measured at the end of the step, 0 otherwise.
    """

    phi: jax.Array
    qd: jax.Array
    phi_f: jax.Array
    qd_f: jax.Array
    h: jax.Array
    h_f: jax.Array
    r: jax.Array
    r_f: jax.Array
    mask: jax.Array


def _masked(h, r, mask):
    """Rows of H zeroed where not measured, R made the identity there (no effect)."""
    keep = mask[:, None] * mask[None, :]
    eye = jnp.eye(r.shape[-1], dtype=r.dtype)
    return h * mask[:, None], r * keep + eye * (1.0 - mask)[:, None] * (1.0 - mask)[None, :]


def initial(p0s, p0_f):
    """The carry before the first step: P_y per group (the estimate starts at zero) and the
    filter's own covariance. ``p0s`` (G, n, n), ``p0_f`` (m, m)."""
    g, n = p0s.shape[0], p0s.shape[1]
    m = p0_f.shape[0]
    py0 = jnp.zeros((g, n + m, n + m), p0s.dtype).at[:, :n, :n].set(p0s)
    return py0, p0_f


def report(carry, tmap, n_keep: int):
    """(true (G, k, k), filter (k, k), true diagonal (m,)): the estimation error e = T x - x^
    covariance of the first ``n_keep`` filter states per group, the filter's own, and the
    diagonal of the true one for every filter state (summed over groups)."""
    py, pf = carry
    m = tmap.shape[0]
    c = jnp.concatenate([tmap, -jnp.eye(m, dtype=tmap.dtype)], axis=1)  # e = C y
    e = c @ py @ c.T
    return e[:, :n_keep, :n_keep], pf[:n_keep, :n_keep], jnp.diagonal(e.sum(0))


def advance(carry, s: FilteredSteps):
    """One propagation and (masked) update of the truth + filter covariances; returns the
    new carry and the gain K (m, r) the filter used."""
    py, pf = carry
    n, m = s.phi.shape[0], s.phi_f.shape[0]
    zero_nm = jnp.zeros((n, m), py.dtype)
    a = jnp.block([[s.phi, zero_nm], [zero_nm.T, s.phi_f]])
    py = a @ py @ a.T
    py = py.at[:, :n, :n].add(s.qd)
    pf = s.phi_f @ pf @ s.phi_f.T + s.qd_f
    h_f, r_f = _masked(s.h_f, s.r_f, s.mask)
    h = s.h * s.mask[:, None]
    k = jnp.linalg.solve(h_f @ pf @ h_f.T + r_f, h_f @ pf).T  # (m, r)
    ikh = jnp.eye(m, dtype=pf.dtype) - k @ h_f
    pf = ikh @ pf @ ikh.T + k @ r_f @ k.T
    pf = 0.5 * (pf + pf.T)
    b = jnp.block([[jnp.eye(n, dtype=py.dtype), zero_nm], [k @ h, ikh]])
    kz = jnp.concatenate([jnp.zeros((n, k.shape[1]), py.dtype), k], axis=0)
    rg = s.r * (s.mask[:, None] * s.mask[None, :])  # unmeasured rows carry no noise
    py = b @ py @ b.T + kz @ rg @ kz.T
    py = 0.5 * (py + jnp.swapaxes(py, -1, -2))
    return (py, pf), k


def filtered_covariance(steps: FilteredSteps, p0s, p0_f, tmap, n_keep: int):
    """Scan :func:`advance` over stacked steps (leading axis K).

    Returns ``(true (K+1, G, k, k), filt (K+1, k, k), true_diag (K+1, m))`` after each
    step's update (index 0: the start), as :func:`report`.
    """
    carry = initial(p0s, p0_f)

    def step(c, s):
        c, _k = advance(c, s)
        return c, report(c, tmap, n_keep)

    first = report(carry, tmap, n_keep)
    _, outs = lax.scan(step, carry, steps)
    return tuple(jnp.concatenate([f[None], o], axis=0) for f, o in zip(first, outs, strict=True))


filtered_covariance_jit = jax.jit(filtered_covariance, static_argnames=("n_keep",))
