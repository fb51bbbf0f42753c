r"""Monte Carlo over sensor-error distributions: ``jax.random`` samples, ``vmap``, chunks,
streaming statistics, optional sharding over devices.

Two paths, chosen from the IMU spec:

- **random constants only** (turn-on biases, scale factors, misalignments, initial errors):
  the error is linear in the draws, e = sum_j y_j(t) u_j with y_j the deterministic response
  to source j at one sigma (computed once by the exact propagator) and u_j unit-variance
  draws. A chunk of samples is then one matrix product, however long the mission.
- **with noise** (random walks, Gauss-Markov, rate random walk): each sample is simulated
  exactly in discrete time, z_{k+1} = Phi z_k + L w_k with Q_d = L L^T from Van Loan; a
  chunk of samples advances 32 steps per exact block-matrix product, scanned over the
  (uniform) grid.

Statistics are accumulated chunk by chunk at every output time (nothing of size samples x
times is kept): mean, RMS, and a histogram of the horizontal radial error on bins scaled by
the covariance prediction (0 to 6 DRMS, 1024 bins), from which the quantiles (CEP50, R95)
are read by linear interpolation; their resolution is 6 DRMS / 1024 (< 0.6 % of DRMS).

With several devices the sample axis is sharded over a 1-D mesh of all devices
(``jax.sharding``); the numbers do not depend on the device count (tested with 4 host
devices: ``XLA_FLAGS=--xla_force_host_platform_device_count=4``). On several GPUs, just run;
on several hosts, call ``jax.distributed.initialize()`` on each first, and every process runs
the same call (JAX's multi-controller model).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from . import _assembly, _linear, _rng, covariance, local_level
from ._config import DTYPE, ensure_x64
from .earth import WGS84, Earth
from .progress import ProgressMeter, as_meter
from .scenario import Scenario, refuse_front_door
from .sensors import IMUSpec

__all__ = ["MonteCarlo", "merge_chunks", "monte_carlo", "work_seconds"]

_BINS = 1024
_BLOCK = 32  # steps per block matrix in the noise simulation
_SEGMENTS = 8  # calls per chunk in the noise simulation (progress, bounded output)
_PIECE = 512  # samples per matrix product in the linear path
_SPAN = 6.0  # histogram range in units of the predicted DRMS


#: Sample-times a second a run keeps up, per path and model, measured on a 2-core AMD EPYC
#: (2026-12-18, 65,536 to 262,144 samples, 1 h at 1 s and 10 s steps; rounded down): the
#: random-constant path 5.5e7-1.2e8, the noise path 1.2e7-1.8e7 (single channel) and
#: 5.1e6-9.5e6 (3D).
_SAMPLE_TIMES_PER_SECOND = {
    ("linear", "single-channel"): 5e7,
    ("linear", "local-level"): 5e7,
    ("simulation", "single-channel"): 1e7,
    ("simulation", "local-level"): 5e6,
}


def work_seconds(imu: IMUSpec, n_times: int, n_samples: int, model: covariance.Model) -> float:
    """About how long :func:`monte_carlo` takes for ``n_samples`` samples of ``imu`` at
    ``n_times`` output times on a 2-core CPU [s] (a deterministic estimate, the same on
    every machine: the work over the measured throughput of the path the IMU takes; more
    cores or a GPU are faster). For refusing a run before it starts and for saying how long
    a long one will be.

    Examples:
        >>> from inspro import sensors
        >>> round(work_seconds(sensors.from_grade("tactical"), 241, 10**8, "local-level"))
        4820
    """
    noisy = any(
        getattr(s, name) > 0
        for s in (imu.gyro, imu.accel)
        for name in ("random_walk", "instability", "rate_random_walk")
    )
    path = "simulation" if noisy else "linear"
    return n_samples * n_times / _SAMPLE_TIMES_PER_SECOND[path, model]


@dataclasses.dataclass(frozen=True)
class MonteCarlo:
    """Streaming statistics of a Monte Carlo run (SI).

    Attributes:
        t: (T,) output times [s]; n_samples: samples drawn.
        mean: (T, 2) mean north / east (single channel: north, 0) error [m].
        rms: (T, 2) RMS north / east error [m]; drms: (T,) sqrt(rms_N^2 + rms_E^2).
        quantiles: ``{p: (T,) radial-error quantile [m]}``, including 0.5 (CEP50) and 0.95.
        path: ``"linear"`` (random constants), ``"simulation"`` (noise) or
            ``"trajectory"`` (a :class:`inspro.local_level.Trajectory`: every step's exact
            transition and noise, sampled step by step).
        devices: how many devices shared the samples.
        covariance: the linear covariance analysis of the same system and times (the
            prediction the samples are compared with; it also sets the histogram ranges).
        chunk_sums: with ``chunks`` given, ``({chunk: (sum of e (T, h), sum of e^2 (T, h))},
            radial-error histogram counts (T, 1024))`` of the chunks run, for
            :func:`merge_chunks`.
    """

    t: np.ndarray
    n_samples: int
    mean: np.ndarray
    rms: np.ndarray
    drms: np.ndarray
    quantiles: dict
    path: str
    devices: int
    covariance: covariance.Covariance
    chunk_sums: tuple | None = dataclasses.field(default=None, repr=False)

    @property
    def cep50(self):
        return self.quantiles[0.5]

    @property
    def r95(self):
        return self.quantiles[0.95]


def _draws(key, shape, sampler):
    if sampler == "normal":
        return jax.random.normal(key, shape, DTYPE)
    if sampler == "uniform":  # unit variance
        return jax.random.uniform(key, shape, DTYPE, -math.sqrt(3.0), math.sqrt(3.0))
    return jnp.asarray(sampler(key, shape), DTYPE)


def _noise(key, shape, generator):
    if generator == "splitmix":
        return _rng.normal(key, shape)
    return jax.random.normal(key, shape, DTYPE)


def _histogram(e, r_max, counts=None):
    """Counts (T, B) (int32) of the radial error of e (c, horiz, T) on [0, r_max(t)], added
    to ``counts`` (in place inside a scan)."""
    radial = jnp.sqrt(jnp.sum(e**2, axis=1))  # (c, T)
    n_t = radial.shape[1]
    idx = jnp.clip(jnp.floor(radial * (_BINS / r_max)[None, :]), 0, _BINS - 1).astype(jnp.int32)
    flat = idx + (jnp.arange(n_t, dtype=jnp.int32) * _BINS)[None, :]
    if counts is None:
        counts = jnp.zeros((n_t, _BINS), jnp.int32)
    counts = counts.reshape(-1).at[flat.reshape(-1)].add(1, mode="drop")
    return counts.reshape(n_t, _BINS)


def _radial_stats(e, r_max):
    """e (c, horiz, T) errors of a chunk at T times, r_max (T,) histogram ranges: the sums
    (T, horiz) of e and e^2 and the radial-error histogram counts (T, B) (int32)."""
    return jnp.sum(e, axis=0).T, jnp.sum(e**2, axis=0).T, _histogram(e, r_max)


def _linear_chunk(key, y, r_max, n_chunk, sampler, sharding):
    """y (r, horiz, T): responses to each source at one sigma. A chunk is scanned in pieces
    of ``_PIECE`` samples (one matrix product each) so the working set stays in cache and the
    histogram is accumulated in place."""
    u = _draws(key, (n_chunk, y.shape[0]), sampler)
    if sharding is not None:
        u = lax.with_sharding_constraint(u, sharding)
    piece = math.gcd(n_chunk, _PIECE)
    n_t = y.shape[2]

    def body(counts, u_p):
        e = jnp.einsum("cr,rot->cot", u_p, y)  # (piece, horiz, T)
        return _histogram(e, r_max, counts), None

    counts, _ = lax.scan(
        body,
        jnp.zeros((n_t, _BINS), jnp.int32),
        u.reshape(n_chunk // piece, piece, y.shape[0]),
    )
    # the moments need no per-sample errors: sum_c e = (sum_c u) y, sum_c e^2 = y^T (U^T U) y
    s1 = jnp.einsum("r,rot->to", jnp.sum(u, axis=0), y)
    s2 = jnp.einsum("rot,rs,sot->to", y, u.T @ u, y)
    return s1, s2, counts


_linear_jit = jax.jit(_linear_chunk, static_argnames=("n_chunk", "sampler", "sharding"))


def _sim_start(key, s0, phi0, l0, r_max0, n_chunk, horiz, sampler, generator, sharding):
    """States at the first output time: initial draws z0 = S0 u, then over [0, t0]."""
    k0, k1 = jax.random.split(key)
    z = _draws(k0, (n_chunk, s0.shape[1]), sampler) @ s0.T
    if sharding is not None:
        z = lax.with_sharding_constraint(z, sharding)
    z = z @ phi0.T + _noise(k1, (n_chunk, l0.shape[1]), generator) @ l0.T
    return z, _radial_stats(z[:, :horiz, None], r_max0)


def _sim_segment(z, key, first_block, mat, r_max, horiz, n_noise, generator, sharding):
    """Advance the states z (c, N) over the blocks of one segment. Each block of K steps is
    one matrix product [z, w_0 .. w_(K-1)] @ mat (see ``inspro._linear.block_matrix``); r_max (S, K)
    gives the histogram range at each output time of the segment's S blocks."""
    n_blocks, k_steps = r_max.shape
    n_chunk = z.shape[0]

    def block(z, inp):
        b, rmax = inp
        w = _noise(jax.random.fold_in(key, b), (n_chunk, k_steps * n_noise), generator)
        if sharding is not None:
            w = lax.with_sharding_constraint(w, sharding)
        out = jnp.concatenate([z, w], axis=1) @ mat
        e = out[:, : horiz * k_steps].reshape(n_chunk, horiz, k_steps)
        return out[:, horiz * k_steps :], _radial_stats(e, rmax)

    z, (s1, s2, counts) = lax.scan(block, z, (first_block + jnp.arange(n_blocks), r_max))
    return z, s1.reshape(-1, horiz), s2.reshape(-1, horiz), counts.reshape(-1, _BINS)


