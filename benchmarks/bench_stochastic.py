"""Covariance and Monte Carlo benchmarks (issue targets) against a serial NumPy baseline.

    python benchmarks/bench_stochastic.py

1. covariance, 3D model + sensor states (biases, Gauss-Markov, random walks, scale factor,
   misalignment), 8 h at 1 s: warm time (target <= 0.5 s);
2. Monte Carlo with constant random biases (all 3D sources), 1,000,000 samples, 8 h on a
   1 min grid, with CEP / R95 at every output time: time and peak memory (targets 10 s, 4 GB);
3. Monte Carlo with noise (random walks, Gauss-Markov), 10,000 samples, 8 h at 1 s, radial
   quantiles at every second: first call (with compilation) and warm (target <= 60 s); and the
   same with JAX's own threefry normals (``generator="threefry"``, 2,000 samples, scaled);
baselines, timed on a few samples and extrapolated to 10,000: a serial Python loop over
samples of a NumPy discrete propagator (z <- Phi z + L w), and python-ins's
``propagate_errors`` per sample, fed a per-second sensor-error series of the same spec
(bias + Gauss-Markov + white noise held over each second; python-ins has no noise model).
"""

from __future__ import annotations

import datetime
import math
import os
import platform
import resource
import time

import jax
import numpy as np

from inspro import _linear, covariance, montecarlo, units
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

    kw = dict(n_samples=10_000, progress=False)
    t0 = time.perf_counter()
    montecarlo.monte_carlo(jax.random.PRNGKey(0), NOISE, t1, LAT, **kw)
    cold = time.perf_counter() - t0
    t0 = time.perf_counter()
    mcn = montecarlo.monte_carlo(jax.random.PRNGKey(2), NOISE, t1, LAT, **kw)
    dt_noise = time.perf_counter() - t0
    cov_n = covariance.covariance(NOISE, t1, LAT)
    print(
        f"3) Monte Carlo with noise, 10,000 samples, 8 h at 1 s (28,801 times): {dt_noise:.1f} s warm, {cold:.1f} s first call (target 60 s)"
    )
    print(
        f"   8 h DRMS {mcn.drms[-1]:.0f} m (covariance {cov_n.drms[-1]:.0f} m), CEP50 {mcn.cep50[-1]:.0f} m (covariance {cov_n.cep50[-1]:.0f} m)"
    )
    kw = dict(n_samples=2000, progress=False, generator="threefry")
    montecarlo.monte_carlo(jax.random.PRNGKey(0), NOISE, t1, LAT, **kw)
    t0 = time.perf_counter()
    montecarlo.monte_carlo(jax.random.PRNGKey(2), NOISE, t1, LAT, **kw)
    dt_tf = (time.perf_counter() - t0) * 5
    print(
        f"   with generator='threefry' (jax.random.normal, float64): {dt_tf:.0f} s for 10,000 ({dt_tf / dt_noise:.1f}x the default)"
    )

    # baseline: serial NumPy loop over samples of the same discrete system
    system = covariance.augmented_system(NOISE, LAT)
    d = np.asarray(system.scale)
    fs = d[:, None] * system.F / d[None, :]
    qc = sum(g[1] for g in system.groups.values())
    phi, qd = (
        np.asarray(x)
        for x in _linear.van_loan(
            __import__("jax").numpy.asarray(fs),
            __import__("jax").numpy.asarray(d[:, None] * qc * d[None, :]),
            1.0,
            0,
        )
    )
    lq = _linear.psd_factor(qd)
    rng = np.random.default_rng(0)
    n_base = 3
    t0 = time.perf_counter()
    for _ in range(n_base):
        z = np.zeros(fs.shape[0])
        for _k in range(t1.size - 1):
            z = phi @ z + lq @ rng.standard_normal(fs.shape[0])
    dt_base = (time.perf_counter() - t0) / n_base
    print(
        f"   baseline NumPy loop: {dt_base:.2f} s per sample -> {dt_base * 10_000 / 3600:.1f} h for 10,000 ({dt_base * 10_000 / dt_noise:.0f}x slower)"
    )
    dt_pyins = pyins_per_sample(t1, n=2)
    print(
        f"   baseline python-ins propagate_errors: {dt_pyins:.2f} s per sample -> {dt_pyins * 10_000 / 3600:.1f} h for 10,000 ({dt_pyins * 10_000 / dt_noise:.0f}x slower)"
    )


def pyins_per_sample(t, n):
    """Seconds per sample of python-ins's propagate_errors on a per-second error series."""
    try:
        import pandas as pd
        from pyins import error_model
    except ImportError:  # the bench extra is not installed
        return float("nan")
    tr = pd.DataFrame(index=t)
    tr["lat"], tr["lon"], tr["alt"] = 45.0, 0.0, 0.0
    tr["VN"], tr["VE"], tr["VD"] = 0.0, 0.0, 0.0
    tr["roll"], tr["pitch"], tr["heading"] = 0.0, 0.0, 0.0
    rng = np.random.default_rng(0)
    dt = float(t[1] - t[0])

    def series(bias, instability, tau, white):
        """(T, 3): constant + first-order Gauss-Markov + white noise held over each step."""
        a = np.exp(-dt / np.asarray(tau))
        gm = np.zeros((t.size, 3))
        drive = instability * math.sqrt(1 - a * a) * rng.standard_normal((t.size, 3))
        for k in range(1, t.size):
            gm[k] = a * gm[k - 1] + drive[k]
        return (
            bias * rng.standard_normal(3)
            + gm
            + white / math.sqrt(dt) * rng.standard_normal((t.size, 3))
        )

    g, acc = NOISE.gyro, NOISE.accel
    spent = 0.0
    for _ in range(n):
        gyro = series(g.bias, g.instability, g.correlation_time, g.random_walk)
        accel = series(acc.bias, acc.instability, acc.correlation_time, acc.random_walk)
        t0 = time.perf_counter()
        error_model.propagate_errors(tr, gyro_error=gyro, accel_error=accel, with_altitude=False)
        spent += time.perf_counter() - t0
    return spent / n


if __name__ == "__main__":
    main()
