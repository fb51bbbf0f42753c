"""Designing the manoeuvre (issue 26 targets): value + gradient against one run, and a
10-parameter design of the 1 h car, in the same run.

    python benchmarks/bench_design.py

The 1 h car of bench_aided.py as closed-form legs (blocks of 10 min at 15 m/s: a right turn,
a stop of 30 s, a left turn), its 33-state truth and 15-state filter, GNSS at 1 Hz with a
60 s outage closing every block, IMU step 1 s:

1. R95 at the worst outage's end, one run (motion_statistic, warm);
2. the same and its gradient with respect to every field of all 54 legs (reverse mode,
   each step's matrices recomputed; target <= 3x run 1); 2') with respect to one field by
   forward mode (what a one-field design runs) and by reverse mode; 2'') the mission's own
   aided run (every source, the whole hour) for scale;
3. a design freeing the turns of the first 10 straight legs within +-90 deg (L-BFGS-B from
   the given legs; target <= 60 s on 2 cores), first (compiling) and again.
"""

from __future__ import annotations

import datetime
import math
import os
import platform
import time

import jax
from bench_aided import INIT, LAT, TRUTH, timed

from inspro import aided
from inspro.local_level import Legs


def car_legs() -> Legs:
    block = [
        (120.0, 15.0, 0.0), (15.0, None, math.pi / 2), (165.0, None, 0.0), (15.0, 0.0, 0.0),
        (30.0, None, 0.0), (15.0, 15.0, 0.0), (120.0, None, 0.0), (15.0, None, -math.pi / 2),
        (105.0, None, 0.0),
    ]  # fmt: skip
    return Legs.build(LAT, block * 6, speed=15.0)


def main() -> None:
    print(f"inspro design benchmark, {datetime.date.today().isoformat()}")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__} on {jax.default_backend()}"
    )
    legs = car_legs()
    outages = [(600.0 * k - 60.0, 600.0 * k) for k in range(1, 7)]
    gnss = aided.GNSSPosition(sigma=2.0, rate=1.0, outages=outages)
    kw = dict(measurements=[gnss], step=1.0, initial=INIT, vertical="free")
    cov = aided.aided_covariance(TRUTH, legs, budget=False, **kw)
    worst = max(cov.outages, key=lambda o: o.r95)
    r95 = aided.motion_statistic(TRUTH, legs, time=worst.end, **kw)
    t_one, value = timed(lambda: jax.block_until_ready(r95(legs)), repeat=3)
    print(f"\n1) R95 at {worst.end:.0f} s, one run: {t_one:.2f} s warm (R95 {float(value):.3f} m)")
    t_vg, (_v, g) = timed(lambda: jax.block_until_ready(r95.value_and_grad(legs)), repeat=3)
    print(
        f"2) value + gradient w.r.t. all {sum(x.size for x in jax.tree.leaves(legs))} leg fields: {t_vg:.2f} s "
        f"warm = {t_vg / t_one:.1f}x run 1 (target 3x); largest d R95 / d turn "
        f"{float(abs(g.turn).max()):.3g} m/rad"
    )
    one = [("turn", 0)]
    t_fw, _ = timed(lambda: r95.value_and_partials(legs, one), repeat=3)
    t_rv, _ = timed(lambda: r95.value_and_partials(legs, one * 2), repeat=3)  # reverse
    print(
        f"2') value + one derivative (a one-field design): forward mode {t_fw:.2f} s = "
        f"{t_fw / t_one:.1f}x run 1; reverse {t_rv:.2f} s = {t_rv / t_one:.1f}x"
    )
    t_mission, _ = timed(lambda: aided.aided_covariance(TRUTH, legs, **kw), repeat=3)
    print(
        f"2'') the mission's aided run (aided_covariance, every source, the whole hour): "
        f"{t_mission:.2f} s; value + gradient = {t_vg / t_mission:.2f}x of it"
    )
    straight = [k for k in range(legs.duration.shape[0]) if float(legs.turn[k]) == 0.0][:10]
    free = [("turn", k, -math.pi / 2, math.pi / 2) for k in straight]
    for label in ("first", "again"):
        t0 = time.perf_counter()
        d = aided.design_motion(
            TRUTH, legs, free=free, starts=1, statistic="r95", time=worst.end, **kw
        )
        took = time.perf_counter() - t0
        print(
            f"3) 10-parameter design ({label}): {took:.1f} s (target 60 s), {d.iterations} "
            f"iterations, {d.evaluations} evaluations, converged {d.converged}; R95 "
            f"{d.objective_before:.3f} -> {d.objective_after:.3f} m"
        )


if __name__ == "__main__":
    main()
