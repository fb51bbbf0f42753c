"""Aided-navigation benchmarks (issue 13 targets), with a serial NumPy baseline in the same run.

    python benchmarks/bench_aided.py

A 1 h car trajectory with turns and stops, IMU step 1 s, GNSS position at 1 Hz with a 60 s
outage every 10 min, the 15-state filter (free vertical channel aided by GNSS height), a
truth with 33 states (navigation 9, gyro and accelerometer bias, instability, scale factor,
misalignment on every axis):

1. linear covariance, true + filter covariance, all sources in one run (target <= 1.5 s);
2. the full per-source budget (14 source groups; target <= 3x run 1);
3. gradient of the worst outage's R95 with respect to every truth spec (target <= 5x run 1);
4. Monte Carlo of the actual filter, 1,000 samples (target <= 60 s);
5. a serial NumPy baseline: the same filter on one simulated sample per Python loop
   (step matrices precomputed by inspro), timed on a few samples, scaled to 1,000.
"""

from __future__ import annotations

import datetime
import math
import os
import platform
import time

import jax
import numpy as np

from inspro import aided, units
from inspro._assembly import step_matrices
from inspro.aided.aiding import scenario_and_aiding
from inspro.aided.lincov import prepare_run
from inspro.local_level import Trajectory
from inspro.sensors import IMUSpec

LAT = 45 * units.DEG
TRUTH = IMUSpec.from_datasheet(
    gyro_bias="0.75 deg/h", gyro_instability="0.3 deg/h", gyro_correlation_time="300 s",
    arw="0.1 deg/sqrt(h)", gyro_scale_factor="300 ppm", gyro_misalignment="50 arcsec",
    accel_bias="1 mg", accel_instability="0.1 mg", accel_correlation_time="120 s",
    vrw="0.05 m/s/sqrt(h)", accel_scale_factor="500 ppm", accel_misalignment="50 arcsec",
)  # fmt: skip
INIT = aided.InitialUncertainty(
    attitude=np.array([1e-3, 1e-3, 2 * units.DEG]), velocity=0.1, position=2.0
)


def car_trajectory(duration: float = 3600.0, rate: float = 10.0) -> Trajectory:
    """Blocks of 10 min at 15 m/s: a right turn, a stop of 30 s (1 m/s^2 ramps), a left turn."""
    t = np.arange(0.0, duration + 1e-9, 1.0 / rate)
    tb = t % 600.0
    speed = np.full_like(t, 15.0)
    ramp_down = (tb >= 300) & (tb < 315)
    speed[ramp_down] = 15.0 - (tb[ramp_down] - 300.0)
    speed[(tb >= 315) & (tb < 345)] = 0.0
    ramp_up = (tb >= 345) & (tb < 360)
    speed[ramp_up] = tb[ramp_up] - 345.0
    turn = np.zeros_like(t)
    turn[(tb >= 120) & (tb < 135)] = math.pi / 2 / 15.0
    turn[(tb >= 480) & (tb < 495)] = -math.pi / 2 / 15.0
    heading = np.concatenate([[0.0], np.cumsum(0.5 * (turn[1:] + turn[:-1]) * np.diff(t))])
    vel = np.stack([speed * np.cos(heading), speed * np.sin(heading), 0 * t], -1)
    r = 6378137.0
    lat = (
        LAT + np.concatenate([[0.0], np.cumsum(0.5 * (vel[1:, 0] + vel[:-1, 0]) * np.diff(t))]) / r
    )
    dlon = 0.5 * (vel[1:, 1] + vel[:-1, 1]) / np.cos(lat[1:]) * np.diff(t) / r
    lon = np.concatenate([[0.0], np.cumsum(dlon)])
    roll = np.arctan2(speed * turn, 9.80665)
    att = np.stack([roll, 0 * t, heading], -1)
    return Trajectory(t, lat, lon, 0 * t, vel, att)


