"""Tuning the filter (issue 27 targets): one evaluation (value + Jacobian) against one run,
the example's tuning, and the 1 h car with 6 knobs and 3 truths, in the same run.

    python benchmarks/bench_tune.py            # the example and the evaluation ratio
    python benchmarks/bench_tune.py --car      # also the 1 h car (long: minutes)

1. examples/land-tuning.toml: one aided run of its mission (the total only, warm) and one
   evaluation of the tuning (the five knobs' values and forward-mode Jacobian, warm):
   target value + gradient <= 3x one run;
2. the example's whole tuning, first (compiling) and again;
3. (--car) the 1 h car of bench_aided.py as closed-form legs (bench_design.py), GNSS at 1 Hz
   with a 60 s outage every 10 min, 6 knobs, 3 truths (the IMU and its gyro instability
   at 0.5x and 2x), the worst of the three, consistent at every step, the whole tuning,
   first and again (~5 min each): target <= 2 min on 2 cores.
"""

from __future__ import annotations

import dataclasses
import datetime
import os
import platform
import sys
import time
from pathlib import Path

import jax
from bench_aided import INIT, TRUTH, timed
from bench_design import car_legs

from inspro import Scenario, aided
from inspro.aided import tune_plan

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    print(f"inspro tune benchmark, {datetime.date.today().isoformat()}")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__} on "
        f"{jax.default_backend()}"
    )
    mission, plan = tune_plan.load_tune(ROOT / "examples" / "land-tuning.toml")
    t_run, _ = timed(lambda: mission.run(budget=False), repeat=3)
    t0 = time.perf_counter()
    t = tune_plan.tune_mission(mission, plan)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    t = tune_plan.tune_mission(mission, plan)
    again = time.perf_counter() - t0
    per_eval = again / max(t.evaluations + 1, 1)
    print(f"\n1) one aided run (total only): {t_run:.2f} s warm")
    print(
        f"   one evaluation (5 knobs, value + Jacobian), from the tuning's average: "
        f"{per_eval:.2f} s = {per_eval / t_run:.1f}x one run (target 3x)"
    )
    print(
        f"2) the example's tuning: {first:.1f} s first, {again:.1f} s again; {t.iterations} "
        f"iterations, {t.evaluations} evaluations, converged {t.converged}; R95 "
        f"{t.objective_before:.3f} -> {t.objective_after:.3f} m"
    )
    if "--car" not in sys.argv:
        return
    legs = car_legs()
    outages = [(600.0 * k - 60.0, 600.0 * k) for k in range(1, 7)]
    gnss = aided.GNSSPosition(sigma=2.0, rate=1.0, outages=outages)
    scenario = Scenario(TRUTH, legs, step=1.0, initial=INIT, vertical="free")
    g = TRUTH.gyro
    truths = [
        dataclasses.replace(TRUTH, gyro=dataclasses.replace(g, instability=k * g.instability))
        for k in (0.5, 2.0)
    ]
    knobs = {
        "arw": (1e-6, 1e-2), "vrw": (1e-5, 1e-1), "gyro_bias": (1e-7, 1e-3),
        "accel_bias": (1e-4, 1e-1), "gyro_rate_random_walk": (1e-10, 1e-4),
        "GNSS position noise": (0.5, 20.0),
    }  # fmt: skip
    for label in ("first", "again"):
        t0 = time.perf_counter()
        c = aided.tune_filter(
            scenario, aided.Aiding([gnss]), knobs=knobs, truths=truths, over="worst",
            time=outages[-1][1],
        )  # fmt: skip
        took = time.perf_counter() - t0
        print(
            f"3) the 1 h car, 6 knobs, 3 truths (worst), the whole tuning ({label}): {took:.0f} s "
            f"(target 120 s); {c.iterations} iterations, {c.evaluations} evaluations, "
            f"{took / max(c.evaluations, 1):.1f} s an evaluation (with the given and tuned "
            f"runs); converged {c.converged}; worst R95 {c.objective_before:.4f} -> "
            f"{c.objective_after:.4f} m"
        )


if __name__ == "__main__":
    main()
