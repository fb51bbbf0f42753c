r"""Budgets on aided missions: the cheapest IMU specs that meet outage (and aided-accuracy)
requirements of a Kalman-filtered INS, with the filter designed for the specs it gets.

With the filter's gains fixed, the true covariance of the estimation error is linear in every
source group's variance, P = sum_g (s_g / s_g0)^2 C_g, so the horizontal DRMS^2 is linear in
the squared specs and the convex allocator applies unchanged (rows S_g = DRMS_g / s_g0, the
statistic as a factor on the DRMS valid for any error ellipse: R95 <= 1.960 DRMS, CEP50 <=
0.833 DRMS). But the filter is designed for the IMU it is given (its bias states, its noise
model), so its gains move with the specs: :func:`allocate_aided` re-designs the filter for
the allocated specs, recomputes the rows and solves again until the specs settle (a fixed
point; the iterations and whether they converged are reported; a spec seen walking to one
of its limits is sent there, :data:`WALK`). The final allocation is
re-checked by the aided covariance analysis with the filter designed for it, on the exact
statistics, at every time a requirement holds at (every IMU step of every outage).

:func:`choose_grades` answers the catalog question ("which grade is enough for a 60 s outage
under 10 m?") by analysing the grade combinations cheapest first.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import TYPE_CHECKING

import numpy as np

from .. import sources as registry
from .allocate import Allocation, Allocator
from .specs import STATISTICS_RADIAL, Requirement, SourceBudget

if TYPE_CHECKING:
    from ..aided import AidedCovariance
    from ..sensors import IMUSpec

__all__ = ["AidedBudget", "GradeChoice", "allocate_aided", "choose_grades"]

_K = {"R95": STATISTICS_RADIAL["95%"], "DRMS": 1.0, "CEP50": STATISTICS_RADIAL["CEP50"]}
#: Constraint times per requirement at most (subsampled uniformly; the re-check sees all).
MAX_CONSTRAINT_TIMES = 400
#: The IMU sources an aided budget allocates (the registry's).
_AIDED = {s.key: s for s in registry.IMU if registry.AIDED in s.models}


@dataclasses.dataclass(frozen=True)
class AidedBudget:
    """Result of :func:`allocate_aided`.

    Attributes:
        allocation: the last :class:`~inspro.budget.Allocation` (specs SI, costs, shares).
        imu: the allocated :class:`inspro.sensors.IMUSpec`.
        iterations: filter re-designs made; converged: whether the specs settled (relative
            change below the tolerance); history: the specs ``{source: SI}`` of every
            iteration (the first: the references the first filter was designed for).
        run: the re-check, an :class:`inspro.aided.AidedCovariance` of the allocated IMU with
            the filter designed for it; checks: each requirement on it
            (:class:`inspro.aided.mission.RequirementCheck`).
    """

    allocation: Allocation
    imu: IMUSpec
    iterations: int
    converged: bool
    history: tuple
    run: AidedCovariance
    checks: tuple

    @property
    def feasible(self) -> bool:
        """The allocation was found and its re-check meets every requirement."""
        return self.allocation.feasible and all(c.met for c in self.checks)


def _imu_with(imu, specs: dict):
    """``imu`` with each allocated source's field set on all three axes."""
    for name, value in specs.items():
        if name in _AIDED:
            triad, field = _AIDED[name].triad, _AIDED[name].field
            sensor = dataclasses.replace(getattr(imu, triad), **{field: float(value)})
            imu = dataclasses.replace(imu, **{triad: sensor})
    return imu


def _constraints(mission, run):
    """(times [s], 1-sigma bounds [m]): every requirement's times (subsampled to at most
    :data:`MAX_CONSTRAINT_TIMES`, each outage's end kept), its bound over the statistic's
    factor on the DRMS; where requirements share a time the tighter bound."""
    bounds: dict[float, float] = {}
    for req in mission.requirements:
        idx = np.flatnonzero(req.mask(run.t, run.outages))
        if idx.size == 0:
            continue
        keep = idx[
            np.unique(
                np.linspace(0, idx.size - 1, min(idx.size, MAX_CONSTRAINT_TIMES))
                .round()
                .astype(int)
            )
        ]
        if req.kind == "outage":  # every outage's end is a constraint time
            keep = np.union1d(
                keep, np.intersect1d(np.array([run.index(o.end) for o in run.outages], int), idx)
            )
        for k in keep:
            t = float(run.t[k])
            b = float(req.bound_at(np.array([t]))[0]) / _K[req.statistic]
            bounds[t] = min(bounds.get(t, math.inf), b)
    if not bounds:
        raise ValueError("the mission has no requirement that applies to any of its times")
    times = np.array(sorted(bounds))
    return times, np.array([bounds[t] for t in times])