def timed(fn, repeat: int = 2):
    fn()
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    print(f"inspro aided benchmark, {datetime.date.today().isoformat()}")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__} on {jax.default_backend()}"
    )
    traj = car_trajectory()
    outages = [(600.0 * k - 60.0, 600.0 * k) for k in range(1, 7)]
    gnss = aided.GNSSPosition(sigma=2.0, rate=1.0, outages=outages)
    kw = dict(measurements=[gnss], step=1.0, initial=INIT, vertical="free")
    t_one, one = timed(lambda: aided.aided_covariance(TRUTH, traj, budget=False, **kw))
    print(
        f"\n1) linear covariance (true + filter), 1 h at 1 s, 33 truth / 15 filter states: {t_one:.2f} s warm (target 1.5 s)"
    )
    t_bud, cov = timed(lambda: aided.aided_covariance(TRUTH, traj, **kw))
    print(
        f"2) per-source budget, {len(cov.contributions)} groups: {t_bud:.2f} s warm = {t_bud / t_one:.1f}x run 1 (target 3x)"
    )
    scale = np.max(np.abs(one.P), axis=(1, 2))[:, None, None]
    print(f"   budget total vs one run: {np.max(np.abs(cov.P - one.P) / scale):.1e} relative")
    worst = max(cov.outages, key=lambda o: o.r95)
    t_grad, grad = timed(lambda: cov.spec_sensitivity(worst.end), repeat=3)
    print(
        f"3) d R95(worst outage end) / d ln sigma, every truth source: {t_grad * 1e3:.1f} ms on the budget run = {(t_bud + t_grad) / t_one:.1f}x run 1 for run + gradient (target 5x)"
    )
    print(
        f"   worst outage ends at {worst.end:.0f} s: R95 {worst.r95:.2f} m, DRMS {worst.drms:.2f} m; largest d R95 / d ln sigma: "
        + ", ".join(
            f"{g} {v:.2f} m" for g, v in sorted(grad.items(), key=lambda kv: -abs(kv[1]))[:3]
        )
    )
    n_mc = 1000
    t0 = time.perf_counter()
    mc = aided.aided_monte_carlo(jax.random.PRNGKey(0), TRUTH, traj, n_samples=n_mc, **kw)
    t_mc_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    mc = aided.aided_monte_carlo(jax.random.PRNGKey(1), TRUTH, traj, n_samples=n_mc, **kw)
    t_mc = time.perf_counter() - t0
    k = cov.index(worst.end)
    print(
        f"4) Monte Carlo of the actual filter, {n_mc} samples: {t_mc:.1f} s warm, {t_mc_first:.1f} s first (target 60 s); "
        f"MC DRMS {mc.drms[k]:.2f} m vs covariance {cov.drms[k]:.2f} m at the worst outage's end"
    )
    # 5) serial NumPy: the same per-step matrices, one sample per Python loop
    run = prepare_run(*scenario_and_aiding(TRUTH, traj, kw, "aided_covariance"))
    steps = jax.jit(jax.vmap(lambda x: step_matrices(run.spec, x, run.arrays)))(run.xs)
    phi, qd, phi_f, qd_f = (
        np.asarray(a) for a in (steps.phi, steps.qd.sum(1), steps.phi_f, steps.qd_f)
    )
    h, h_f, r, r_f, mask = (
        np.asarray(a) for a in (steps.h, steps.h_f, steps.r.sum(1), steps.r_f, steps.mask)
    )
    tmap = np.asarray(run.arrays.tmap)
    rng = np.random.default_rng(0)
    n_base = 2
    t0 = time.perf_counter()
    for _ in range(n_base):
        x = np.zeros(phi.shape[1])  # the initial draw costs nothing next to the loop
        xh = np.zeros(phi_f.shape[1])
        pf = np.asarray(run.arrays.p0_f).copy()
        for kk in range(phi.shape[0]):
            w, v = np.linalg.eigh(qd[kk])
            x = phi[kk] @ x + v @ (np.sqrt(np.clip(w, 0, None)) * rng.standard_normal(len(w)))
            xh = phi_f[kk] @ xh
            pf = phi_f[kk] @ pf @ phi_f[kk].T + qd_f[kk]
            on = mask[kk] > 0
            if on.any():
                hh, hf = h[kk][on], h_f[kk][on]
                z = hh @ x + np.sqrt(np.diag(r[kk])[on]) * rng.standard_normal(on.sum())
                s_ = hf @ pf @ hf.T + r_f[kk][np.ix_(on, on)]
                gain = np.linalg.solve(s_, hf @ pf).T
                xh = xh + gain @ (z - hf @ xh)
                ikh = np.eye(len(xh)) - gain @ hf
                pf = ikh @ pf @ ikh.T + gain @ r_f[kk][np.ix_(on, on)] @ gain.T
            _e = tmap @ x - xh
    t_np = (time.perf_counter() - t0) / n_base * n_mc
    print(
        f"5) serial NumPy filter per sample (same step matrices): {t_np:.0f} s for {n_mc} samples (extrapolated from {n_base}) = {t_np / t_mc:.0f}x the Monte Carlo"
    )


if __name__ == "__main__":
    main()
