"""Benchmark of the budget layer on the built-in study (4 h at 45 deg N, 1 nmi/h at 95 %).

    python benchmarks/bench_budget.py

Measures: the first continuous allocation (sensitivities through the jitted propagator,
cvxpy canonicalisation, Clarabel solve), a warm re-solve, a 50-point Pareto front, the
catalog MILP, and the baseline a user writes today: grid search over every combination of
catalog grades, each checked with the forward model (schuler.propagate per source).
"""

from __future__ import annotations

import datetime
import itertools
import os
import platform
import time

import jax
import numpy as np
from _budget3d import budgets_3d, sources_3d

from inspro import budget, catalog, schuler, units


def main() -> None:
    study = budget.load_study()
    print(f"inspro budget benchmark, {datetime.date.today().isoformat()}")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}, {jax.default_backend()}"
    )
    m, r = study.mission, study.requirement
    t0 = time.perf_counter()
    allocator = budget.Allocator(m, r, study.sources)
    first = allocator.solve()
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    allocator.solve(1.1)
    t_warm = time.perf_counter() - t0
    t0 = time.perf_counter()
    allocator.pareto(np.geomspace(0.5, 4.0, 50))
    t_pareto = time.perf_counter() - t0
    fixed = {s: sb.fixed for s, sb in study.sources.items() if sb.fixed is not None}
    budget.allocate_catalog(m, r, study.catalog, study.slots, fixed)  # warm the JAX part
    t0 = time.perf_counter()
    cat = budget.allocate_catalog(m, r, study.catalog, study.slots, fixed)
    t_milp = time.perf_counter() - t0

    # baseline: grid search over grades with the forward model
    t0 = time.perf_counter()
    times = first.times
    k = budget.STATISTICS[r.statistic]
    best = (np.inf, None)
    grades = list(study.catalog.grades)
    for combo in itertools.product(grades, repeat=len(study.slots)):
        specs = dict(fixed)
        for slot, grade in zip(study.slots, combo, strict=True):
            for s in study.slots[slot]:
                specs[s] = study.catalog.spec(grade, s)
        x = [
            np.asarray(
                schuler.propagate(schuler.ChannelErrors(**{s: v}), times, m.latitude).position
            )
            for s, v in specs.items()
        ]
        err = k * np.sqrt(sum(v**2 for v in x))
        cost = sum(study.catalog.cost(g, slot) for slot, g in zip(study.slots, combo, strict=True))
        if np.all(err <= r.bound_at(times)) and cost < best[0]:
            best = (cost, combo)
    t_grid = time.perf_counter() - t0
    n_free, n_t = len(allocator.free), len(times)
    print(
        f"continuous, {n_free} free sources x {n_t} constraint times: first {t_first:.2f} s (incl. JAX compile), warm re-solve {t_warm * 1e3:.0f} ms"
    )
    print(f"Pareto front, 50 points: {t_pareto:.2f} s")
    print(
        f"catalog MILP, {len(study.slots)} slots x {len(grades)} grades: {t_milp * 1e3:.0f} ms (cost {cat.cost:,.0f})"
    )
    print(
        f"baseline grid search with the forward model, {len(grades) ** len(study.slots)} combinations: {t_grid:.2f} s ({t_grid / t_milp:.1f}x the MILP; same answer: {best[0] == cat.cost})"
    )