def _rows(run, times) -> dict:
    """``{group: (T,) DRMS [m]}`` of every source group at ``times``."""
    idx = [run.index(t) for t in times]
    return {g: np.sqrt(np.maximum(v[idx], 0.0)) for g, v in run.horizontal_variance.items()}


def allocate_aided(
    mission, *, max_iterations: int = 8, tolerance: float = 1e-3, progress=None
) -> AidedBudget:
    """Cheapest specs of ``mission.sources`` meeting ``mission.requirements`` with the
    filter re-designed for them (see the module docstring).

    Args:
        mission: an :class:`inspro.aided.mission.AidedMission` with requirements and
            ``sources`` (``{name of AIDED_SOURCES: SourceBudget}``; sources not listed keep
            the mission IMU's values and consume their part of the budget).
        max_iterations: filter re-designs at most.
        tolerance: relative change of every spec below which the iteration has settled.
        progress: an :class:`inspro.progress.ProgressMeter` (one step per analysis).
    """
    from ..aided.mission import check_requirements
    from ..progress import as_meter

    if not mission.sources:
        raise ValueError("the mission has no [sources]: nothing to allocate")
    if not mission.requirements:
        raise ValueError("the mission has no [[requirement]]: nothing to allocate against")
    for name in mission.sources:
        if name not in _AIDED:
            raise ValueError(f"unknown source {name!r}; expected one of {', '.join(_AIDED)}")
    meter = as_meter(progress)
    meter.start(max_iterations + 1, "aided budget")
    references = {
        n: sb.fixed if sb.fixed is not None else sb.reference for n, sb in mission.sources.items()
    }
    own = _own_specs(mission)
    try:
        alloc, specs, run, iterations, converged, history = _redesign(
            mission, references, max_iterations, tolerance, meter
        )
        if not alloc.feasible and own != references:
            # an infeasibility found with the filter designed for the reference specs is not
            # one of the problem: start again from the mission's own IMU (within the limits)
            alloc, specs, run, iterations, converged, more = _redesign(
                mission, own, max_iterations, tolerance, meter
            )
            history = history + more
        imu = _imu_with(mission.imu, specs)
    finally:
        meter.close()
    assert alloc is not None
    return AidedBudget(
        alloc, imu, iterations, converged, history, run, check_requirements(mission, run)
    )


def _redesign(mission, specs: dict, max_iterations: int, tolerance: float, meter):
    """The fixed-point iteration from ``specs``: allocate on the rows of the filter designed
    for the current specs, re-design, until the specs settle. Returns (allocation, specs,
    run, iterations, converged, history)."""
    history = [dict(specs)]
    converged, alloc = False, None
    imu = _imu_with(mission.imu, specs)
    run = mission.run(imu)
    meter.update()
    times, bound = _constraints(mission, run)
    requirement = Requirement(statistic="1-sigma", profile=tuple(zip(times, bound, strict=True)))
    iterations, allow_jumps, pre_jump = 0, True, None
    while iterations < max_iterations:
        iterations += 1
        alloc = _solve(mission, run, times, requirement, specs)
        if not alloc.feasible:
            if pre_jump is None:
                break
            # the limit was too far (a filter designed for it lets other errors through):
            # back to the allocation before the jump, and no more jumps
            specs, pre_jump, allow_jumps = pre_jump, None, False
            history.append(dict(specs))
            run = mission.run(_imu_with(mission.imu, specs))
            meter.update()
            continue
        new = {n: float(alloc.specs[n]) for n in mission.sources}
        moved = new
        if allow_jumps and len(history) >= 2:
            moved = _towards_limits(mission.sources, history[-2], specs, new)
        pre_jump = new if moved != new else None
        change = max(abs(moved[n] - specs[n]) / max(abs(specs[n]), 1e-300) for n in new)
        specs = moved
        history.append(dict(specs))
        run = mission.run(_imu_with(mission.imu, specs))  # the filter designed for them
        meter.update()
        if change < tolerance:
            converged = True
            break
    assert alloc is not None
    return alloc, specs, run, iterations, converged, tuple(history)


