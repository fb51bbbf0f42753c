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

Each group's truth block may be carried on the states it can reach only (:func:`restricted`:
a group's initial error and noise excite some states, and where no other state drives those
the rest of the truth stays exactly zero in that group), so a budget of many small groups
costs little more than one run. Measurements are masked per step (``mask`` 0 rows contribute nothing: H rows zeroed, R rows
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
    """The carry before the first step: the blocks (xx, ex, ee) of the covariance of
    y = [x; e] per group (the estimate starts at zero, so e = T x) and the filter's own
    covariance. ``p0s`` (G, n, n), ``p0_f`` (m, m), ``tmap`` (m, n) or per group (G, m, n)."""
    pex = tmap @ p0s
    return (p0s, pex, pex @ _t(tmap)), p0_f


def _t(x):
    return jnp.swapaxes(x, -1, -2)


def _with_zero_state(x, axes: tuple[int, ...]):
    """``x`` with one state of zeros appended along each of ``axes`` (the padding index)."""
    widths = [(0, 1) if a in axes else (0, 0) for a in range(x.ndim)]
    return jnp.pad(x, widths)


def restricted(s: FilteredSteps, support):
    """The step ``s`` on each group's own truth states: ``support`` (G, k) the states of each
    group (static integers; n, one past the last state, pads a group to k). phi and h become
    per group (G, k, k) and (G, r, k); ``s.qd`` must be on the supports already (the noise of
    a group's subsystem: :func:`inspro._linear.discretize_series` of its F and Q_c there,
    :func:`restricted_covariance`); the filter's matrices are unchanged. Exact when no state
    outside a group's support is driven by one inside it (F's block structure) and the
    group's initial covariance and noise lie on it: the truth's covariance outside the
    support is then zero in that group at every step, and the products that would touch it
    vanish. T and P0 go with it (:func:`restricted_map`, :func:`restricted_covariance`)."""
    idx = np.asarray(support, dtype=int)
    phi = _with_zero_state(s.phi, (0, 1))[idx[:, :, None], idx[:, None, :]]
    h = jnp.moveaxis(_with_zero_state(s.h, (1,))[:, idx], 1, 0)
    return s._replace(phi=phi, h=h)


def restricted_map(tmap, support):
    """T (m, n) on each group's ``support`` (G, k): (G, m, k)."""
    return jnp.moveaxis(_with_zero_state(tmap, (1,))[:, np.asarray(support, dtype=int)], 1, 0)


def restricted_covariance(ps, support):
    """Each group's (G, n, n) covariance (or any matrix) on its ``support`` (G, k):
    (G, k, k)."""
    idx = np.asarray(support, dtype=int)
    g = np.arange(idx.shape[0])[:, None, None]
    return _with_zero_state(ps, (1, 2))[g, idx[:, :, None], idx[:, None, :]]


def report(carry, n_keep: int):
    """(true (G, k, k), filter (k, k), true diagonal (m,), filter diagonal (m,)): the
    estimation error covariance of the first ``n_keep`` filter states per group, the
    filter's own, and the diagonals of the true (summed over groups) and the filter's
    covariance of every filter state."""
    (_pxx, _pex, pee), pf = carry
    return (
        pee[:, :n_keep, :n_keep],
        pf[:n_keep, :n_keep],
        jnp.diagonal(pee.sum(0)),
        jnp.diagonal(pf),
    )


def advance(carry, s: FilteredSteps, tmap, noisy: tuple[int, ...] | None = None, pre=None):
    """One propagation and (masked) update of the truth + filter covariances; returns the
    new carry and the gain K (m, r) the filter used.

    The recursion runs on y = [x; e] with e = T x - x^ itself a state, not on [x; x^]: the
    truth x of a free-inertial error model grows without bound while e stays small, and
    forming e = T x - x^ from the covariance of [x; x^] would cancel almost every digit. In
    these coordinates the propagation is [[Phi, 0], [C, Phi_f]] with C = T Phi - Phi_f T
    (noise [I; T] w) and the update [[I, 0], [M, N]] with M = -K (H - H_f T), N = I - K H_f
    (noise [0; -K] v): the off-diagonal blocks carry only what the filter's model leaves
    out. The covariance is kept as its blocks (xx, ex, ee), each product formed on the
    blocks it involves: the truth's own block P_xx never sees the filter (Phi P_xx Phi^T +
    Q, no update), so a derivative with respect to the filter's tuning carries none of it,
    and a step costs about a third of the dense (n + m)^3 products. ``noisy`` (static): the
    groups ``s.qd`` belongs to (None: every group, in order). ``s`` and ``tmap`` may be
    per group (:func:`restricted`). ``pre``: :func:`step_products` of ``s`` (what does not
    depend on the carry: a scan builds it for many steps at once, outside the recursion);
    None: formed here."""
    (pxx, pex, pee), pf = carry
    if pxx.shape[0] == 1 and (noisy is None or noisy):  # one group: plain matrix products
        one = s._replace(qd=s.qd[0], r=s.r[0])
        if pre is not None:
            pre = pre._replace(adds=tuple(a[0] for a in pre.adds))
        ((pxx, pex, pee), pf), k = _advance((pxx[0], pex[0], pee[0]), pf, one, tmap, None, pre)
        return ((pxx[None], pex[None], pee[None]), pf), k
    return _advance((pxx, pex, pee), pf, s, tmap, noisy, pre)


class StepProducts(NamedTuple):
    """The products of one step that do not depend on the covariances (:func:`step_products`).

    Attributes:
        ce: [C | Phi_f], C = T Phi - Phi_f T: the e rows of the propagation (m, n + m), per
            group where ``s`` is.
        dh: H - H_f T (r, n): the measurement rows of the truth the filter leaves out, every
            row (the step's mask applies in :func:`advance`).
        adds: (Q, T Q, T Q T^T) of the noisy groups: what the process noise adds to the
            blocks (xx, ex, ee); () when no group has any.
    """

    ce: jax.Array
    dh: jax.Array
    adds: tuple


def step_products(s: FilteredSteps, tmap, noisy: tuple[int, ...] | None = None) -> StepProducts:
    """What :func:`advance` multiplies on one step that depends on the step's matrices and
    T alone, so that a scan forms it for a block of steps at once (vmapped: batched products
    run at the machine's speed; in the recursion each costs microseconds however small)."""
    c = tmap @ s.phi - s.phi_f @ tmap
    adds: tuple = ()
    if noisy is None or noisy:
        tn = tmap if tmap.ndim == 2 or noisy is None else tmap[np.asarray(noisy, dtype=int)]
        tq = tn @ s.qd  # (G', m, n)
        adds = (s.qd, tq, tq @ _t(tn))
    return StepProducts(_side_by_side(c, s.phi_f), s.h - s.h_f @ tmap, adds)


def _joined(pxx, pex, pee):
    """The covariance of y = [x; e] whole, [[xx, ex^T], [ex, ee]], from its blocks."""
    return jnp.concatenate(
        [jnp.concatenate([pxx, _t(pex)], -1), jnp.concatenate([pex, pee], -1)], -2
    )


def _side_by_side(a, b):
    """[a | b] along the last axis, a batch axis of either broadcast to the other's."""
    batch = jnp.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    a = jnp.broadcast_to(a, batch + a.shape[-2:])
    b = jnp.broadcast_to(b, batch + b.shape[-2:])
    return jnp.concatenate([a, b], -1)


def _advance(blocks, pf, s, tmap, noisy=None, pre=None):
    # Products that share an operand are one product of the blocks side by side ([C | Phi_f]
    # on the whole covariance of y, and so on): fewer, larger matrix products (XLA:CPU
    # spends microseconds on each, whatever its size); P_xx's own products stay apart, so
    # that a derivative with respect to the filter carries none of it.
    if pre is None:
        pre = step_products(s, tmap, noisy)
    pxx, pex, pee = blocks
    phi, phi_f, ce = s.phi, s.phi_f, pre.ce
    n = pxx.shape[-1]
    uv = ce @ _joined(pxx, pex, pee)  # [u | v]: the e rows of A P
    pxx = phi @ pxx @ _t(phi)
    pex = uv[..., :n] @ _t(phi)
    pee = uv @ _t(ce)
    if pre.adds:
        if noisy is None:
            pxx, pex, pee = (b + q for b, q in zip((pxx, pex, pee), pre.adds, strict=True))
        else:
            at = np.asarray(noisy, dtype=int)
            pxx, pex, pee = (
                b.at[at].add(q) for b, q in zip((pxx, pex, pee), pre.adds, strict=True)
            )
    pf = phi_f @ pf @ phi_f.T + s.qd_f
    pf, k, h_f, _r = filter_update(pf, s.h_f, s.r_f, s.mask)  # k (m, r), h_f masked
    # [M | N] = [-K (H - H_f T) | I - K H_f] on the measured rows: the e rows of the update
    kmn = k @ _side_by_side(pre.dh * s.mask[:, None], h_f)
    mn = jnp.concatenate([-kmn[..., :n], jnp.eye(pf.shape[0], dtype=pf.dtype) - kmn[..., n:]], -1)
    rg = s.r * (s.mask[:, None] * s.mask[None, :])  # unmeasured rows carry no noise
    ew = mn @ _joined(pxx, pex, pee)  # [pex+ | w]: the e rows of B P
    pee = ew @ _t(mn) + k @ rg @ k.T
    pxx = 0.5 * (pxx + _t(pxx))
    pee = 0.5 * (pee + _t(pee))
    return ((pxx, ew[..., :n], pee), pf), k
