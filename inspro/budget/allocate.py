"""The continuous allocation: a convex program compiled once with cvxpy Parameters (DPP) and
re-solved (Pareto fronts), its answer taken to round-off by Newton's method on the optimality
conditions, shadow prices from the duals, and the derivatives of the optimal cost by the
envelope theorem. Nothing here is jit-safe (cvxpy)."""

from __future__ import annotations

import dataclasses
import math
import warnings

import cvxpy as cp
import numpy as np

from . import diagnosis, optimality
from .forward import GivenRows, MissionRows
from .specs import (
    STATISTICS,
    STATISTICS_RADIAL,
    Mission,
    Requirement,
    display_spec,
)

_CLARABEL_TOLERANCES = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}

#: Relative tolerance to which an allocation must meet its bound, at every constraint time
#: and between them (the forward model re-evaluated on :data:`CHECK_POINTS` times and at
#: the interpolated peak of every local maximum of error / bound).
FEASIBILITY_TOLERANCE = 1e-6
#: Uniform times of the dense re-check of a mission-based allocation.
CHECK_POINTS = 2001
_REFINEMENTS = 4
_PEAKS = 16


@dataclasses.dataclass(frozen=True)
class Allocation:
    """Result of a budget allocation (SI units unless a name says otherwise).

    Attributes:
        feasible: whether the bound can be met.
        specs: ``{source: spec}`` allocated (and fixed) specs [SI].
        specs_display: ``{source: "0.0042 deg/h"}`` in engineering units.
        cost: total cost; ``cost_by_source`` per source.
        times: constraint times [s]; ``bound`` b(t) [m]; ``achieved`` error at the
            statistic [m] with the allocated specs.
        contributions: ``{source: (T,) array}`` each source's share of the error [m]
            (worst case: |S_i| s_i, adding to ``achieved``; statistical: k |S_i| s_i, whose
            squares add to ``achieved``^2).
        critical_times: times of the active constraints [s].
        shadow_prices: (T,) d cost* / d b(t) [cost per m] (<= 0: relaxing saves).
        shadow_price: d cost* / d (uniform relaxation of the bound) [cost per m].
        margin: min over t of b(t) - achieved(t) [m].
        fixed: sources given a fixed spec; assumed_zero: sources without a budget entry.
        diagnosis: when infeasible, why (None otherwise).
        best_achievable: when infeasible, the error [m] with every free source at its
            best available spec.
        max_ratio: the largest achieved / bound found by the re-check (constraint times,
            the dense grid and the peaks between; <= 1 + FEASIBILITY_TOLERANCE when feasible).
        checked_times: how many times the re-check evaluated.
    """

    feasible: bool
    specs: dict
    specs_display: dict
    cost: float
    cost_by_source: dict
    times: np.ndarray
    bound: np.ndarray
    achieved: np.ndarray
    contributions: dict
    critical_times: np.ndarray
    shadow_prices: np.ndarray
    shadow_price: float
    margin: float
    fixed: tuple
    assumed_zero: tuple
    statistic: str
    diagnosis: str | None = None
    best_achievable: np.ndarray | None = None
    max_ratio: float = math.nan
    checked_times: int = 0
    # (specs, duals, bound) of this solve, for Allocator.cost_derivative (not part of the
    # result's value: a later solve of the same allocator must not change this one's)
    _solution: tuple | None = dataclasses.field(default=None, init=False, repr=False, compare=False)

    def tightest_index(self, tol: float = 1e-6) -> int:
        """The index of the constraint time where the error comes closest to the bound: the
        latest of the times whose achieved / bound is within ``tol`` of the largest. Two
        constraints active together (1 h and 4 h of a rate requirement) have ratios equal to
        round-off, and an argmax of them would pick one by the last bits (another CPU
        printed the shares at 1 h instead of 4 h)."""
        ratio = self.achieved / self.bound
        return int(np.flatnonzero(ratio >= np.max(ratio) - tol)[-1])

    @property
    def tightest_time(self) -> float:
        """The constraint time [s] of :meth:`tightest_index`."""
        return float(self.times[self.tightest_index()])

    def shares(self, index: int | None = None) -> dict:
        """``{source: share}`` of the error at constraint ``index`` (default: the tightest):
        worst case, each contribution / the error (they add to 1); statistical, of the
        variance (contribution^2 / error^2, adding to 1)."""
        i = self.tightest_index() if index is None else index
        total = self.achieved[i]
        if self.statistic == "worst-case":
            return {s: float(c[i] / total) for s, c in self.contributions.items()}
        return {s: float(c[i] ** 2 / total**2) for s, c in self.contributions.items()}