def _own_specs(mission) -> dict:
    """Each budgeted source at the mission IMU's own value (the largest axis), within the
    source's limits; fixed sources at their fixed value."""
    out = {}
    for name, sb in mission.sources.items():
        if sb.fixed is not None:
            out[name] = sb.fixed
            continue
        triad, field = _AIDED[name].triad, _AIDED[name].field
        value = float(np.max(np.abs(getattr(mission.imu, triad).axes(field))))
        lo, hi = sb.limits
        out[name] = min(max(value, lo), hi)
    return out


#: A spec that moved by this factor, the same way, in two successive re-designs is walking
#: to a limit: the next filter is designed for the limit itself.
WALK = 1.5


def _towards_limits(sources: dict, before: dict, now: dict, new: dict) -> dict:
    """Specs for the next re-design. A turn-on bias the aided filter estimates barely
    contributes whatever its size, so each re-design (the filter estimating it better)
    relaxes it again by a factor and the specs creep to their upper limit; seen twice, the
    spec goes to the limit at once (the next allocation, on rows computed there, moves it
    back if that was too far)."""
    out = dict(new)
    for name, value in new.items():
        sb = sources[name]
        if sb.fixed is not None or before[name] <= 0 or now[name] <= 0:
            continue
        lo, hi = sb.limits
        r1, r2 = now[name] / before[name], value / now[name]
        if r1 > WALK and r2 > WALK:
            out[name] = hi
        elif r1 < 1 / WALK and r2 < 1 / WALK:
            out[name] = lo
    return out


def _solve(mission, run, times, requirement, specs) -> Allocation:
    """One allocation on the rows of ``run`` (the filter designed for ``specs``)."""
    rows = _rows(run, times)
    sens, sources = {}, {}
    for name, sb in mission.sources.items():
        row = rows.pop(_AIDED[name].label, np.zeros(len(times)))
        sens[name] = row / specs[name] if specs[name] > 0 else row
        sources[name] = sb
    for group, row in rows.items():  # the rest consume the budget as they are
        sens[group], sources[group] = row, SourceBudget(fixed=1.0)
    rest = tuple(rows)
    return Allocator.from_sensitivities(
        times, sens, requirement, sources, radial=True, length="m", as_given=rest
    ).solve()


@dataclasses.dataclass(frozen=True)
class GradeChoice:
    """The cheapest catalog grades (one per slot: gyro, accelerometer) whose IMU meets every
    requirement of a mission; ``grades`` None when none does. ``tried``: the combinations
    analysed, cheapest first, with whether each met the requirements."""

    grades: dict | None
    cost: float
    tried: tuple


def choose_grades(mission, catalog=None) -> GradeChoice:
    """Analyse the catalog's (gyro grade, accelerometer grade) combinations cheapest first
    (bias and random walk from the grade, the mission IMU's other terms kept) and stop at the
    first that meets every requirement of ``mission``."""
    from .. import catalog as catalog_module
    from ..aided.mission import check_requirements

    cat = catalog or catalog_module.load()
    combos = []
    for g, a in itertools.product(cat.grades, cat.grades):
        cost = cat.grades[g].get("gyro_cost", 0.0) + cat.grades[a].get("accelerometer_cost", 0.0)
        combos.append((float(cost), g, a))
    tried = []
    for cost, g, a in sorted(combos):
        gv, av = cat.grades[g], cat.grades[a]
        specs = {"gyro_bias": gv["gyro_bias"], "accel_bias": av["accel_bias"]}
        specs |= {"arw": gv.get("arw", 0.0), "vrw": av.get("vrw", 0.0)}
        run = mission.run(_imu_with(mission.imu, specs), budget=False)
        ok = all(c.met for c in check_requirements(mission, run))
        tried.append(({"gyro": g, "accelerometer": a}, cost, ok))
        if ok:
            return GradeChoice({"gyro": g, "accelerometer": a}, cost, tuple(tried))
    return GradeChoice(None, math.nan, tuple(tried))
