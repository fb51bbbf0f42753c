"""Trade-study benchmarks (issue 30), in one run:

    python benchmarks/bench_sweep.py [--cases 200]

1. a 200-case aided sweep (the land vehicle of examples/land-odometer-aided.toml: 5 IMU
   grades x 5 latitudes x 4 GNSS noises x odometer on / off), serial in this process against
   a Dask LocalCluster of 2 worker processes (the cluster's start and its workers' first
   compiles included, reported apart), the same table;
2. the overhead a case costs on each executor: a sweep whose cases fail at once (a bad value,
   read and refused before any analysis), per case.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def _plan(cases: int):
    from inspro import sweep

    axes = {
        "imu.grade": ["consumer", "industrial", "tactical", "navigation", "strategic"],
        "trajectory.latitude": ["0 deg", "20 deg", "40 deg", "60 deg", "80 deg"],
        "aid.0.sigma": ["0.5 m", "1 m", "2 m", "5 m"],
        "aid.1": ["on", "off"],
    }
    plan = sweep.sweep_plan(ROOT / "examples" / "land-odometer-aided.toml", axes)
    assert len(plan) == 200
    if cases < 200:  # the first grades' cases
        keep = max(1, cases // 40)
        plan = sweep.sweep_plan(
            ROOT / "examples" / "land-odometer-aided.toml",
            axes | {"imu.grade": axes["imu.grade"][:keep]},
        )
    return plan


def main() -> None:
    from inspro import sweep

    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=200)
    args = ap.parse_args()
    print(
        f"inspro sweep benchmarks, {datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC, "
        f"{platform.machine()}, {os.cpu_count()} cores"
    )
    plan = _plan(args.cases)
    sweep.run_sweep(sweep.sweep_plan(plan.where, {"imu.grade": ["tactical"]}))  # compile once
    t0 = time.perf_counter()
    serial = sweep.run_sweep(plan)
    t_serial = time.perf_counter() - t0
    n = len(plan)
    print(f"1. {n}-case aided sweep, serial: {t_serial:.1f} s ({1e3 * t_serial / n:.0f} ms a case)")
    t0 = time.perf_counter()
    client = sweep.dask_client(2)
    t_start = time.perf_counter() - t0
    try:
        client.run(lambda: __import__("inspro.aided"))  # the workers import inspro
        t0 = time.perf_counter()
        first = sweep.run_sweep(plan, executor=client)
        t_first = time.perf_counter() - t0
        t0 = time.perf_counter()
        again = sweep.run_sweep(plan, executor=client)
        t_again = time.perf_counter() - t0
        same = all(
            np.array_equal(np.asarray(serial.columns[k]), np.asarray(c))
            if np.asarray(c).dtype.kind != "f"
            else np.array_equal(serial.columns[k], c, equal_nan=True)
            for t in (first, again)
            for k, c in t.columns.items()
        )
        print(
            f"   Dask, 2 local workers: {t_first:.1f} s the first time (their compiles), "
            f"{t_again:.1f} s warm = {t_serial / t_again:.2f}x; the cluster's start "
            f"{t_start:.1f} s; the same table: {same}"
        )
        bad = sweep.sweep_plan(plan.where, {"aid.0.sigma": [f"{k} parsecs" for k in range(200)]})
        t0 = time.perf_counter()
        sweep.run_sweep(bad)
        o_serial = (time.perf_counter() - t0) / len(bad)
        t0 = time.perf_counter()
        sweep.run_sweep(bad, executor=client)
        o_dask = (time.perf_counter() - t0) / len(bad)
        print(
            f"2. a case that fails at once (reading and refusing the file): serial "
            f"{1e3 * o_serial:.1f} ms, Dask {1e3 * o_dask:.1f} ms a case (2 workers)"
        )
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()


if __name__ == "__main__":
    sys.exit(main())
