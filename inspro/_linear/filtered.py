r"""True covariance of a Kalman filter's estimation error when the filter's model is not the
truth (linear covariance analysis of a suboptimal filter; Maybeck 1979, vol. 1, ch. 6).

Truth x (n) and filter estimate x^ (m): with the filter's gains K_k from its own Riccati
recursion (its model Phi_f, Q_f, H_f, R_f), x <- Phi x + w, x^ <- Phi_f x^ and
x^ <- x^ + K (H x + v - H_f x^) (H, v the true measurement matrix and noise). The
estimation error e = T x - x^ (T: which truth states the filter's states estimate) is
carried as a state beside x, y = [x; e] (:func:`advance` says why), so the covariance of y
follows exactly through every step and e's is its lower block. For fixed gains P_y is linear in every independent source's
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
import numpy as np

from .update import filter_update


class FilteredSteps(NamedTuple):
    """Inputs of one step of :func:`advance` (scaled coordinates; a caller's ``lax.scan``
    stacks them with a leading step axis). Truth n states, filter m states, r
    measurement rows, G source groups.

    Attributes:
        phi: (n, n) truth transition; qd: (G', n, n) truth process noise of the groups
            that have any (:func:`advance`'s ``noisy``; all G groups by default).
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


def initial(p0s, p0_f, tmap):
    """The carry before the first step: the covariance of y = [x; e] per group (the
    estimate starts at zero, so e = T x) and the filter's own covariance. ``p0s`` (G, n, n),
    ``p0_f`` (m, m), ``tmap`` (m, n)."""
    n = p0s.shape[1]
    lift = jnp.concatenate([jnp.eye(n, dtype=tmap.dtype), tmap], axis=0)  # y = lift x
    return lift @ p0s @ lift.T, p0_f


def report(carry, n_keep: int):
    """(true (G, k, k), filter (k, k), true diagonal (m,), filter diagonal (m,)): the
    estimation error covariance of the first ``n_keep`` filter states per group, the
    filter's own, and the diagonals of the true (summed over groups) and the filter's
    covariance of every filter state."""
    py, pf = carry
    m = pf.shape[0]
    e = py[:, -m:, -m:]
    return e[:, :n_keep, :n_keep], pf[:n_keep, :n_keep], jnp.diagonal(e.sum(0)), jnp.diagonal(pf)


def advance(carry, s: FilteredSteps, tmap, noisy: tuple[int, ...] | None = None):
    """One propagation and (masked) update of the truth + filter covariances; returns the
    new carry and the gain K (m, r) the filter used.

    The recursion runs on y = [x; e] with e = T x - x^ itself a state, not on [x; x^]: the
    truth x of a free-inertial error model grows without bound while e stays small, and
    forming e = T x - x^ from the covariance of [x; x^] would cancel almost every digit. In
    these coordinates the propagation is [[Phi, 0], [T Phi - Phi_f T, Phi_f]] (noise
    [I; T] w) and the update [[I, 0], [-K (H - H_f T), I - K H_f]] (noise [0; -K] v): the
    off-diagonal blocks carry only what the filter's model leaves out. ``noisy`` (static):
    the groups ``s.qd`` belongs to (None: every group, in order)."""
    py, pf = carry
    n, m = s.phi.shape[0], s.phi_f.shape[0]
    zero_nm = jnp.zeros((n, m), py.dtype)
    a = jnp.block([[s.phi, zero_nm], [tmap @ s.phi - s.phi_f @ tmap, s.phi_f]])
    lift = jnp.concatenate([jnp.eye(n, dtype=py.dtype), tmap], axis=0)
    py = a @ py @ a.T
    if noisy is None:
        py = py + lift @ s.qd @ lift.T
    elif noisy:
        py = py.at[np.asarray(noisy, dtype=int)].add(lift @ s.qd @ lift.T)
    pf = s.phi_f @ pf @ s.phi_f.T + s.qd_f
    pf, k, h_f, _r = filter_update(pf, s.h_f, s.r_f, s.mask)  # k (m, r)
    h = s.h * s.mask[:, None]
    ikh = jnp.eye(m, dtype=pf.dtype) - k @ h_f
    b = jnp.block([[jnp.eye(n, dtype=py.dtype), zero_nm], [-k @ (h - h_f @ tmap), ikh]])
    kz = jnp.concatenate([jnp.zeros((n, k.shape[1]), py.dtype), -k], axis=0)
    rg = s.r * (s.mask[:, None] * s.mask[None, :])  # unmeasured rows carry no noise
    py = b @ py @ b.T + kz @ rg @ kz.T
    py = 0.5 * (py + jnp.swapaxes(py, -1, -2))
    return (py, pf), k