def bench_3d() -> None:
    print("\n3D model, 12 sources (gyro/accel biases per body axis, initial attitude/velocity")
    print("per NED axis), 8 h at 45 deg N, 500 constraint times, 1 nmi/h at 95 % (DRMS rule)")
    t0 = time.perf_counter()
    times, sens = sources_3d(8 * units.HOUR, 45 * units.DEG, 500)
    t_sens = time.perf_counter() - t0
    req = budget.Requirement(
        profile=tuple(zip(times, np.maximum(times, 3600.0) * units.NMI_PER_HOUR, strict=False)),
        statistic="95%",
    )
    t0 = time.perf_counter()
    allocator = budget.Allocator.from_sensitivities(times, sens, req, budgets_3d())
    result = allocator.solve()
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    allocator.pareto(np.geomspace(0.5, 4.0, 50))
    t_pareto = time.perf_counter() - t0
    # catalog MILP: 6 slots (one gyro and one accelerometer per body axis) x 5 grades
    cat = catalog.load()
    slots = {f"gyro_{a}": (f"gyro_{a}",) for a in "xyz"} | {
        f"accel_{a}": (f"accel_{a}",) for a in "xyz"
    }

    def spec(grade, source):
        return cat.spec(grade, "eps_g" if source.startswith("gyro") else "eps_a")

    def cost_of(grade, slot):
        return cat.cost(grade, "gyro" if slot.startswith("gyro") else "accelerometer") / 3

    fixed = {f"att0_{a}": 5 * units.ARCSEC for a in "NE"} | {"att0_D": 2 * units.ARCMIN}
    fixed |= {f"vel0_{a}": 0.02 for a in "NED"}
    place = {k: budget.SourceBudget(reference=1.0, cost=1.0) for k in slots} | {
        k: budget.SourceBudget(fixed=v) for k, v in fixed.items()
    }
    alloc_cat = budget.Allocator.from_sensitivities(times, sens, req, place)
    t0 = time.perf_counter()
    milp = budget.catalog_milp(alloc_cat, list(cat.grades), slots, spec, cost_of, fixed)
    t_milp = time.perf_counter() - t0
    # baseline: grid search over all 5^6 grade combinations with the forward model
    grades = list(cat.grades)
    t0 = time.perf_counter()
    k = budget.STATISTICS[req.statistic]
    bound = np.asarray(req.bound_at(times))
    fixed_var = sum((sens[s] * v) ** 2 for s, v in fixed.items())
    best = np.inf
    combos = list(__import__("itertools").product(grades, repeat=6))
    sample = combos[:: max(1, len(combos) // 500)]
    for combo in sample:
        var = fixed_var + sum(
            (sens[s] * spec(g, s)) ** 2 for (s,), g in zip(slots.values(), combo, strict=True)
        )
        if np.all(k * np.sqrt(var) <= bound):
            best = min(best, sum(cost_of(g, sl) for sl, g in zip(slots, combo, strict=True)))
    t_grid = (time.perf_counter() - t0) * len(combos) / len(sample)
    print(f"   sensitivities (jacfwd through the 3D propagator, incl. compile): {t_sens:.2f} s")
    print(
        f"   continuous, 12 sources x 500 times, first solve (canonicalise + solve): {t_first:.2f} s (target <= 1 s); feasible {result.feasible}, cost {result.cost:,.0f}"
    )
    print(f"   Pareto front, 50 points: {t_pareto:.2f} s (target <= 10 s)")
    print(
        f"   catalog MILP, 6 slots x 5 grades: {t_milp * 1e3:.0f} ms (target <= 2 s); {milp.grades if milp.feasible else milp.diagnosis}"
    )
    print(
        f"   baseline grid search over 5^6 = {len(combos)} combinations with the forward model (vectorised rows, extrapolated from {len(sample)}): {t_grid:.2f} s ({t_grid / t_milp:.0f}x the MILP)"
    )


def bench_sweep():
    """A 100-point what-if sweep of the built-in study (3D): latitude x duration."""
    study = budget.load_study()
    budget.sweep(study, latitude=[0.5], catalog=False)  # warm the compiled forward model
    t0 = time.perf_counter()
    s = budget.sweep(
        study,
        latitude=np.radians(np.linspace(0, 80, 10)),
        duration=np.linspace(2, 10, 10) * 3600.0,
        catalog=False,
    )
    dt = time.perf_counter() - t0
    print(
        f"   sweep, 100 combinations (10 latitudes x 10 durations), warm: {dt:.1f} s ({1e3 * dt / len(s):.0f} ms per row)"
    )


if __name__ == "__main__":
    main()
    bench_3d()
    bench_sweep()