_start_jit = jax.jit(
    _sim_start, static_argnames=("n_chunk", "horiz", "sampler", "generator", "sharding")
)
_segment_jit = jax.jit(_sim_segment, static_argnames=("horiz", "n_noise", "generator", "sharding"))


def _trajectory_chunk(key, phis, lqs, s0, scale, r_max, n_chunk, sampler):
    """One chunk of samples through the per-step exact transitions of a trajectory: the sums
    of e and e^2 of the horizontal error and its radial histogram at every step."""
    k0, key = jax.random.split(key)
    z = _draws(k0, (n_chunk, s0.shape[1]), sampler) @ s0.T

    def stats(z, r):
        e = (z[:, :2] / scale)[:, :, None]  # (c, 2, 1) metres
        return jnp.sum(e[:, :, 0], 0), jnp.sum(e[:, :, 0] ** 2, 0), _histogram(e, r)[0]

    def body(z, inp):
        phi, lq, k, r = inp
        z = z @ phi.T + jax.random.normal(k, (n_chunk, lq.shape[1]), DTYPE) @ lq.T
        return z, stats(z, r)

    keys = jax.random.split(key, phis.shape[0])
    first = stats(z, r_max[:1])
    _, outs = lax.scan(body, z, (phis, lqs, keys, r_max[1:, None]))
    return tuple(jnp.concatenate([f[None], o]) for f, o in zip(first, outs, strict=True))


