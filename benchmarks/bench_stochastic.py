"""Covariance and Monte Carlo benchmarks (issue targets) against a serial NumPy baseline.

    python benchmarks/bench_stochastic.py

1. covariance, 3D model + sensor states (biases, Gauss-Markov, random walks, scale factor,
   misalignment), 8 h at 1 s: warm time (target <= 0.5 s);
2. Monte Carlo with constant random biases (all 3D sources), 1,000,000 samples, 8 h on a
   1 min grid, with CEP / R95 at every output time: time and peak memory (targets 10 s, 4 GB);
3. Monte Carlo with noise (random walks, Gauss-Markov), 8 h at 1 s: time per 1,000 samples,
   extrapolated to 10,000 (target <= 60 s);
baseline: a serial Python loop over samples of a NumPy discrete propagator (z <- Phi z + L w),
timed on a subset and extrapolated.
"""

from __future__ import annotations

import datetime
import os
import platform
import resource
import time

import jax
import numpy as np

from inspro import covariance, montecarlo, units
from inspro.sensors import IMUSpec

LAT = 45 * units.DEG
FULL = IMUSpec.from_datasheet(
    gyro_bias="0.01 deg/h", gyro_instability="0.005 deg/h", arw="0.002 deg/sqrt(h)",
    gyro_scale_factor="5 ppm", gyro_misalignment="5 arcsec",
    accel_bias="50 ug", accel_instability="20 ug", vrw="0.005 m/s/sqrt(h)",
    accel_scale_factor="50 ppm", accel_misalignment="10 arcsec",
)  # fmt: skip
CONST = IMUSpec.from_datasheet(
    gyro_bias="0.01 deg/h", gyro_scale_factor="5 ppm", gyro_misalignment="5 arcsec",
    accel_bias="50 ug", accel_scale_factor="50 ppm", accel_misalignment="10 arcsec",
)  # fmt: skip
NOISE = IMUSpec.from_datasheet(
    gyro_bias="0.01 deg/h", gyro_instability="0.005 deg/h", arw="0.002 deg/sqrt(h)",
    accel_bias="50 ug", accel_instability="20 ug", vrw="0.005 m/s/sqrt(h)",
)  # fmt: skip


def main() -> None:
    print(f"inspro stochastic benchmark, {datetime.date.today().isoformat()}")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__} on {jax.default_backend()}"
    )
    t1 = np.arange(0.0, 8 * units.HOUR + 1, 1.0)
    covariance.covariance(FULL, t1, LAT)
    t0 = time.perf_counter()
    covariance.covariance(FULL, t1, LAT)
    print(
        f"\n1) covariance, 3D + 30 sensor states, 8 h at 1 s (28,801 times): {time.perf_counter() - t0:.2f} s warm (target 0.5 s)"
    )

    tm = np.arange(0.0, 8 * units.HOUR + 1, 60.0)
    montecarlo.monte_carlo(jax.random.PRNGKey(0), CONST, tm, LAT, n_samples=1000, progress=False)
    t0 = time.perf_counter()
    mc = montecarlo.monte_carlo(
        jax.random.PRNGKey(1), CONST, tm, LAT, n_samples=1_000_000, progress=False
    )
    dt_mc = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    print(
        f"2) Monte Carlo, constant random biases (24 sources), 1,000,000 samples, 481 times, CEP/R95 each: {dt_mc:.2f} s, peak RSS {peak:.2f} GB (targets 10 s, 4 GB)"
    )
    print(
        f"   8 h CEP50 {mc.cep50[-1] / units.NMI:.3f} nmi (covariance {covariance.covariance(CONST, tm, LAT).cep50[-1] / units.NMI:.3f})"
    )

    montecarlo.monte_carlo(
        jax.random.PRNGKey(0), NOISE, t1, LAT, n_samples=100, chunk=100, progress=False
    )
    n_sub = 1000
    t0 = time.perf_counter()
    montecarlo.monte_carlo(
        jax.random.PRNGKey(2), NOISE, t1, LAT, n_samples=n_sub, chunk=n_sub, progress=False
    )
    dt_noise = time.perf_counter() - t0
    print(
        f"3) Monte Carlo with noise, 8 h at 1 s: {dt_noise:.1f} s per {n_sub} samples -> {dt_noise * 10:.0f} s for 10,000 (target 60 s)"
    )

    # baseline: serial NumPy loop over samples of the same discrete system
    f, groups, scale, _n_nav, _ = covariance._local_level_system(
        NOISE,
        covariance.InitialUncertainty(),
        LAT,
        (0, 0, 0),
        "none",
        100.0,
        __import__("inspro").WGS84,
    )
    d = np.asarray(scale)
    fs = d[:, None] * f / d[None, :]
    qc = sum(g[1] for g in groups.values())
    phi, qd = (
        np.asarray(x)
        for x in covariance._van_loan(
            __import__("jax").numpy.asarray(fs),
            __import__("jax").numpy.asarray(d[:, None] * qc * d[None, :]),
            1.0,
            0,
        )
    )
    lq = montecarlo._sqrt_psd(qd)
    rng = np.random.default_rng(0)
    n_base = 3
    t0 = time.perf_counter()
    for _ in range(n_base):
        z = np.zeros(fs.shape[0])
        for _k in range(t1.size - 1):
            z = phi @ z + lq @ rng.standard_normal(fs.shape[0])
    dt_base = (time.perf_counter() - t0) / n_base
    print(
        f"   baseline NumPy loop: {dt_base:.2f} s per sample -> {dt_base * 10_000 / 3600:.1f} h for 10,000 ({dt_base * 10_000 / (dt_noise * 10):.0f}x slower)"
    )


if __name__ == "__main__":
    main()
