"""One study pipeline: a :class:`~inspro.budget.study.Study` in, everything ``inspro budget``,
``inspro report`` and the notebooks show out (allocation, cost derivatives, catalog choice,
Pareto front, the achieved error through the whole mission)."""

from __future__ import annotations

import dataclasses

import numpy as np

from .allocate import Allocation, Allocator
from .milp import CatalogAllocation, allocate_catalog
from .study import Study


@dataclasses.dataclass(frozen=True)
class StudyResult:
    """What a study gives (SI units).

    Attributes:
        study: the study analysed; name: how it is called in outputs.
        allocator: the compiled problem (re-solve it for what-ifs).
        allocation: the continuous allocation.
        cost_derivative: ``{"latitude": per rad, "duration": per s}`` of the optimal cost
            (None when infeasible, or with noise terms: see ``Allocator.differentiable``).
        catalog: the catalog choice (None when the study has no catalog).
        pareto: ``(bound_scales, costs)`` (None unless asked for).
        curve_times: (K,) times [s] through the whole mission (the constraint times
            included), or None; curve_achieved: (K,) error at the statistic [m] with the
            allocated specs, on the study's model and alignment; curve_contributions:
            ``{source: (K,) [m]}``. None unless asked for, or when infeasible.
    """

    study: Study
    name: str
    allocator: Allocator
    allocation: Allocation
    cost_derivative: dict | None
    catalog: CatalogAllocation | None
    pareto: tuple[np.ndarray, np.ndarray] | None
    curve_times: np.ndarray | None = None
    curve_achieved: np.ndarray | None = None
    curve_contributions: dict | None = None

    @property
    def feasible(self) -> bool:
        """Whether the requirement can be met (the exit status of ``inspro budget``)."""
        return self.allocation.feasible


def run_study(
    study: Study,
    *,
    name: str = "study",
    pareto_points: int | None = 25,
    curve_points: int | None = None,
) -> StudyResult:
    """Allocate, differentiate, choose from the catalog and (optionally) sweep the bound.

    Args:
        study: from :func:`inspro.budget.load_study` (or built in Python).
        name: the study's name in outputs.
        pareto_points: points of the Pareto front over bound scales 0.5-4 (None: none).
        curve_points: uniform times over (0, duration] at which to re-evaluate the forward
            model with the allocated specs (None: none), for figures of the whole mission.

    Examples:
        >>> from inspro import budget
        >>> r = budget.run_study(budget.load_study(), pareto_points=None)
        >>> r.feasible, sorted(r.catalog.grades)
        (True, ['accelerometer', 'gyro'])
    """
    if pareto_points is not None and not (isinstance(pareto_points, int) and pareto_points >= 2):
        raise ValueError(f"pareto_points={pareto_points!r} must be an integer >= 2 (or None)")
    if curve_points is not None and not (isinstance(curve_points, int) and curve_points >= 2):
        raise ValueError(f"curve_points={curve_points!r} must be an integer >= 2 (or None)")
    m, r = study.mission, study.requirement
    allocator = Allocator(m, r, study.sources)
    alloc = allocator.solve()
    derivative = (
        allocator.cost_derivative(alloc) if alloc.feasible and allocator.differentiable else None
    )
    cat = None
    if study.catalog is not None:
        fixed = {s: sb.fixed for s, sb in study.sources.items() if sb.fixed is not None}
        cat = allocate_catalog(m, r, study.catalog, study.slots, fixed)
    pareto = None
    if pareto_points is not None:
        pareto = allocator.pareto(np.geomspace(0.5, 4.0, pareto_points))
    times = achieved = contributions = None
    if curve_points is not None and alloc.feasible:
        dense = np.linspace(0.0, m.duration, curve_points + 1)[1:]
        times = np.union1d(dense, alloc.times)
        achieved, contributions = allocator.achieved_at(alloc.specs, times)
    return StudyResult(
        study, name, allocator, alloc, derivative, cat, pareto, times, achieved, contributions
    )