_trajectory_jit = jax.jit(_trajectory_chunk, static_argnames=("n_chunk", "sampler"))


def _on_trajectory(key, imu, t, trajectory, n_samples, initial, sampler, chunk, qs, vertical,
                   meter, earth, model) -> MonteCarlo:  # fmt: skip
    """The Monte Carlo on a trajectory: each IMU step's exact transition and process noise
    (the aided analysis's, without aids), sampled step by step."""
    if not isinstance(sampler, str):
        raise ValueError("on a Trajectory the sampler must be 'normal' or 'uniform'")
    scenario = covariance.trajectory_scenario(imu, t, trajectory, model, initial, vertical, earth)
    run = _assembly.prepare_run(scenario)
    cov = covariance.from_aided(_assembly.solve(run))  # the run prepared once, for both
    flat = cov.t
    steps = jax.jit(jax.vmap(lambda x: _assembly.step_matrices(run.spec, x, run.arrays)))(run.xs)
    phis = steps.phi
    if phis.ndim == 2:  # constant dynamics: one step (and one noise factor), repeated
        phis = jnp.broadcast_to(phis, (len(flat) - 1, *phis.shape))
        lqs = jnp.broadcast_to(_linear.cholesky_factor(steps.qd.sum(0)), phis.shape)
    else:
        lqs = jax.vmap(_linear.cholesky_factor)(steps.qd.sum(1))
    s0 = jnp.asarray(_linear.psd_factor(np.asarray(run.arrays.p0).sum(0)), DTYPE)
    scale = jnp.asarray(run.d[:2], DTYPE)
    r_max_np = np.maximum(_SPAN * cov.drms, 1e-9)
    chunk = min(n_samples, 4096) if chunk is None else chunk
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ValueError(f"chunk={chunk!r} must be a positive integer")
    n_chunks = -(-n_samples // chunk)
    s1 = np.zeros((len(flat), 2))
    s2 = np.zeros((len(flat), 2))
    counts = np.zeros((len(flat), _BINS), np.int64)
    meter.start(n_chunks, "monte carlo")
    try:
        for i in range(n_chunks):
            a, b, c = _trajectory_jit(
                jax.random.fold_in(key, i), phis, lqs, s0, scale, jnp.asarray(r_max_np, DTYPE),
                n_chunk=chunk, sampler=sampler,
            )  # fmt: skip
            s1 += np.asarray(a)
            s2 += np.asarray(b)
            counts += np.asarray(c)
            meter.update(1)
    finally:
        meter.close()
    return _statistics(flat, s1, s2, counts, n_chunks * chunk, qs, "trajectory", 1, cov)


def _quantiles_from_hist(counts, r_max, qs, n):
    cum = np.cumsum(counts, axis=1) / n
    edges = np.linspace(0.0, 1.0, _BINS + 1)[1:]
    out = {}
    for q in qs:
        k = np.argmax(cum >= q, axis=1)
        prev = np.where(k > 0, cum[np.arange(len(k)), k - 1], 0.0)
        here = cum[np.arange(len(k)), k]
        frac = np.where(here > prev, (q - prev) / np.maximum(here - prev, 1e-300), 0.0)
        lo = np.where(k > 0, edges[k - 1], 0.0)
        out[q] = (lo + frac * (edges[k] - lo)) * r_max
    return out


def monte_carlo(
    key,
    imu: IMUSpec | Scenario,
    t=None,
    latitude=None,
    *,
    n_samples: int,
    model: covariance.Model = "local-level",
    initial: covariance.InitialUncertainty | None = None,
    sampler="normal",
    chunk: int | None = None,
    quantiles=(0.5, 0.95),
    attitude=(0.0, 0.0, 0.0),
    vertical: local_level.Vertical = "none",
    progress: ProgressMeter | bool | None = None,
    devices=None,
    generator: Literal["splitmix", "threefry"] = "splitmix",
    earth: Earth = WGS84,
    chunks=None,
) -> MonteCarlo:
    """Sample the sensor errors, propagate them, and return streaming statistics.

    Args:
        key: a ``jax.random`` key (the run is reproducible from it).
        imu: the :class:`inspro.sensors.IMUSpec`, or an :class:`inspro.Scenario` (then
            ``t`` defaults to its grid and ``latitude``, ``initial``, ``attitude``,
            ``vertical`` and ``earth`` come from it), as :func:`inspro.covariance.covariance`.
        t: output times [s], as :func:`inspro.covariance.covariance` (with a Trajectory, a
            uniform grid from 0; with noise processes ``t`` must be uniform).
        latitude: [rad], or a :class:`inspro.local_level.Trajectory`.
        model: ``"single-channel"`` or ``"local-level"``, as
            :func:`inspro.covariance.covariance`; so are ``initial``, ``attitude``,
            ``vertical`` and ``earth``.
        n_samples: number of samples.
        sampler: ``"normal"``, ``"uniform"`` (same sigma), or ``f(key, shape) -> array`` of
            unit-variance draws (each source's sigma scales them).
        chunk: samples per chunk (default 65,536 for random constants, 16,384 with noise:
            the working memory is a few kB per sample either way).
        quantiles: radial-error probabilities to report (0.5 and 0.95 always included).
        progress: an :class:`inspro.progress.ProgressMeter` told of every chunk call
            (default none; ``True``: a tqdm bar on stderr after 3 s; the CLI passes one).
        devices: devices to shard the samples over (default: all of ``jax.devices()``).
        generator: the unit normals that drive the noise processes: ``"splitmix"`` (default:
            a counter-based generator ~5x faster on a CPU, float32-accurate variates with
            tails to 5.4 sigma; see ``inspro._rng``) or ``"threefry"``
            (``jax.random.normal`` in float64). The propagation is float64 either way.
        chunks: run only these chunks (indices 0 to ceil(n_samples / chunk) - 1; chunk i
            draws from ``fold_in(key, i)``, so it is the same samples whoever runs it): the
            statistics of those samples, with each chunk's sums kept (``chunk_sums``);
            :func:`merge_chunks` of runs that cover every chunk is the whole run, to the bit
            (:func:`inspro.sweep.monte_carlo` runs the chunks on workers). Stationary
            vehicles (the trajectory path does not split).

    The noise simulation is exact in distribution: Phi and Q_d from Van Loan, Q_d = L L^T on
    its numerical rank (the random-constant states get no noise), and the K = 32 steps of a
    block applied as one exact matrix product (``inspro._linear.block_matrix``).

    Same key, same numbers on any CPU: L is the (unique) Cholesky factor, so the samples do
    not depend on the machine's LAPACK; what differs between CPU code paths is the round-off
    of the float32 variates (one ulp, 6e-8, where XLA fuses a multiply-add), so the moments
    agree to 1e-7 relative (measured 1e-15 to 1e-8), and a quantile moves only where a
    sample lies within round-off of a histogram bin edge (one sample's weight).

    Examples:
        >>> import jax, numpy as np
        >>> from inspro import montecarlo, sensors, units
        >>> imu = sensors.IMUSpec.from_datasheet(gyro_bias="0.01 deg/h", accel_bias="50 ug")
        >>> mc = montecarlo.monte_carlo(jax.random.PRNGKey(0), imu, np.arange(0, 3601, 600.0),
        ...                             45 * units.DEG, n_samples=20_000)
        >>> mc.drms.shape, mc.path
        ((7,), 'linear')
    """
    ensure_x64()
    baro_tau = 100.0
    if isinstance(imu, Scenario):
        refuse_front_door(
            "monte_carlo", latitude=latitude, initial=initial, attitude=attitude,
            vertical=vertical, earth=earth,
        )  # fmt: skip
        s = imu
        imu, latitude, initial, attitude = s.imu, s.motion, s.initial, s.attitude
        vertical, earth, t = s.vertical, s.earth, s.times if t is None else t
        baro_tau = s.baro_time_constant
    elif t is None or latitude is None:
        raise ValueError("monte_carlo(key, imu, t, latitude): the output times t and the latitude "
                         "[rad] (or a Trajectory) are needed, or give a Scenario")  # fmt: skip
    if not (isinstance(n_samples, int) and n_samples >= 2):
        raise ValueError(f"n_samples={n_samples!r} must be an integer >= 2")
    if not (sampler in ("normal", "uniform") or callable(sampler)):
        raise ValueError(f"sampler={sampler!r}; expected 'normal', 'uniform' or a callable")
    if generator not in ("splitmix", "threefry"):
        raise ValueError(f"generator={generator!r}; expected 'splitmix' or 'threefry'")
    qs = tuple(sorted({0.5, 0.95, *(float(q) for q in quantiles)}))
    if any(not 0 < q < 1 for q in qs):
        raise ValueError(f"quantiles={quantiles!r} must lie in (0, 1)")
    meter = as_meter(progress)
    if isinstance(latitude, local_level.Motion):
        if chunks is not None:
            raise ValueError("chunks: the Monte Carlo on a trajectory does not run by chunks")
        return _on_trajectory(
            key, imu, t, latitude, n_samples, initial, sampler, chunk, qs, vertical, meter,
            earth, model,
        )  # fmt: skip
    system = covariance.augmented_system(
        imu, latitude, model=model, initial=initial, attitude=attitude, vertical=vertical,
        baro_time_constant=baro_tau, earth=earth,
    )  # fmt: skip
    cov = covariance.from_system(system, t, model=model)
    t_np = np.atleast_1d(np.asarray(t, dtype=float))
    n_t = t_np.size
    horiz = 1 if model == "single-channel" else 2
    r_max_np = np.maximum(_SPAN * cov.drms, 1e-9)
    f, groups = system.F, system.groups
    d = np.asarray(system.scale, dtype=float)
    p0 = sum(g[0] for g in groups.values())
    qc = sum(g[1] for g in groups.values())
    noisy = bool(np.any(qc))
    devs = list(jax.devices() if devices is None else devices)
    mesh = Mesh(np.array(devs), ("samples",)) if len(devs) > 1 else None
    sharding = NamedSharding(mesh, P("samples", None)) if mesh is not None else None
    if chunk is not None and not (isinstance(chunk, int) and chunk >= 1):
        raise ValueError(f"chunk={chunk!r} must be a positive integer")
    if chunk is None:
        if noisy:  # per sample: a block's noise and outputs, ~6 kB
            chunk = min(n_samples, 16384)
        else:  # per sample: its draws (the errors are formed piece by piece)
            chunk = min(n_samples, 65536)
    if mesh is not None:
        chunk = max(len(devs), chunk - chunk % len(devs))
    n_chunks = -(-n_samples // chunk)
    picked = range(n_chunks) if chunks is None else sorted({int(i) for i in chunks})
    if not picked or picked[0] < 0 or picked[-1] >= n_chunks:
        raise ValueError(f"chunks={chunks!r}: expected indices 0 to {n_chunks - 1} (one or more)")
    total = len(picked) * chunk
    s1 = np.zeros((n_t, horiz))
    s2 = np.zeros((n_t, horiz))
    counts = np.zeros((n_t, _BINS), np.int64)
    fs = d[:, None] * f / d[None, :]
    dh = d[:horiz]  # output rows are position N (E), metres x scale
    grid, tparams = _linear.grid_for(np.asarray(t, dtype=float), np.shape(t))
    if not noisy:
        cols = [
            np.sqrt(np.diag(p0)[j]) * np.eye(len(d))[j] for j in np.flatnonzero(np.diag(p0) > 0)
        ]
        z0 = jnp.asarray(np.array(cols) * d[None, :], DTYPE)
        y = _linear.responses(jnp.asarray(fs), z0, tparams, grid, horiz)
        y = np.reshape(np.asarray(y), (n_t, len(cols), horiz)) / dh[None, None, :]
        y = jnp.asarray(np.ascontiguousarray(np.transpose(y, (1, 2, 0))), DTYPE)  # (r, o, T)
        r_max = jnp.asarray(r_max_np, DTYPE)
        path = "linear"
        calls: list[tuple[int, int | None]] = [(i, None) for i in picked]

        def run(i, _seg, state):
            a, b, c = _linear_jit(
                jax.random.fold_in(key, i), y, r_max, n_chunk=chunk, sampler=sampler,
                sharding=sharding,
            )  # fmt: skip
            return state, slice(0, n_t), a, b, c
    else:
        if not grid.uniform and n_t > 1:
            raise ValueError("with noise processes the Monte Carlo needs a uniform time grid t")
        dt = float(tparams[1]) if grid.uniform else float(t_np[0])
        norm_f = float(np.linalg.norm(fs, 1))
        qcs = jnp.asarray(d[:, None] * qc * d[None, :])
        phi, qd = _linear.van_loan(jnp.asarray(fs), qcs, dt, _linear.doublings(norm_f, dt))
        phi0, qd0 = _linear.van_loan(
            jnp.asarray(fs), qcs, t_np[0], _linear.doublings(norm_f, t_np[0])
        )
        lq = _linear.psd_factor(np.asarray(qd), reduced=True)
        l0 = _linear.psd_factor(np.asarray(qd0), reduced=True)
        if l0.shape[1] == 0:  # t0 = 0
            l0 = np.zeros((len(d), 1))
        s0 = _linear.psd_factor(d[:, None] * p0 * d[None, :])
        mat = jnp.asarray(_linear.block_matrix(np.asarray(phi), lq, horiz, _BLOCK), DTYPE)
        # output times after t0, in blocks of K steps and segments of S blocks (padded)
        n_blocks = -(-(n_t - 1) // _BLOCK)
        per_seg = max(1, -(-n_blocks // _SEGMENTS))
        n_seg = -(-n_blocks // per_seg)
        pad = np.full(n_seg * per_seg * _BLOCK, r_max_np[-1])
        pad[: n_t - 1] = r_max_np[1:]
        # the simulation runs in scaled units (position x d): scale the histogram range too
        r_seg = jnp.asarray(pad.reshape(n_seg, per_seg, _BLOCK) * dh[0], DTYPE)
        path = "simulation"
        calls = [(i, g) for i in picked for g in range(-1, n_seg if n_t > 1 else 0)]

        def run(i, seg, state):
            kc = jax.random.fold_in(key, i)
            if seg < 0:
                z, (a, b, c) = _start_jit(
                    kc, jnp.asarray(s0), phi0, jnp.asarray(l0),
                    jnp.asarray(r_max_np[:1] * dh[0], DTYPE), n_chunk=chunk, horiz=horiz,
                    sampler=sampler, generator=generator, sharding=sharding,
                )  # fmt: skip
                return z, slice(0, 1), a, b, c
            z, a, b, c = _segment_jit(
                state, jax.random.fold_in(kc, 1), seg * per_seg, mat, r_seg[seg],
                horiz=horiz, n_noise=lq.shape[1], generator=generator, sharding=sharding,
            )  # fmt: skip
            lo = 1 + seg * per_seg * _BLOCK
            hi = min(n_t, lo + per_seg * _BLOCK)
            return z, slice(lo, hi), a[: hi - lo], b[: hi - lo], c[: hi - lo]

    state = None
    scale2 = dh if noisy else np.ones(horiz)
    sums: dict = {}  # with chunks: each chunk's float sums (T x h each), added below in order
    meter.start(len(calls), "monte carlo")
    try:
        for i, seg in calls:
            state, rows, a, b, c = run(i, seg, state)
            if chunks is None:
                s1[rows] += np.asarray(a) / scale2
                s2[rows] += np.asarray(b) / scale2**2
            else:
                one = sums.setdefault(i, (np.zeros_like(s1), np.zeros_like(s2)))
                one[0][rows], one[1][rows] = np.asarray(a) / scale2, np.asarray(b) / scale2**2
            counts[rows] += np.asarray(c)  # integers: any order gives the same counts
            meter.update(1)
    finally:
        meter.close()
    s1, s2 = _added_in_order(s1, s2, sums)  # as the loop above adds them without chunks
    out = _statistics(t_np, s1, s2, counts, total, qs, path, len(devs), cov)
    return out if chunks is None else dataclasses.replace(out, chunk_sums=(sums, counts))


def _added_in_order(s1, s2, sums: dict):
    """``s1``, ``s2`` plus each chunk's sums ``{chunk: (s1_i, s2_i)}`` in chunk order (the
    order a run adds them in: the same float sums however the chunks were split)."""
    for i in sorted(sums):
        s1, s2 = s1 + sums[i][0], s2 + sums[i][1]
    return s1, s2


def _statistics(t, s1, s2, counts, total, qs, path, devices, cov) -> MonteCarlo:
    mean = s1 / total
    rms = np.sqrt(s2 / total)
    if s1.shape[-1] == 1:
        mean = np.concatenate([mean, np.zeros_like(mean)], -1)
        rms = np.concatenate([rms, np.zeros_like(rms)], -1)
    r_max = np.maximum(_SPAN * cov.drms, 1e-9)
    return MonteCarlo(
        t=t,
        n_samples=total,
        mean=mean,
        rms=rms,
        drms=np.sqrt(np.sum(rms**2, axis=-1)),
        quantiles=_quantiles_from_hist(counts, r_max, qs, total),
        path=path,
        devices=devices,
        covariance=cov,
    )


def merge_chunks(parts) -> MonteCarlo:
    """One :class:`MonteCarlo` of runs of the same call on disjoint ``chunks``: their chunk
    sums added in chunk order (the order a single run adds them in, so the statistics are
    that run's to the bit: means, RMS and histogram counts, never an average of averages)."""
    parts = list(parts)
    if not parts or any(p.chunk_sums is None for p in parts):
        raise ValueError("merge_chunks: give one or more runs made with chunks=")
    sums: dict = {}
    counts = 0
    for p in parts:
        for i, v in p.chunk_sums[0].items():
            if i in sums:
                raise ValueError(f"merge_chunks: chunk {i} is in two of the runs")
            sums[i] = v
        counts = counts + p.chunk_sums[1]
    first = parts[0]
    zero = np.zeros_like(next(iter(sums.values()))[0])
    s1, s2 = _added_in_order(zero, zero, sums)
    per_chunk = first.n_samples // len(first.chunk_sums[0])
    qs = tuple(sorted(first.quantiles))
    out = _statistics(
        first.t, s1, s2, counts, per_chunk * len(sums), qs, first.path, first.devices,
        first.covariance,
    )  # fmt: skip
    return dataclasses.replace(out, chunk_sums=(sums, counts))
