"""Aided-mission benchmarks (issue 14 targets), in one run:

    python benchmarks/bench_aided_budget.py

1. an aided budget with all 12 IMU sources (bias, instability, random walk, rate random
   walk, scale factor, misalignment of gyros and accelerometers) on the 1 h car mission of
   benchmarks/bench_aided.py (turns and stops, GNSS 1 Hz with a 60 s outage every 10 min,
   R95 <= 20 m at the end of every outage), filter re-design iterations included: target
   <= 30 s warm (the second of two runs in one process);
2. `inspro aided` on that mission file, twice in fresh processes sharing a fresh
   compilation cache: target <= 5 s for the second (warm cache).
"""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LEGS = []
for _ in range(6):  # blocks of 10 min at 15 m/s: a right turn, a 30 s stop, a left turn
    LEGS += [
        '{ duration = "2 min" }', '{ duration = "15 s", turn = "90 deg" }',
        '{ duration = "150 s" }', '{ duration = "15 s", speed = "0 m/s" }',
        '{ duration = "30 s" }', '{ duration = "15 s", speed = "15 m/s" }',
        '{ duration = "2 min" }', '{ duration = "15 s", turn = "-90 deg" }',
        '{ duration = "120 s" }',  # 600 s a block, as OUTAGES assumes
    ]  # fmt: skip
OUTAGES = ", ".join(f'["{10 * k + 9} min", "{10 * k + 10} min"]' for k in range(6))
SOURCES = {
    "gyro_bias": ("0.75 deg/h", 20000), "gyro_instability": ("0.3 deg/h", 5000),
    "arw": ("0.1 deg/sqrt(h)", 10000), "gyro_rrw": ("0.01 deg/h/sqrt(h)", 1000),
    "gyro_scale_factor": ("300 ppm", 3000), "gyro_misalignment": ("50 arcsec", 2000),
    "accel_bias": ("1 mg", 10000), "accel_instability": ("0.1 mg", 3000),
    "vrw": ("0.05 m/s/sqrt(h)", 5000), "accel_rrw": ("10 ug/sqrt(h)", 1000),
    "accel_scale_factor": ("500 ppm", 2000), "accel_misalignment": ("50 arcsec", 2000),
}  # fmt: skip
MISSION = f"""
[mission]
step = "1 s"
[trajectory]
latitude = "45 deg"
speed = "15 m/s"
legs = [{", ".join(LEGS)}]
[imu.gyro]
bias = "0.75 deg/h"
instability = "0.3 deg/h"
correlation_time = "300 s"
random_walk = "0.1 deg/sqrt(h)"
rate_random_walk = "0.01 deg/h/sqrt(h)"
scale_factor = "300 ppm"
misalignment = "50 arcsec"
[imu.accel]
bias = "1 mg"
instability = "0.1 mg"
correlation_time = "120 s"
random_walk = "0.05 m/s/sqrt(h)"
rate_random_walk = "10 ug/sqrt(h)"
scale_factor = "500 ppm"
misalignment = "50 arcsec"
[initial]
attitude = ["1 mrad", "1 mrad", "2 deg"]
velocity = "0.1 m/s"
position = "2 m"
[[aid]]
type = "gnss-position"
sigma = "2 m"
rate = "1 Hz"
outages = [{OUTAGES}]
[[requirement]]
kind = "outage"
statistic = "R95"
bound = "20 m"
""" + "".join(
    f'[sources.{n}]\nreference = "{ref}"\ncost = {cost}\n' for n, (ref, cost) in SOURCES.items()
)


def main() -> None:
    from inspro import aided, budget

    print(
        f"inspro aided-mission benchmarks, {datetime.date.today()}, {platform.machine()}, "
        f"{os.cpu_count()} cores"
    )
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "car-1h-aided.toml"
        path.write_text(MISSION)
        mission = aided.load_mission(path)
        times = []
        for _ in range(2):
            t0 = time.perf_counter()
            result = budget.allocate_aided(mission)
            times.append(time.perf_counter() - t0)
        print(
            f"1. aided budget, {len(mission.sources)} sources, 1 h car: first {times[0]:.1f} s, "
            f"warm {times[1]:.1f} s (target <= 30 s); {result.iterations} filter re-designs, "
            f"converged {result.converged}, re-check met {all(c.met for c in result.checks)}"
        )
        env = dict(os.environ, INSPRO_CACHE_DIR=str(Path(d) / "cache"))
        runs = []
        for _ in range(2):
            t0 = time.perf_counter()
            subprocess.run(
                [str(Path(sys.executable).parent / "inspro"), "aided", str(path)], env=env,
                check=False, capture_output=True,
            )  # fmt: skip
            runs.append(time.perf_counter() - t0)
        print(
            f"2. inspro aided on it, fresh processes: first {runs[0]:.1f} s, second (warm cache) "
            f"{runs[1]:.1f} s (target <= 5 s)"
        )


if __name__ == "__main__":
    main()
