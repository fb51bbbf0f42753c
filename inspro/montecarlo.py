r"""Monte Carlo over sensor-error distributions: ``jax.random`` samples, ``vmap``, chunks,
streaming statistics, optional sharding over devices.

Two paths, chosen from the IMU spec:

- **random constants only** (turn-on biases, scale factors, misalignments, initial errors):
  the error is linear in the draws, e = sum_j y_j(t) u_j with y_j the deterministic response
  to source j at one sigma (computed once by the exact propagator) and u_j unit-variance
  draws. A chunk of samples is then one matrix product, however long the mission.
- **with noise** (random walks, Gauss-Markov, rate random walk): each sample is simulated
  exactly in discrete time, z_{k+1} = Phi z_k + L w_k with Q_d = L L^T from Van Loan, vmapped
  over the samples and scanned over the (uniform) grid.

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
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from . import _propagation, covariance
from ._config import DTYPE, ensure_x64
from .earth import WGS84, Earth
from .sensors import IMUSpec

__all__ = ["MonteCarlo", "monte_carlo"]

_BINS = 1024
_SPAN = 6.0  # histogram range in units of the predicted DRMS


@dataclasses.dataclass(frozen=True)
class MonteCarlo:
    """Streaming statistics of a Monte Carlo run (SI).

    Attributes:
        t: (T,) output times [s]; n_samples: samples drawn.
        mean: (T, 2) mean north / east (single channel: north, 0) error [m].
        rms: (T, 2) RMS north / east error [m]; drms: (T,) sqrt(rms_N^2 + rms_E^2).
        quantiles: ``{p: (T,) radial-error quantile [m]}``, including 0.5 (CEP50) and 0.95.
        path: ``"linear"`` (random constants) or ``"simulation"`` (noise).
        devices: how many devices shared the samples.
    """

    t: np.ndarray
    n_samples: int
    mean: np.ndarray
    rms: np.ndarray
    drms: np.ndarray
    quantiles: dict
    path: str
    devices: int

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


def _hist_update(counts, radial, r_max):
    """counts (T, B) += histogram of radial (c, T) on [0, r_max(t)]."""
    idx = jnp.clip(jnp.floor(radial / r_max[None, :] * _BINS), 0, _BINS - 1).astype(jnp.int32)
    flat = idx + (jnp.arange(radial.shape[1], dtype=jnp.int32) * _BINS)[None, :]
    return counts.at[flat.reshape(-1)].add(1.0, mode="drop")


def _linear_chunk(key, y, r_max, n_chunk, sampler, sharding, horiz: int):
    u = _draws(key, (n_chunk, y.shape[1]), sampler)
    if sharding is not None:
        u = lax.with_sharding_constraint(u, sharding)
    e = jnp.einsum("cr,tro->cto", u, y[:, :, :horiz])  # (c, T, horiz)
    radial = jnp.sqrt(jnp.sum(e**2, axis=-1))
    counts = _hist_update(jnp.zeros((y.shape[0] * _BINS,), DTYPE), radial, r_max)
    return jnp.sum(e, axis=0), jnp.sum(e**2, axis=0), counts.reshape(y.shape[0], _BINS)


_linear_jit = jax.jit(_linear_chunk, static_argnames=("n_chunk", "sampler", "sharding", "horiz"))


def _sim_chunk(
    key, phi, lq, s0, r_max, t0_phi, t0_l, n_chunk, n_steps, sampler, sharding, horiz: int
):
    k0, k1 = jax.random.split(key)
    n = phi.shape[0]
    z = _draws(k0, (n_chunk, n), sampler) @ s0.T
    if sharding is not None:
        z = lax.with_sharding_constraint(z, sharding)
    # from t = 0 to the first output time
    z = z @ t0_phi.T + _draws(jax.random.fold_in(k1, 0), (n_chunk, n), "normal") @ t0_l.T

    def stats(z, rmax):
        e = z[:, :horiz]
        radial = jnp.sqrt(jnp.sum(e**2, axis=-1))
        idx = jnp.clip(jnp.floor(radial / rmax * _BINS), 0, _BINS - 1).astype(jnp.int32)
        counts = jnp.zeros((_BINS,), DTYPE).at[idx].add(1.0)
        return jnp.sum(e, axis=0), jnp.sum(e**2, axis=0), counts

    first = stats(z, r_max[0])

    def step(z, inp):
        k, rmax = inp
        w = _draws(jax.random.fold_in(k1, k), (n_chunk, n), "normal")
        z = z @ phi.T + w @ lq.T
        return z, stats(z, rmax)

    _, rest = lax.scan(step, z, (jnp.arange(1, n_steps), r_max[1:]))
    return tuple(jnp.concatenate([f[None], r], axis=0) for f, r in zip(first, rest, strict=True))


_sim_jit = jax.jit(
    _sim_chunk, static_argnames=("n_chunk", "n_steps", "sampler", "sharding", "horiz")
)


def _sqrt_psd(m):
    w, v = np.linalg.eigh(0.5 * (m + m.T))
    return v * np.sqrt(np.clip(w, 0.0, None))[None, :]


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
    imu: IMUSpec,
    t,
    latitude,
    *,
    n_samples: int,
    model: str = "local-level",
    initial: covariance.InitialUncertainty | None = None,
    sampler="normal",
    chunk: int | None = None,
    quantiles=(0.5, 0.95),
    attitude=(0.0, 0.0, 0.0),
    vertical: str = "none",
    progress: bool | None = None,
    devices=None,
    earth: Earth = WGS84,
) -> MonteCarlo:
    """Sample the sensor errors, propagate them, and return streaming statistics.

    Args:
        key: a ``jax.random`` key (the run is reproducible from it).
        imu, t, latitude, model, initial, attitude, vertical, earth: as
            :func:`inspro.covariance.covariance`; with noise processes ``t`` must be uniform.
        n_samples: number of samples.
        sampler: ``"normal"``, ``"uniform"`` (same sigma), or ``f(key, shape) -> array`` of
            unit-variance draws (each source's sigma scales them).
        chunk: samples per chunk (default: about 256 MB of working memory).
        quantiles: radial-error probabilities to report (0.5 and 0.95 always included).
        progress: show a progress bar on stderr (default: when the run takes over ~3 s).
        devices: devices to shard the samples over (default: all of ``jax.devices()``).

    Example:
        >>> import jax, numpy as np
        >>> from inspro import montecarlo, sensors, units
        >>> imu = sensors.IMUSpec.from_datasheet(gyro_bias="0.01 deg/h", accel_bias="50 ug")
        >>> mc = montecarlo.monte_carlo(jax.random.PRNGKey(0), imu, np.arange(0, 3601, 600.0),
        ...                             45 * units.DEG, n_samples=20_000)
        >>> mc.drms.shape, mc.path
        ((7,), 'linear')
    """
    ensure_x64()
    if not (isinstance(n_samples, int) and n_samples >= 2):
        raise ValueError(f"n_samples={n_samples!r} must be an integer >= 2")
    if not (sampler in ("normal", "uniform") or callable(sampler)):
        raise ValueError(f"sampler={sampler!r}; expected 'normal', 'uniform' or a callable")
    qs = tuple(sorted({0.5, 0.95, *(float(q) for q in quantiles)}))
    if any(not 0 < q < 1 for q in qs):
        raise ValueError(f"quantiles={quantiles!r} must lie in (0, 1)")
    cov = covariance.covariance(
        imu,
        t,
        latitude,
        model=model,
        initial=initial,
        attitude=attitude,
        vertical=vertical,
        earth=earth,
    )
    t_np = np.atleast_1d(np.asarray(t, dtype=float))
    n_t = t_np.size
    horiz = 1 if model == "single-channel" else 2
    r_max = jnp.asarray(np.maximum(_SPAN * cov.drms, 1e-9), DTYPE)
    if model == "single-channel":
        f, groups, scale, n_nav, _ = covariance._single_channel_system(
            imu, initial or covariance.InitialUncertainty(), float(latitude), earth
        )
    else:
        f, groups, scale, n_nav, _ = covariance._local_level_system(
            imu,
            initial or covariance.InitialUncertainty(),
            float(latitude),
            attitude,
            vertical,
            100.0,
            earth,
        )
    d = np.asarray(scale, dtype=float)
    p0 = sum(g[0] for g in groups.values())
    qc = sum(g[1] for g in groups.values())
    noisy = bool(np.any(qc))
    devs = list(jax.devices() if devices is None else devices)
    mesh = Mesh(np.array(devs), ("samples",)) if len(devs) > 1 else None
    sharding = NamedSharding(mesh, P("samples", None)) if mesh is not None else None
    per_sample = n_t * (horiz * 3 + 2) * 8
    if chunk is None:
        chunk = max(1, min(n_samples, int(256e6 // per_sample)))
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ValueError(f"chunk={chunk!r} must be a positive integer")
    if mesh is not None:
        chunk = max(len(devs), chunk - chunk % len(devs))
    n_chunks = -(-n_samples // chunk)
    total = n_chunks * chunk
    s1 = np.zeros((n_t, horiz))
    s2 = np.zeros((n_t, horiz))
    counts = np.zeros((n_t, _BINS))
    fs = d[:, None] * f / d[None, :]
    if not noisy:
        cols = [
            np.sqrt(np.diag(p0)[j]) * np.eye(len(d))[j] for j in np.flatnonzero(np.diag(p0) > 0)
        ]
        z0 = jnp.asarray(np.array(cols) * d[None, :], DTYPE)
        grid, tparams = _propagation.grid_for(np.asarray(t, dtype=float), np.shape(t))
        y = covariance._resp_jit(jnp.asarray(fs), z0, tparams, grid=grid, n_out=n_nav)
        y = jnp.reshape(y, (n_t, len(cols), n_nav)) / jnp.asarray(d[:n_nav], DTYPE)[None, None, :]
        path = "linear"

        def run(k):
            return _linear_jit(
                k, y, r_max, n_chunk=chunk, sampler=sampler, sharding=sharding, horiz=horiz
            )
    else:
        grid, tparams = _propagation.grid_for(np.asarray(t, dtype=float), np.shape(t))
        if not grid.uniform and n_t > 1:
            raise ValueError("with noise processes the Monte Carlo needs a uniform time grid t")
        dt = float(tparams[1]) if grid.uniform else float(t_np[0])
        norm_f = float(np.linalg.norm(fs, 1))
        phi, qd = covariance._van_loan(
            jnp.asarray(fs),
            jnp.asarray(d[:, None] * qc * d[None, :]),
            dt,
            covariance._doublings(norm_f, dt),
        )
        phi0, qd0 = covariance._van_loan(
            jnp.asarray(fs),
            jnp.asarray(d[:, None] * qc * d[None, :]),
            t_np[0],
            covariance._doublings(norm_f, t_np[0]),
        )
        lq, l0 = _sqrt_psd(np.asarray(qd)), _sqrt_psd(np.asarray(qd0))
        s0 = _sqrt_psd(d[:, None] * p0 * d[None, :])
        unscale = jnp.asarray(d[:horiz], DTYPE)
        path = "simulation"

        def run(k):
            a, b, c = _sim_jit(
                k,
                phi,
                jnp.asarray(lq),
                jnp.asarray(s0),
                r_max * unscale[0],
                phi0,
                jnp.asarray(l0),
                n_chunk=chunk,
                n_steps=n_t,
                sampler=sampler,
                sharding=sharding,
                horiz=horiz,
            )
            return a / unscale, b / unscale**2, c

    started = time.perf_counter()
    bar = None
    for i in range(n_chunks):
        a, b, c = run(jax.random.fold_in(key, i))
        s1 += np.asarray(a)
        s2 += np.asarray(b)
        counts += np.asarray(c)
        elapsed = time.perf_counter() - started
        if bar is None and i == 0 and n_chunks > 1:
            show = progress if progress is not None else elapsed * n_chunks > 3.0
            if show:
                from tqdm import tqdm

                bar = tqdm(total=n_chunks, desc="monte carlo", unit="chunk", file=sys.stderr)
                bar.update(1)
        elif bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    mean = s1 / total
    rms = np.sqrt(s2 / total)
    if horiz == 1:
        mean = np.concatenate([mean, np.zeros_like(mean)], -1)
        rms = np.concatenate([rms, np.zeros_like(rms)], -1)
    return MonteCarlo(
        t=t_np,
        n_samples=total,
        mean=mean,
        rms=rms,
        drms=np.sqrt(np.sum(rms**2, axis=-1)),
        quantiles=_quantiles_from_hist(counts, np.asarray(r_max), qs, total),
        path=path,
        devices=len(devs),
    )
