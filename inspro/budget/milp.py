"""The catalog allocation: one grade per sensor slot, cheapest combination meeting the
bound, as a mixed-integer linear program (cvxpy, solved by SciPy's HiGHS)."""

from __future__ import annotations

import dataclasses
import math

import cvxpy as cp
import numpy as np

from .. import units
from .allocate import Allocator, margin_of
from .specs import Mission, Requirement, SourceBudget, display_spec


@dataclasses.dataclass(frozen=True)
class CatalogAllocation:
    """Result of a catalog (one grade per slot) allocation.

    Attributes:
        feasible: whether some combination of grades meets the bound.
        grades: ``{slot: grade name}``; cost: total cost of the chosen grades.
        specs: ``{source: spec [SI]}`` implied by the grades (and fixed sources).
        times, bound, achieved: as in :class:`Allocation` [s, m, m].
        margin: min over t of bound - achieved [m].
        diagnosis: why not, when infeasible.
    """

    feasible: bool
    grades: dict
    cost: float
    specs: dict
    times: np.ndarray
    bound: np.ndarray
    achieved: np.ndarray
    margin: float
    diagnosis: str | None = None


def allocate_catalog(
    mission: Mission,
    requirement: Requirement,
    catalog,
    slots: dict | None,
    fixed: dict | None = None,
) -> CatalogAllocation:
    """Cheapest choice of one catalog grade per sensor slot (mixed-integer LP, HiGHS).

    Args:
        catalog: an :class:`inspro.catalog.Catalog`.
        slots: ``{slot: (source, ...)}``; each slot is one sensor (e.g. ``"gyro"``: eps_g and
            eps_gz, ``"accelerometer"``: eps_a) and takes the catalog's spec of each source.
        fixed: ``{source: spec [SI]}`` for sources outside the slots.
    """
    fixed = dict(fixed or {})
    if not slots:
        raise ValueError("slots is empty: name at least one sensor slot")
    if not catalog.grades:
        raise ValueError("the catalog has no grades")
    slotted = [s for srcs in slots.values() for s in srcs]
    for s in list(slotted) + list(fixed):
        if s not in mission.sources:
            raise ValueError(f"unknown source {s!r}; expected one of {', '.join(mission.sources)}")
    for slot in slots:
        if slot not in catalog.slots:
            raise ValueError(f"unknown slot {slot!r}; the catalog has {', '.join(catalog.slots)}")
    budget = {s: SourceBudget(fixed=v) for s, v in fixed.items()}
    for s in slotted:  # placeholder cost models: only the sensitivities are used
        budget[s] = SourceBudget(reference=1.0, cost=1.0)
    alloc = Allocator(mission, requirement, budget)
    args = (list(catalog.grades), slots, catalog.spec, catalog.cost, fixed)
    choice = catalog_milp(alloc, *args)
    for _ in range(4):  # re-checked between the constraint times, as the continuous one
        if not choice.feasible or not alloc.refine_where_violated(choice.specs):
            break
        choice = catalog_milp(alloc, *args)
    return choice


def catalog_milp(
    alloc: Allocator, names: list, slots: dict, spec, cost_of, fixed: dict
) -> CatalogAllocation:
    """The catalog MILP on an allocator's sensitivities (any model).

    Args:
        alloc: an :class:`Allocator` (mission-based or :meth:`Allocator.from_sensitivities`);
            only its times, sensitivities and requirement are used.
        names: grade names; slots: ``{slot: (source, ...)}``.
        spec: ``spec(grade, source) -> SI value``; cost_of: ``cost_of(grade, slot) -> cost``.
        fixed: ``{source: SI spec}`` of the sources outside the slots.
    """
    requirement = alloc.requirement
    slotted = [s for srcs in slots.values() for s in srcs]
    bound = np.asarray(requirement.bound_at(alloc.times), dtype=float)
    n_slot, n_grade = len(slots), len(names)
    z = cp.Variable((n_slot, n_grade), boolean=True)
    stat = alloc.statistical
    terms = []
    for j, srcs in enumerate(slots.values()):
        for g, grade in enumerate(names):
            w = np.zeros(len(alloc.times))
            for s in srcs:
                v = spec(grade, s)
                w = w + ((alloc.sens[s] * v) ** 2 if stat else np.abs(alloc.sens[s]) * v)
            terms.append((j, g, w))
    if stat:
        f = sum((alloc.sens[s] * v) ** 2 for s, v in fixed.items()) if fixed else 0.0
        cap = (bound / alloc.k) ** 2 - f
    else:
        f = sum(np.abs(alloc.sens[s]) * v for s, v in fixed.items()) if fixed else 0.0
        cap = bound - f
    weights = np.zeros((len(alloc.times), n_slot * n_grade))
    for j, g, w in terms:
        weights[:, j * n_grade + g] = w
    scale = np.where(np.abs(cap) > 0, np.abs(cap), 1.0)
    cost = np.array([[cost_of(grade, slot) for grade in names] for slot in slots])
    prob = cp.Problem(
        cp.Minimize(cp.sum(cp.multiply(cost, z))),
        [cp.sum(z, axis=1) == 1, (weights / scale[:, None]) @ cp.vec(z, order="C") <= cap / scale],
    )
    # SciPy's milp (HiGHS inside SciPy, silent with disp off): the HiGHS bindings cvxpy calls
    # by default print a banner on stdout whatever their options say
    prob.solve(solver=cp.SCIPY, scipy_options={"disp": False})
    if prob.status not in ("optimal", "optimal_inaccurate"):
        best = {s: min(spec(gr, s) for gr in names) for s in slotted} | fixed
        err, contrib = alloc.achieved(best)
        i = int(np.argmax(err / bound))
        order = sorted(contrib, key=lambda s: -contrib[s][i])
        why = (
            f"infeasible: at t = {units.to(alloc.times[i], 'h'):.3g} h the bound is "
            f"{units.to(bound[i], 'nmi'):.4g} nmi, but the best grade of every slot gives "
            f"{units.to(err[i], 'nmi'):.4g} nmi; largest: "
            + ", ".join(
                f"{s} {display_spec(s, best[s])}: {units.to(contrib[s][i], 'nmi'):.3g} nmi"
                for s in order[:3]
            )
        )
        return CatalogAllocation(
            False, {}, math.inf, {}, alloc.times, bound, err, margin_of(bound, err), why
        )
    choice = np.asarray(z.value).argmax(axis=1)
    grades = {slot: names[choice[j]] for j, slot in enumerate(slots)}
    specs = {s: spec(grades[slot], s) for slot, srcs in slots.items() for s in srcs} | fixed
    err, _ = alloc.achieved(specs)
    total = float(sum(cost_of(grades[slot], slot) for slot in slots))
    return CatalogAllocation(
        True, grades, total, specs, alloc.times, bound, err, margin_of(bound, err)
    )