_KEEP = object()


def _replaced(allocation: Allocation, solution=_KEEP, **changes) -> Allocation:
    """``dataclasses.replace`` that carries the private solve record (``init=False``: it is
    not a constructor argument, so the API pages do not show it) or sets a new one."""
    out = dataclasses.replace(allocation, **changes)
    object.__setattr__(out, "_solution", allocation._solution if solution is _KEEP else solution)
    return out


def margin_of(bound, achieved) -> float:
    """min over t of bound - achieved [m]; a margin within round-off of the bound (1e-9 of
    it: a bound met with equality) is 0, so that no printed number is round-off. (The
    allocations' and the catalog's margin.)"""
    m = float(np.min(bound - achieved))
    return 0.0 if abs(m) <= 1e-9 * float(np.max(np.abs(bound))) else m


class Allocator:
    """A compiled continuous allocation problem: build once, re-solve fast.

    Args:
        mission: the :class:`Mission`.
        requirement: the :class:`Requirement`.
        sources: ``{source: SourceBudget}``; sources of the mission left out are assumed
            error-free (listed in :attr:`Allocation.assumed_zero`).

    Examples:
        >>> from inspro import budget, units
        >>> m = budget.Mission(duration=4 * units.HOUR, latitude=45 * units.DEG)
        >>> r = budget.Requirement(rate=1 * units.NMI_PER_HOUR, statistic="95%")
        >>> src = {"eps_g": budget.SourceBudget(0.01 * units.DEG_PER_HOUR, 30e3),
        ...        "eps_a": budget.SourceBudget(50 * units.MICRO_G, 10e3),
        ...        "psi0": budget.SourceBudget(fixed=5 * units.ARCSEC)}
        >>> a = budget.Allocator(m, r, src).solve()
        >>> a.feasible and a.margin > -0.01  # metres: met to the solver tolerance
        True
    """

    def __init__(self, mission: Mission | MissionRows, requirement: Requirement, sources: dict):
        if not isinstance(mission, MissionRows):
            mission = MissionRows(mission, requirement, sources)
        self._setup_model(mission, requirement, sources)

    def _setup_model(self, model, requirement, sources) -> None:
        """Take the forward model's rows at its constraint grid (:mod:`.forward`)."""
        self._model = model
        self._setup(model.grid_times, model.grid_rows, requirement, sources, radial=model.radial)

    @property
    def mission(self) -> Mission | None:
        """The :class:`Mission` (None for an allocator built from sensitivities)."""
        return getattr(self._model, "mission", None)

    @property
    def differentiable(self) -> bool:
        """Whether :meth:`cost_derivative` applies (a mission, and no noise terms: their
        covariance rows are not traced through latitude and duration)."""
        return self._model.differentiable

    @classmethod
    def from_sensitivities(
        cls,
        times,
        sensitivities: dict,
        requirement: Requirement,
        sources: dict,
        *,
        radial: bool = False,
        length: str = "nmi",
        as_given: tuple = (),
    ) -> Allocator:
        """An allocator on sensitivities computed elsewhere (e.g. the 3D model).

        Args:
            times: (T,) constraint times [s].
            sensitivities: ``{source: (T,) |d error / d source|}``; for a horizontal 3D
                error pass hypot(S_N, S_E): the statistical rule then bounds the radial RMS
                error (DRMS) and the worst-case rule remains a valid (triangle) bound.
            requirement: as for the mission-based constructor.
            sources: as for the mission-based constructor (source names are the keys of
                ``sensitivities``).
            radial: the sensitivities are of a 2-D horizontal error (DRMS rows): the
                statistic's factor is then :data:`STATISTICS_RADIAL`'s (valid for any ellipse)
                instead of the 1-D one.
            length: the unit the diagnosis speaks; as_given: fixed rows that are
                contributions as they stand (spec 1), shown as such.

        :meth:`cost_derivative` needs a :class:`Mission` and is not available here.
        """
        times = np.asarray(times, dtype=float)
        if times.ndim != 1 or times.size < 1 or np.any(np.diff(times) <= 0):
            raise ValueError("times must be a strictly increasing 1-d array [s]")
        for name, v in sensitivities.items():
            if np.shape(v) != times.shape:
                raise ValueError(
                    f"sensitivities[{name!r}] has shape {np.shape(v)}, expected {times.shape}"
                )
        for name in sources:
            if name not in sensitivities:
                raise ValueError(
                    f"unknown source {name!r}; expected one of {', '.join(sensitivities)}"
                )
        if all(sb.fixed is not None for sb in sources.values()):
            raise ValueError("every source is fixed: there is nothing to allocate")
        rows = {k: np.asarray(v, dtype=float) for k, v in sensitivities.items()}
        self = cls.__new__(cls)
        model = GivenRows(times, rows, radial=radial, length=length, as_given=as_given)
        self._setup_model(model, requirement, sources)
        return self

    def _setup(self, times, sens, requirement, sources, radial: bool = False):
        names = tuple(sens)
        self.requirement, self.sources = requirement, dict(sources)
        self.free = tuple(s for s in names if s in sources and sources[s].fixed is None)
        self.fixed = tuple(s for s in names if s in sources and sources[s].fixed is not None)
        self.assumed_zero = tuple(s for s in names if s not in sources)
        self._radial = radial
        self.k = (STATISTICS_RADIAL if radial else STATISTICS)[requirement.statistic]
        self.statistical = self.k is not None
        self.times = times
        self.sens = sens
        T = len(self.times)
        # normalised variables: u = s / s_ref (worst case) or (s / s_ref)^2 (statistical)
        self._ref = np.array([sources[s].reference for s in self.free])
        lo = np.array([sources[s].limits[0] for s in self.free]) / self._ref
        hi = np.array([sources[s].limits[1] for s in self.free]) / self._ref
        q = np.array([sources[s].exponent for s in self.free])
        cost_ref = np.array([sources[s].cost for s in self.free])
        if self.statistical:
            lo, hi, q = lo**2, hi**2, q / 2
        compiled = optimality.compiled_problem(T, cost_ref, q, lo, hi)
        self._u, self._a, self._rhs, self._rows, self._problem, self._lock = compiled
        self._program = optimality.Program(cost_ref, q, lo, hi)

    # row weights and right-hand sides in normalised form (divided by the bound term)
    def _weights(self, bound):
        if self.statistical:
            w = np.stack([self.sens[s] ** 2 * self.sources[s].reference ** 2 for s in self.free], 1)
            f = (
                sum((self.sens[s] * self.sources[s].fixed) ** 2 for s in self.fixed)
                if self.fixed
                else 0.0
            )
            scale = (bound / self.k) ** 2
        else:
            w = np.stack([np.abs(self.sens[s]) * self.sources[s].reference for s in self.free], 1)
            f = (
                sum(np.abs(self.sens[s]) * self.sources[s].fixed for s in self.fixed)
                if self.fixed
                else 0.0
            )
            scale = bound
        return w / scale[:, None], 1.0 - f / scale, scale

    def achieved(self, specs: dict) -> tuple[np.ndarray, dict]:
        """(error at the statistic (T,) [m], ``{source: (T,) contribution [m]}``) at the
        constraint times with ``specs`` ({source: SI spec}) for the free and fixed sources."""
        return self._combine(self.sens, specs)

    def achieved_at(self, specs: dict, times) -> tuple[np.ndarray, dict]:
        """:meth:`achieved` at any times [s] of the mission (the forward model re-evaluated:
        the same rows, recomputed at ``times``). Needs a :class:`Mission`-based allocator."""
        return self._combine(self._model.at(times, pad=False), specs)

    def _show(self, name: str, value: float) -> str:
        """A spec in its datasheet unit (a tied part's: its sources')."""
        if name in self._model.as_given:
            return "as in the mission"
        return display_spec(self._model.unit_of.get(name, name), value)

    def _combine(self, sens: dict, specs: dict) -> tuple[np.ndarray, dict]:
        names = self.free + self.fixed
        if self.statistical:
            contrib = {s: self.k * np.abs(sens[s]) * specs[s] for s in names}
            total = np.sqrt(sum(c**2 for c in contrib.values()))
        else:
            contrib = {s: np.abs(sens[s]) * specs[s] for s in names}
            total = sum(contrib.values())
        return total, contrib

    def solve(self, bound_scale: float = 1.0) -> Allocation:
        """Solve with the requirement's bound multiplied by ``bound_scale`` (re-uses the
        compiled problem: only Parameter values change), then re-check the answer.

        The allocation is reported feasible only when its specs, re-evaluated by the forward
        model, meet the bound to :data:`FEASIBILITY_TOLERANCE` at every constraint time and
        between them: on a dense grid of the whole interval and at the interpolated peak of
        every local maximum of error / bound (mission-based allocators; one built from
        sensitivities is checked at its times). Where the bound is violated between the
        constraint times those times join the constraint set and the problem is solved
        again; what the solver leaves (its tolerance) is removed by scaling the free specs
        down until the bound holds (a cost increase of the order of the tolerance). If it
        still cannot be met the allocation is infeasible with the reason."""
        if not (math.isfinite(bound_scale) and bound_scale > 0):
            raise ValueError(f"bound_scale={bound_scale!r} must be a finite positive number")
        for _ in range(_REFINEMENTS):
            alloc = self._solve_here(bound_scale)
            if not alloc.feasible:
                return alloc
            peaks = self._violations(alloc.specs, bound_scale)
            if peaks.size == 0 or not self._refine(peaks):
                break  # met, or violated only where constrained (the solver's tolerance)
        else:
            alloc = self._solve_here(bound_scale)
            if not alloc.feasible:
                return alloc
        return self._polished(alloc, bound_scale)

    # --- the re-check ---------------------------------------------------------------------

    def _check_rows(self):
        """(times, {source: rows}) of the dense re-check (None: rows given, not re-evaluated)."""
        return self._model.dense(float(self.times[0]), float(self.times[-1]), CHECK_POINTS)

    def _ratio(self, sens, times, specs, bound_scale):
        err, _ = self._combine(sens, specs)
        bound = bound_scale * np.asarray(self.requirement.bound_at(times), dtype=float)
        return err / bound

    def _violations(self, specs, bound_scale) -> np.ndarray:
        """Times to add to the constraint set: the interpolated peaks of error / bound where
        the dense re-check finds the bound violated (beyond the tolerance)."""
        check = self._check_rows()
        if check is None:
            return np.zeros(0)
        t, sens = check
        ratio = self._ratio(sens, t, specs, bound_scale)
        return optimality.peaks_above(t, ratio, 1 + FEASIBILITY_TOLERANCE, _PEAKS)

    def refine_where_violated(self, specs: dict, bound_scale: float = 1.0) -> bool:
        """Re-check ``specs`` between the constraint times (mission-based allocators) and add
        the peaks where the bound is exceeded to the constraint set; True if any was added
        (then solve again: :meth:`solve` does this itself, the catalog choice calls it)."""
        peaks = self._violations(specs, bound_scale)
        return bool(peaks.size) and self._refine(peaks)

    def _refine(self, times) -> bool:
        """Add ``times`` [s] to the constraint set and rebuild the compiled problem; False
        when they are all constraint times already."""
        times = np.setdiff1d(times, self.times)
        if times.size == 0:
            return False
        new = np.union1d(self.times, times)
        order = np.argsort(np.concatenate([self.times, times]), kind="stable")
        extra = self._model.at(times)
        sens = {}
        for s in self.sens:
            add = extra[s] if s in extra else np.zeros(len(times))
            sens[s] = np.concatenate([self.sens[s], add])[order]
        self._setup(new, sens, self.requirement, self.sources, radial=self._radial)
        return True

    def _polished(self, alloc: Allocation, bound_scale: float) -> Allocation:
        """Scale the free specs down (if needed) so the bound holds to the round-off at the
        constraint times, the dense grid and the peaks, and record the re-check."""
        grids = [(self.sens, self.times)]
        check = self._check_rows()
        if check is not None:
            grids.append((check[1], check[0]))
        specs = dict(alloc.specs)

        def worst(sp):
            return max(float(np.max(self._ratio(sens, t, sp, bound_scale))) for sens, t in grids)

        ratio = worst(specs)
        if ratio > 1 + 1e-12 and self.free:
            alpha = 1.0
            for sens, t in grids:
                bound = bound_scale * np.asarray(self.requirement.bound_at(t), dtype=float)
                fixed = {s: specs[s] for s in self.fixed}
                free = {s: specs[s] for s in self.free}
                f_err, _ = self._combine(sens, {**{s: 0.0 for s in self.free}, **fixed})
                v_err, _ = self._combine(sens, {**free, **{s: 0.0 for s in self.fixed}})
                k = self.k or 1.0
                room = (bound / k) ** 2 - (f_err / k) ** 2 if self.statistical else bound - f_err
                need = (v_err / k) ** 2 if self.statistical else v_err
                ok = need > 0
                if np.any(ok):
                    a = np.min(room[ok] / need[ok])
                    alpha = min(alpha, math.sqrt(max(a, 0.0)) if self.statistical else max(a, 0.0))
            alpha *= 1 - 1e-12
            for s in self.free:
                specs[s] = max(specs[s] * alpha, self.sources[s].limits[0])
            ratio = worst(specs)
        n_checked = sum(len(t) for _s, t in grids)
        if ratio > 1 + FEASIBILITY_TOLERANCE:
            bound = bound_scale * np.asarray(self.requirement.bound_at(self.times), dtype=float)
            err, contrib = self.achieved(specs)
            return dataclasses.replace(
                self._infeasible(bound, specs, err, contrib),
                diagnosis=(
                    f"infeasible: the allocation could not be made to meet the bound to "
                    f"{FEASIBILITY_TOLERANCE:g} everywhere (the re-check found error / bound = "
                    f"{ratio:.8g}); the solver reached its limits"
                ),
                max_ratio=ratio,
                checked_times=n_checked,
            )
        if specs == alloc.specs:
            return _replaced(alloc, max_ratio=ratio, checked_times=n_checked)
        bound = alloc.bound
        achieved, contrib = self.achieved(specs)
        costs = {s: self.sources[s].cost_of(specs[s]) for s in self.free}
        costs |= {s: 0.0 for s in self.fixed}
        return _replaced(
            alloc,
            specs=specs,
            specs_display={s: self._show(s, v) for s, v in specs.items()},
            cost=float(sum(costs.values())),
            cost_by_source=costs,
            achieved=achieved,
            contributions=contrib,
            margin=margin_of(bound, achieved),
            max_ratio=ratio,
            checked_times=n_checked,
            solution=(specs, alloc._solution[1], bound) if alloc._solution else None,
        )

    def _solve_here(self, bound_scale: float) -> Allocation:
        """One solve of the compiled problem at the current constraint times."""
        bound = bound_scale * np.asarray(self.requirement.bound_at(self.times), dtype=float)
        w, rhs, _scale = self._weights(bound)
        fixed_specs = {s: self.sources[s].fixed for s in self.fixed}
        best = {s: self.sources[s].limits[0] for s in self.free} | fixed_specs
        best_err, best_contrib = self.achieved(best)
        if np.any(best_err > bound * (1 + 1e-9)):
            return self._infeasible(bound, best, best_err, best_contrib)
        with self._lock:  # a problem shared by the allocators of its shape
            self._a.value, self._rhs.value = w, rhs
            with warnings.catch_warnings():  # an inaccurate solve is polished and re-checked
                warnings.simplefilter("ignore", UserWarning)
                try:
                    self._problem.solve(solver=cp.CLARABEL, **_CLARABEL_TOLERANCES)
                except cp.error.SolverError as err:
                    return dataclasses.replace(
                        self._infeasible(bound, best, best_err, best_contrib),
                        diagnosis=f"infeasible: the solver failed ({err})",
                    )
            status = self._problem.status
            if status not in ("optimal", "optimal_inaccurate"):
                return dataclasses.replace(
                    self._infeasible(bound, best, best_err, best_contrib),
                    diagnosis=f"infeasible: the solver ended with status {status!r}",
                )
            u = np.asarray(self._u.value, dtype=float).copy()
            lam = np.maximum(np.asarray(self._rows.dual_value, dtype=float), 0.0)
        u = np.clip(u, self._program.lo, self._program.hi)
        # d cost*/d b_t for the un-normalised rows (see the module docstring)
        # active: (numerically) zero slack in the normalised row; the interior-point duals of
        # the other rows are solver residue and are zeroed
        slack = np.asarray(rhs - w @ u)
        active = (slack < 1e-5) & (lam > 0)
        lam = np.where(active, lam, 0.0)
        if self._model.refines:  # the re-check may have put several times on a peak
            lam, active = optimality.merged_duals(
                self.times, self._model.grid_times, u, w, slack, lam, active, self._program
            )
        u, lam, active = optimality.newton_polished(u, w, rhs, lam, active, self._program)
        spec = self._ref * (np.sqrt(u) if self.statistical else u)
        specs = dict(zip(self.free, spec.tolist(), strict=True)) | fixed_specs
        achieved, contrib = self.achieved(specs)
        dcost_db = -(2.0 if self.statistical else 1.0) * lam / bound
        costs = {s: self.sources[s].cost_of(specs[s]) for s in self.free}
        costs |= {s: 0.0 for s in self.fixed}
        return self._allocation(specs, costs, bound, achieved, contrib, active, dcost_db, lam)

    def _allocation(self, specs, costs, bound, achieved, contrib, active, dcost_db, lam):
        allocation = Allocation(
            feasible=True,
            specs=specs,
            specs_display={s: self._show(s, v) for s, v in specs.items()},
            cost=float(sum(costs.values())),
            cost_by_source=costs,
            times=self.times,
            bound=bound,
            achieved=achieved,
            contributions=contrib,
            critical_times=self.times[active],
            shadow_prices=dcost_db,
            shadow_price=float(dcost_db.sum()),
            margin=margin_of(bound, achieved),
            fixed=self.fixed,
            assumed_zero=self.assumed_zero,
            statistic=self.requirement.statistic,
        )
        return _replaced(allocation, solution=(specs, lam, bound))

    def _infeasible(self, bound, best, best_err, best_contrib) -> Allocation:
        i = int(np.argmax(best_err / bound))
        t = self.times[i]
        fixed_err = None
        if self.fixed:
            only = {s: self.sources[s].fixed for s in self.fixed} | {s: 0.0 for s in self.free}
            fixed_err = float(self.achieved(only)[0][i])
        why = diagnosis.infeasible(
            float(t), float(bound[i]), {s: float(c[i]) for s, c in best_contrib.items()},
            float(best_err[i]), fixed_err, lambda s: self._show(s, best[s]), self.fixed,
            self._model.length,
            "DRMS (the requirement over its statistic's factor on the DRMS)"
            if self._radial and self.requirement.statistic == "1-sigma" else "",
        )  # fmt: skip
        return Allocation(
            feasible=False,
            specs={},
            specs_display={},
            cost=math.inf,
            cost_by_source={},
            times=self.times,
            bound=bound,
            achieved=best_err,
            contributions=best_contrib,
            critical_times=np.array([t]),
            shadow_prices=np.full_like(bound, np.nan),
            shadow_price=math.nan,
            margin=margin_of(bound, best_err),
            fixed=self.fixed,
            assumed_zero=self.assumed_zero,
            statistic=self.requirement.statistic,
            diagnosis=why,
            best_achievable=best_err,
        )

    def pareto(self, bound_scales) -> tuple[np.ndarray, np.ndarray]:
        """Optimal cost for each bound scale (re-solving the compiled problem).

        Returns ``(scales, costs)``; an infeasible scale has cost inf."""
        scales = np.asarray(bound_scales, dtype=float)
        costs = np.array([self.solve(float(s)).cost for s in scales])
        return scales, costs

    def cost_derivative(self, allocation: Allocation) -> dict:
        """d cost* / d latitude [cost per rad] and d cost* / d duration [cost per s].

        Envelope theorem: at the optimum, d cost*/d theta = sum_t mu_t d g_t / d theta, with
        g_t(s; theta) <= 0 the un-normalised constraint rows, mu_t their duals and d g_t/d
        theta from JAX (jacfwd through the exact propagator, with the time grid moving with
        the duration).
        """
        if not allocation.feasible:
            raise ValueError("the allocation is infeasible: no derivative of its cost")
        if isinstance(self._model, GivenRows):
            raise ValueError(
                "cost_derivative needs a Mission (this allocator was built from sensitivities)"
            )
        if allocation._solution is None:
            raise ValueError("the allocation carries no dual solution (it was not made by solve)")
        if not self._model.differentiable:
            raise ValueError(
                "cost_derivative is not available with noise terms (their covariance rows "
                "are not differentiated through latitude and duration)"
            )
        specs, lam, bound = allocation._solution
        scale_b = float(  # the bound_scale of the last solve
            bound[-1] / np.asarray(self.requirement.bound_at(self.times[-1]))
        )
        specs_of = {s: specs[s] for s in self.free + self.fixed}
        k = self.k
        scale = scale_b if k is None else scale_b / k  # the rows' bound over b(t)
        jac = self._model.constraint_jacobian(self.times, self.requirement, specs_of, scale)
        # duals of the normalised rows -> duals of the un-normalised rows
        norm = bound if k is None else (bound / k) ** 2
        mu = lam / norm
        d = mu @ jac
        return {"latitude": float(d[0]), "duration": float(d[1])}


def allocate(mission: Mission, requirement: Requirement, sources: dict) -> Allocation:
    """Cheapest continuous specs meeting ``requirement`` (see :class:`Allocator`)."""
    return Allocator(mission, requirement, sources).solve()
