"""Monte Carlo of the actual Kalman filter: simulated truth errors and noisy measurements,
the filter run on them sample by sample, compared with the linear covariance.

Each sample draws the truth's initial errors from P0, its process noise exactly in discrete
time (Q_d of every step, factored on its numerical rank) and the aids' noise from their
true sigmas; the filter propagates its estimate with its own model, computes its gains from
its own covariance (the same Riccati recursion a real filter runs) and updates on the
simulated residuals z - H_f x^. The statistics (sample covariance of the estimation error,
its NEES against the filter's covariance) are accumulated chunk by chunk; samples are the
leading axis of every array, so a chunk is one batched scan over the steps, split over the
devices when there are several. The unit normals are inspro's counter-based generator
(``inspro._rng``: float32-accurate variates, tails to 5.4 sigma), whose values do not depend
on how the samples are split.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from .. import _assembly, _linear, _rng
from .._config import DTYPE, ensure_x64
from ..local_level import Motion
from ..progress import ProgressMeter, as_meter
from ..scenario import Scenario
from ..sensors import IMUSpec
from .aiding import Aiding, scenario_and_aiding
from .lincov import AidedCovariance, covariance_of, prepare_run

__all__ = ["AidedMonteCarlo", "aided_monte_carlo"]


@dataclasses.dataclass(frozen=True)
class AidedMonteCarlo:
    """Sample statistics of the filter's estimation error (SI).

    Attributes:
        t: (T,) times [s]; n_samples: samples drawn.
        P: (T, n, n) sample covariance (about zero) of the navigation states' estimation
            error; drms: (T,) its horizontal DRMS [m].
        nees: (T,) mean normalised estimation error squared e^T P_f^-1 e over all m filter
            states (chi-square with m degrees of freedom when the filter is consistent).
        n_filter_states: m.
        covariance: the linear covariance analysis of the same run.
    """

    t: np.ndarray
    n_samples: int
    P: np.ndarray
    drms: np.ndarray
    nees: np.ndarray
    n_filter_states: int
    covariance: AidedCovariance


def _noise_factors(spec, xs, a):
    """The square roots of the true process and measurement noise and of P0: (steps or 1,
    n, n), (steps or 1, r, r), (n, n): Cholesky factors, unique, so the samples do not
    depend on the machine or the device count. Computed once, outside the sharded run."""
    if spec.constant:
        s = _assembly.step_matrices(spec, (xs[0], xs[1], xs[2], xs[3][0]), a)
        lq, lr = (
            _linear.cholesky_factor(s.qd.sum(0))[None],
            _linear.cholesky_factor(s.r.sum(0))[None],
        )
    else:
        steps = jax.vmap(lambda x: _assembly.step_matrices(spec, x, a))(xs)
        lq = jax.vmap(_linear.cholesky_factor)(steps.qd.sum(1))
        lr = jax.vmap(_linear.cholesky_factor)(steps.r.sum(1))
    return lq, lr, _linear.cholesky_factor(a.p0.sum(0))


_factors_jit = jax.jit(_noise_factors, static_argnames=("spec",))


def _chunk(spec, xs, a, factors, key, n_chunk: int, n_keep: int, sharding=None):
    """Sums over one chunk of samples: (T, k, k) of e e^T and (T,) of the NEES. With a
    ``sharding`` the sample axis is split over its devices."""
    n = a.p0.shape[1]
    m = a.p0_f.shape[0]
    tmap = a.tmap
    lqs, lrs, s0 = factors

    def shard(z):
        return z if sharding is None else lax.with_sharding_constraint(z, sharding)

    k0, key = jax.random.split(key)
    x = shard(_rng.normal(k0, (n_chunk, n))) @ s0.T
    xh = jnp.zeros((n_chunk, m), DTYPE)
    pf = a.p0_f

    def stats(x, xh, pf):
        e = x @ tmap.T - xh
        en = e[:, :n_keep]
        # e^T P_f^-1 e; a state the filter knows exactly (zero variance, at t = 0) has e = 0
        # and is left out (its diagonal made 1)
        safe = pf + jnp.diag(jnp.where(jnp.diagonal(pf) <= 0, 1.0, 0.0))
        nees = jnp.sum(e * jnp.linalg.solve(safe, e.T).T, axis=1)
        return en.T @ en, jnp.sum(nees)

    fixed = (
        _assembly.step_matrices(spec, (xs[0], xs[1], xs[2], xs[3][0]), a) if spec.constant else None
    )

    def body(carry, inp):
        x, xh, pf = carry
        kstep, xk, lq, lr = inp
        s = fixed._replace(mask=xk) if fixed is not None else _assembly.step_matrices(spec, xk, a)
        kw, kv = jax.random.split(kstep)
        x = x @ s.phi.T + shard(_rng.normal(kw, (n_chunk, lq.shape[1]))) @ lq.T
        xh = xh @ s.phi_f.T
        pf = s.phi_f @ pf @ s.phi_f.T + s.qd_f
        v = shard(_rng.normal(kv, (n_chunk, lr.shape[1]))) @ lr.T
        z = (x @ s.h.T + v) * s.mask[None, :]
        pf, gain, h_f, _r = _linear.filter_update(pf, s.h_f, s.r_f, s.mask)  # as the LinCov
        xh = xh + (z - xh @ h_f.T) @ gain.T
        return (x, xh, pf), stats(x, xh, pf)

    n_steps = xs[3].shape[0]
    keys = jax.random.split(key, n_steps)
    first = stats(x, xh, pf)
    per_step = xs[3] if spec.constant else xs  # constant dynamics: only the masks change
    if spec.constant:
        lqs = jnp.broadcast_to(lqs, (n_steps, *lqs.shape[1:]))
        lrs = jnp.broadcast_to(lrs, (n_steps, *lrs.shape[1:]))
    _, (s2, nees) = lax.scan(body, (x, xh, pf), (keys, per_step, lqs, lrs))
    return jnp.concatenate([first[0][None], s2]), jnp.concatenate([first[1][None], nees])


_chunk_jit = jax.jit(_chunk, static_argnames=("spec", "n_chunk", "n_keep", "sharding"))


def aided_monte_carlo(
    key,
    scenario: Scenario | IMUSpec,
    aiding: Aiding | Motion | float | None = None,
    /,
    *,
    n_samples: int,
    chunk: int | None = None,
    progress: ProgressMeter | bool | None = None,
    devices=None,
    **front_door,
) -> AidedMonteCarlo:
    """Run the filter on ``n_samples`` simulated missions of ``(scenario, aiding)`` (or the
    keyword front door, as :func:`inspro.aided.aided_covariance`; ``key`` a ``jax.random`` key; ``chunk`` samples
    per batched run, default min(n_samples, 1000); ``progress`` a meter told of each chunk;
    ``devices`` to split the samples over, default all of ``jax.devices()``: the numbers do
    not depend on how many).
    """
    ensure_x64()
    if not (isinstance(n_samples, int) and n_samples >= 2):
        raise ValueError(f"n_samples={n_samples!r} must be an integer >= 2")
    chunk = min(n_samples, 1000) if chunk is None else chunk
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ValueError(f"chunk={chunk!r} must be a positive integer")
    run = prepare_run(*scenario_and_aiding(scenario, aiding, front_door, "aided_monte_carlo"))
    cov = covariance_of(run)
    devs = list(jax.devices() if devices is None else devices)
    sharding = None
    if len(devs) > 1:
        mesh = Mesh(np.array(devs), ("samples",))
        sharding = NamedSharding(mesh, PartitionSpec("samples", None))
        chunk = max(len(devs), chunk - chunk % len(devs))
    n_chunks = -(-n_samples // chunk)
    factors = _factors_jit(run.spec, run.xs, run.arrays)
    meter = as_meter(progress)
    meter.start(n_chunks, "aided monte carlo")
    s2 = np.zeros((len(run.t), run.n_nav, run.n_nav))
    nees = np.zeros(len(run.t))
    try:
        for i in range(n_chunks):
            a, b = _chunk_jit(
                run.spec, run.xs, run.arrays, factors, jax.random.fold_in(key, i),
                n_chunk=chunk, n_keep=run.n_nav, sharding=sharding,
            )  # fmt: skip
            s2 += np.asarray(a)
            nees += np.asarray(b)
            meter.update(1)
    finally:
        meter.close()
    total = n_chunks * chunk
    dn = run.d[run.layout.nav]
    p = s2 / total / (dn[:, None] * dn[None, :])
    return AidedMonteCarlo(
        run.t, total, p, np.sqrt(np.maximum(_assembly.horizontal_variance(p), 0.0)), nees / total,
        int(run.arrays.p0_f.shape[0]), cov,
    )  # fmt: skip
