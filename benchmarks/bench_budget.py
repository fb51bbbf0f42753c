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

from inspro import budget, schuler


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


if __name__ == "__main__":
    main()
