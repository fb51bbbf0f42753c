r"""Sensor-specification budgets: from a mission drift bound to the cheapest specs (cvxpy).

The inverse problem. Given a mission (duration, latitude, alignment), a requirement (a bound
on the position error at every time of a grid, at a statistic) and a cost model per error
source, find the specification of every source that meets the bound at least cost.

Forward model: the error is linear in the sources, x(t) = sum_i S_i(t) e_i, with the
sensitivities S_i(t) of :func:`inspro.schuler.sensitivity` (autodiff through the exact
propagator). Two combination rules make the constraints convex:

- worst case: sum_i |S_i(t)| s_i <= b(t)                  (linear in the specs s_i)
- statistical, independent zero-mean sources with sigma s_i:
  k^2 sum_i S_i(t)^2 s_i^2 <= b(t)^2                       (linear in the squared specs)
  with k the Gaussian factor of the statistic (1-sigma: 1, 95 %: 1.96, CEP50: 0.674).

The single channel carries one horizontal error, so the statistic is that of a 1-D normal
error (95 % means P(|x| <= b) = 0.95). The 3D model (``Mission(model="local-level")``)
bounds the horizontal radial error: the rows are DRMS sensitivities and k the largest
quantile / DRMS ratio over all error ellipses (:data:`STATISTICS_RADIAL`: 1.960 for 95 %,
0.833 for CEP50), so the bound holds at the stated probability whatever the N/E correlation.

Cost per source: a power law c = c_ref (s_ref / s)^p (convex and decreasing in s); the
program is a DCP problem compiled once with cvxpy Parameters (DPP), so re-solving for another
bound (a Pareto front) only updates numbers. The catalog version (one grade per sensor slot)
is a mixed-integer linear program solved by HiGHS.

What comes back (:class:`Allocation`): the specs, the cost, each source's contribution at the
critical times, the active time constraints, shadow prices from the duals (marginal cost of
the bound), the margin, and — when the bound cannot be met — a diagnosis instead of a solver
status. :meth:`Allocator.cost_derivative` gives d cost*/d latitude and d cost*/d duration
by the envelope theorem (duals times JAX derivatives of the constraints).

cvxpy stays here: nothing in this module is jit-safe; the sensitivities it uses are computed
by the jitted propagator once per mission.

Alignment (single-channel physics): ``"given"`` keeps psi0 and psi_z0 as sources;
``"levelled"`` sets psi0 = -eps_a / g (stationary levelling on the accelerometer), which
cancels the accelerometer bias exactly in this model; ``"self"`` also gyrocompasses,
psi_z0 = -eps_g / (Omega cos lat), which cancels the level gyro's drift exactly. Both
cancellations are single-channel, stationary results: on a manoeuvring vehicle, and in the
3D model, they are only partial. Budgets under ``"self"`` therefore rest on eps_gz alone.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import sys

import cvxpy as cp
import jax
import jax.numpy as jnp
import numpy as np

from . import schuler, units
from ._config import DTYPE
from .earth import WGS84, Earth

__all__ = [
    "SOURCES_3D",
    "STATISTICS",
    "STATISTICS_RADIAL",
    "Allocation",
    "Allocator",
    "CatalogAllocation",
    "Mission",
    "Requirement",
    "SourceBudget",
    "allocate",
    "allocate_catalog",
    "catalog_milp",
    "covariance_sensitivities",
]

#: Gaussian factor k of each statistic for a 1-D zero-mean normal error (None: worst case).
STATISTICS = {
    "worst-case": None,
    "1-sigma": 1.0,
    "95%": 1.959963984540054,  # P(|x| <= k sigma) = 0.95
    "CEP50": 0.6744897501960817,  # median of |x|
}

# 3D model: the horizontal error is 2-D and the rule bounds k x DRMS; k is the largest ratio
# quantile / DRMS over all error ellipses (the 1-D limit for 95 %, the circle for CEP50), so
# the bound holds at the stated probability whatever the N/E correlation.
STATISTICS_RADIAL = {
    "worst-case": None,
    "1-sigma": 1.0,  # DRMS = sqrt(sigma_N^2 + sigma_E^2)
    "95%": 1.959963984540054,  # R95 <= 1.960 DRMS (1-D limit; 1.731 for a circle)
    "CEP50": 0.8325546111576977,  # CEP <= 0.833 DRMS = sqrt(ln 2) (circle; 0.674 in 1-D)
}

_ALIGNMENTS = ("given", "levelled", "self")
_MODELS = ("single-channel", "local-level")
_CLARABEL_TOLERANCES = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}


@dataclasses.dataclass(frozen=True)
class Requirement:
    """A drift bound on the position error, at a statistic.

    Give exactly one of ``bound`` (absolute, throughout), ``rate`` (bound = rate x t, from
    ``grace`` on) or ``profile`` (piecewise-linear through (time, bound) points).

    Attributes:
        statistic: ``"worst-case"``, ``"1-sigma"``, ``"95%"`` or ``"CEP50"``.
        bound: [m].
        rate: [m/s] (``1 * units.NMI_PER_HOUR`` for "1 nmi/h").
        grace: [s] time before which a rate requirement does not apply (default 1 h: the
            bounded Schuler terms are not held to a rate they cannot be compared with).
        profile: ((t [s], bound [m]), ...), increasing times; applies from its first time.
    """

    statistic: str = "95%"
    bound: float | None = None
    rate: float | None = None
    grace: float = 3600.0
    profile: tuple[tuple[float, float], ...] | None = None

    def __post_init__(self):
        if self.statistic not in STATISTICS:
            raise ValueError(
                f"statistic={self.statistic!r}; expected one of {', '.join(STATISTICS)}"
            )
        given = [k for k in ("bound", "rate", "profile") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                f"give exactly one of bound, rate or profile; got {', '.join(given) or 'none'}"
            )
        if self.bound is not None and not (math.isfinite(self.bound) and self.bound > 0):
            raise ValueError(f"bound={self.bound!r} m must be a finite positive number")
        if self.rate is not None and not (math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"rate={self.rate!r} m/s must be a finite positive number")
        if not (math.isfinite(self.grace) and self.grace >= 0):
            raise ValueError(f"grace={self.grace!r} s must be >= 0")
        if self.profile is not None:
            pts = np.asarray(self.profile, dtype=float)
            if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 1:
                raise ValueError("profile must be a sequence of (time [s], bound [m]) pairs")
            if np.any(np.diff(pts[:, 0]) <= 0) or np.any(pts[:, 1] <= 0):
                raise ValueError(
                    f"profile times must increase and its bounds be positive; got {self.profile!r}"
                )

    @property
    def k(self) -> float | None:
        return STATISTICS[self.statistic]

    def start(self, duration: float) -> float:
        """First time [s] at which the bound applies."""
        if self.rate is not None:
            return self.grace
        if self.profile is not None:
            return float(self.profile[0][0])
        return 0.0

    def bound_at(self, t):
        """Bound b(t) [m] (works on NumPy and JAX arrays)."""
        if self.bound is not None:
            return self.bound + 0.0 * t
        if self.rate is not None:
            return self.rate * t
        pts = np.asarray(self.profile, dtype=float)
        return (
            jnp.interp(t, pts[:, 0], pts[:, 1])
            if isinstance(t, jax.Array)
            else np.interp(t, pts[:, 0], pts[:, 1])
        )

    def describe(self) -> str:
        if self.bound is not None:
            what = f"<= {units.to(self.bound, 'nmi'):.4g} nmi throughout"
        elif self.rate is not None:
            what = (
                f"<= {units.to(self.rate, 'nmi/h'):.4g} nmi/h x t "
                f"(from {units.to(self.grace, 'h'):.3g} h)"
            )
        else:
            what = "piecewise profile " + ", ".join(
                f"{units.to(b, 'nmi'):.3g} nmi at {units.to(t, 'h'):.3g} h"
                for t, b in self.profile or ()
            )
        return f"{what}, {self.statistic}"


@dataclasses.dataclass(frozen=True)
class Mission:
    """What the budget is for.

    Attributes:
        duration: [s].
        latitude: [rad].
        points: number of constraint times (uniform from the requirement's start to the end).
        alignment: ``"given"``, ``"levelled"`` or ``"self"`` (see the module docstring).
        earth: Earth constants.
        model: ``"single-channel"`` or ``"local-level"`` (3D, stationary, level, heading
            north; same source names: see :data:`SOURCES_3D`).
    """

    duration: float
    latitude: float
    points: int = 241
    alignment: str = "given"
    earth: Earth = WGS84
    model: str = "single-channel"

    def __post_init__(self):
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration={self.duration!r} s must be a finite positive number")
        if not (math.isfinite(self.latitude) and abs(self.latitude) <= math.pi / 2):
            raise ValueError(
                f"latitude={self.latitude!r} rad is outside [-90, 90] deg (radians expected)"
            )
        if not (isinstance(self.points, int) and self.points >= 2):
            raise ValueError(f"points={self.points!r} must be an integer >= 2")
        if self.alignment not in _ALIGNMENTS:
            raise ValueError(
                f"alignment={self.alignment!r}; expected one of {', '.join(_ALIGNMENTS)}"
            )
        if self.model not in _MODELS:
            raise ValueError(f"model={self.model!r}; expected one of {', '.join(_MODELS)}")
        if self.alignment == "self" and abs(math.cos(self.latitude)) < 1e-6:
            raise ValueError("alignment='self' (gyrocompassing) is impossible at the poles")

    @property
    def sources(self) -> tuple[str, ...]:
        """The sources a budget allocates (those alignment does not determine)."""
        drop = {"given": (), "levelled": ("psi0",), "self": ("psi0", "psi_z0")}[self.alignment]
        return tuple(s for s in schuler.SOURCES if s not in drop)


@dataclasses.dataclass(frozen=True)
class SourceBudget:
    """Cost model and limits of one error source (SI units).

    cost(s) = cost x (reference / s)^exponent for lower <= s <= upper; or a fixed spec.

    Attributes:
        reference: spec at which ``cost`` applies [SI unit of the source].
        cost: cost at the reference (any currency; the tool asserts none).
        exponent: p > 0; 1 means ten times better costs ten times more.
        lower: best spec available (technology limit) [SI]; default reference / 1e3.
        upper: worst acceptable spec [SI]; default reference x 1e3.
        fixed: a given spec [SI] (e.g. a chosen accelerometer): not allocated, but it
            consumes part of the budget.
    """

    reference: float = 1.0
    cost: float = 0.0
    exponent: float = 1.0
    lower: float | None = None
    upper: float | None = None
    fixed: float | None = None

    def __post_init__(self):
        if self.fixed is not None:
            if not (math.isfinite(self.fixed) and self.fixed >= 0):
                raise ValueError(f"fixed={self.fixed!r} must be a finite spec >= 0")
            return
        for name in ("reference", "cost", "exponent"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v!r} must be a finite positive number")
        lo, hi = self.limits
        if not (0 < lo <= hi and math.isfinite(hi)):
            raise ValueError(f"limits conflict: lower={lo!r} must be positive and <= upper={hi!r}")

    @property
    def limits(self) -> tuple[float, float]:
        lo = self.reference / 1e3 if self.lower is None else self.lower
        hi = self.reference * 1e3 if self.upper is None else self.upper
        return lo, hi

    def cost_of(self, spec: float) -> float:
        if self.fixed is not None:
            return 0.0
        return self.cost * (self.reference / spec) ** self.exponent


# --- the constraint rows as JAX functions of the mission ------------------------------------


def _alignment_map(mission_alignment: str, latitude, earth: Earth):
    """(6, n_budget) matrix: model sources = map @ budget sources (alignment couplings)."""
    budget = list(schuler.SOURCES)
    if mission_alignment in ("levelled", "self"):
        budget.remove("psi0")
    if mission_alignment == "self":
        budget.remove("psi_z0")
    rows = []
    for s in schuler.SOURCES:
        row = [jnp.asarray(1.0 if b == s else 0.0, DTYPE) for b in budget]
        if s == "psi0" and mission_alignment in ("levelled", "self"):
            row = [
                jnp.asarray(-1.0 / earth.gravity if b == "eps_a" else 0.0, DTYPE) for b in budget
            ]
        if s == "psi_z0" and mission_alignment == "self":
            c = earth.rate * jnp.cos(latitude)
            row = [(-1.0 / c if b == "eps_g" else jnp.asarray(0.0, DTYPE)) for b in budget]
        rows.append(jnp.stack(row))
    return jnp.stack(rows), tuple(budget)


def _times(mission: Mission, requirement: Requirement, duration):
    start = requirement.start(float(mission.duration))
    first = jnp.maximum(start, duration / mission.points)
    return first + (duration - first) * jnp.linspace(0.0, 1.0, mission.points)


def _sensitivity_rows(mission: Mission, requirement: Requirement, latitude, duration):
    """(T,) times and (T, n_budget) position sensitivities, differentiable in both args."""
    t = _times(mission, requirement, duration)
    earth = jax.tree.map(lambda x: jnp.asarray(x, DTYPE), mission.earth)
    if mission.model == "local-level":
        names = _alignment_map(mission.alignment, 0.0, mission.earth)[1]
        return t, _rows_jit(t, latitude, earth, mission.alignment, requirement.k is not None, names)
    grid = schuler._Grid(False, mission.points, 0, False)
    sens = schuler._sensitivity_core((t,), latitude, earth, grid, "position")
    s_model = jnp.stack([getattr(sens, s) for s in schuler.SOURCES], axis=1)  # (T, 6)
    amap, _ = _alignment_map(mission.alignment, latitude, earth)
    return t, s_model @ amap


#: 3D meaning of each budget source: the INSErrors field and the axes one spec applies to
#: (body = NED for the level, north-pointing vehicle). A spec is per axis: "eps_g" is the
#: sigma (or bound) of each level gyro, "psi0" of each initial tilt.
SOURCES_3D = {
    "psi0": ("attitude0", (0, 1)),
    "eps_a": ("accel_bias", (0, 1)),
    "eps_g": ("gyro_bias", (0, 1)),
    "eps_gz": ("gyro_bias", (2,)),
    "v0": ("velocity0", (0, 1)),
    "psi_z0": ("attitude0", (2,)),
}
_FIELD_OFFSET = {"gyro_bias": 0, "accel_bias": 3, "attitude0": 6, "velocity0": 9}


def _rows_local_level(t, latitude, earth, alignment: str, statistical: bool, names: tuple):
    """(T, n_budget) horizontal sensitivities of the 3D model, one column per budget source.

    Each axis j of a source has the horizontal sensitivity h_j = |d (N, E) / d e_j|: the
    response to a unit error, the model being linear (one batched exact propagation of the
    12 unit errors, alignment included: levelling sets the tilts from the accelerometers,
    gyrocompassing the heading from the east gyro, :func:`local_level.align`).
    The axes share one spec, so a source's row is sqrt(sum_j h_j^2) (statistical: the DRMS of
    independent axes) or sum_j h_j (worst case: the triangle inequality)."""
    from . import local_level

    # the time grid and static flags (the Earth is traced: its gravity enters env below)
    args = local_level._prepare(
        local_level._zero_errors(), t, 0.0, "none", (0.0, 0.0, 0.0), WGS84, 100.0
    )
    env = local_level._stationary_env(latitude, jnp.zeros(3, DTYPE))
    env["force"] = jnp.stack([0.0 * earth.gravity, 0.0 * earth.gravity, -earth.gravity])[None]
    # the error is linear in the sources: propagate the 12 unit errors as one batch
    eye = jnp.eye(12, dtype=DTYPE)
    e = local_level.INSErrors(
        eye[:, 0:3], eye[:, 3:6], eye[:, 6:9], eye[:, 9:12], jnp.zeros((12, 3), DTYPE),
        jnp.zeros((12,), DTYPE),
    )  # fmt: skip
    if alignment in ("levelled", "self"):
        a = local_level.align(e, latitude, earth=earth).attitude0
        if alignment == "levelled":  # levelling only: the heading error stays given
            a = a.at[:, 2].set(eye[:, 8])
        e = dataclasses.replace(e, attitude0=a)
    pos = local_level._core(e, args[1], env, env, earth, args[5], args[6]).position
    jac = jnp.moveaxis(pos[..., :2], 0, -1)  # (T, 2, 12)
    h2 = jac[:, 0] ** 2 + jac[:, 1] ** 2
    cols = []
    for name in names:
        field, axes = SOURCES_3D[name]
        sel = h2[:, [_FIELD_OFFSET[field] + a for a in axes]]
        if statistical:
            cols.append(jnp.sqrt(jnp.sum(sel, axis=1) + 1e-300))
        else:
            cols.append(jnp.sum(jnp.sqrt(sel + 1e-300), axis=1))
    return jnp.stack(cols, axis=1)


_rows_jit = jax.jit(_rows_local_level, static_argnames=("alignment", "statistical", "names"))


# --- continuous allocation ------------------------------------------------------------------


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
    # (specs, duals, bound) of this solve, for Allocator.cost_derivative (not part of the
    # result's value: a later solve of the same allocator must not change this one's)
    _solution: tuple | None = dataclasses.field(default=None, repr=False, compare=False)


_GUESS_UNITS = {"gyro": "deg/h", "accel": "ug", "att0": "arcsec", "vel0": "m/s"}


def _display(source: str, value: float) -> str:
    unit = schuler.DISPLAY_UNITS.get(source) or _GUESS_UNITS.get(source.split("_")[0])
    if unit is None:
        return f"{value:.4g} (SI)"
    return f"{units.to(value, unit):.4g} {unit}"


def _check_sources(mission: Mission, sources: dict) -> None:
    if not isinstance(sources, dict) or not sources:
        raise ValueError("sources must be a non-empty dict {source name: SourceBudget}")
    valid = mission.sources
    for name, sb in sources.items():
        if name not in valid:
            extra = ""
            if name in schuler.SOURCES:
                extra = f" (alignment={mission.alignment!r} determines it)"
            raise ValueError(f"unknown source {name!r}{extra}; expected one of {', '.join(valid)}")
        if not isinstance(sb, SourceBudget):
            raise ValueError(f"sources[{name!r}] must be a SourceBudget, got {type(sb).__name__}")
    if all(sb.fixed is not None for sb in sources.values()):
        raise ValueError("every source is fixed: there is nothing to allocate")


class Allocator:
    """A compiled continuous allocation problem: build once, re-solve fast.

    Args:
        mission, requirement: see :class:`Mission`, :class:`Requirement`.
        sources: ``{source: SourceBudget}``; sources of the mission left out are assumed
            error-free (listed in :attr:`Allocation.assumed_zero`).

    Example:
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

    def __init__(self, mission: Mission, requirement: Requirement, sources: dict):
        _check_sources(mission, sources)
        t, s_budget = _sensitivity_rows(
            mission,
            requirement,
            jnp.asarray(mission.latitude, DTYPE),
            jnp.asarray(mission.duration, DTYPE),
        )
        budget_names = _alignment_map(mission.alignment, 0.0, mission.earth)[1]
        sens = {s: np.asarray(s_budget[:, budget_names.index(s)]) for s in mission.sources}
        self.mission: Mission | None = mission
        self._budget_names = budget_names
        self._setup(
            np.asarray(t), sens, requirement, sources, radial=mission.model == "local-level"
        )

    @classmethod
    def from_sensitivities(
        cls,
        times,
        sensitivities: dict,
        requirement: Requirement,
        sources: dict,
        *,
        radial: bool = False,
    ) -> Allocator:
        """An allocator on sensitivities computed elsewhere (e.g. the 3D model).

        Args:
            times: (T,) constraint times [s].
            sensitivities: ``{source: (T,) |d error / d source|}``; for a horizontal 3D
                error pass hypot(S_N, S_E): the statistical rule then bounds the radial RMS
                error (DRMS) and the worst-case rule remains a valid (triangle) bound.
            requirement, sources: as for the mission-based constructor (source names are
                the keys of ``sensitivities``).
            radial: the sensitivities are of a 2-D horizontal error (DRMS rows): the
                statistic's factor is then :data:`STATISTICS_RADIAL`'s (valid for any ellipse)
                instead of the 1-D one.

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
        self = cls.__new__(cls)
        self.mission = None
        self._budget_names = tuple(sensitivities)
        self._setup(
            times,
            {k: np.asarray(v, dtype=float) for k, v in sensitivities.items()},
            requirement,
            sources,
            radial=radial,
        )
        return self

    def _setup(self, times, sens, requirement, sources, radial: bool = False):
        names = tuple(sens)
        self.requirement, self.sources = requirement, dict(sources)
        self.free = tuple(s for s in names if s in sources and sources[s].fixed is None)
        self.fixed = tuple(s for s in names if s in sources and sources[s].fixed is not None)
        self.assumed_zero = tuple(s for s in names if s not in sources)
        self.k = (STATISTICS_RADIAL if radial else STATISTICS)[requirement.statistic]
        self.statistical = self.k is not None
        self.times = times
        self.sens = sens
        n, T = len(self.free), len(self.times)
        # normalised variables: u = s / s_ref (worst case) or (s / s_ref)^2 (statistical)
        self._ref = np.array([sources[s].reference for s in self.free])
        lo = np.array([sources[s].limits[0] for s in self.free]) / self._ref
        hi = np.array([sources[s].limits[1] for s in self.free]) / self._ref
        q = np.array([sources[s].exponent for s in self.free])
        cost_ref = np.array([sources[s].cost for s in self.free])
        if self.statistical:
            lo, hi, q = lo**2, hi**2, q / 2
        self._u = cp.Variable(n, pos=True)
        self._a = cp.Parameter((T, n), nonneg=True)
        self._rhs = cp.Parameter(T)
        cost = cp.sum(
            cp.hstack(
                [
                    c * cp.power(self._u[i], -float(qi))
                    for i, (c, qi) in enumerate(zip(cost_ref, q, strict=True))
                ]
            )
        )
        self._rows = self._a @ self._u <= self._rhs
        self._problem = cp.Problem(cp.Minimize(cost), [self._rows, self._u >= lo, self._u <= hi])
        self._lo, self._hi = lo, hi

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

    def _achieved(self, specs: dict) -> tuple[np.ndarray, dict]:
        names = self.free + self.fixed
        if self.statistical:
            contrib = {s: self.k * np.abs(self.sens[s]) * specs[s] for s in names}
            total = np.sqrt(sum(c**2 for c in contrib.values()))
        else:
            contrib = {s: np.abs(self.sens[s]) * specs[s] for s in names}
            total = sum(contrib.values())
        return total, contrib

    def solve(self, bound_scale: float = 1.0) -> Allocation:
        """Solve with the requirement's bound multiplied by ``bound_scale`` (re-uses the
        compiled problem: only Parameter values change)."""
        if not (math.isfinite(bound_scale) and bound_scale > 0):
            raise ValueError(f"bound_scale={bound_scale!r} must be a finite positive number")
        bound = bound_scale * np.asarray(self.requirement.bound_at(self.times), dtype=float)
        w, rhs, _scale = self._weights(bound)
        fixed_specs = {s: self.sources[s].fixed for s in self.fixed}
        best = {s: self.sources[s].limits[0] for s in self.free} | fixed_specs
        best_err, best_contrib = self._achieved(best)
        if np.any(best_err > bound * (1 + 1e-9)):
            return self._infeasible(bound, best, best_err, best_contrib)
        self._a.value, self._rhs.value = w, rhs
        self._problem.solve(solver=cp.CLARABEL, **_CLARABEL_TOLERANCES)
        if self._problem.status not in ("optimal", "optimal_inaccurate"):
            raise RuntimeError(f"solver ended with status {self._problem.status!r}")
        u = np.clip(np.asarray(self._u.value), self._lo, self._hi)
        ref = self._ref
        spec = ref * (np.sqrt(u) if self.statistical else u)
        specs = dict(zip(self.free, spec.tolist(), strict=True)) | fixed_specs
        achieved, contrib = self._achieved(specs)
        lam = np.maximum(np.asarray(self._rows.dual_value), 0.0)
        # d cost*/d b_t for the un-normalised rows (see the module docstring)
        # active: (numerically) zero slack in the normalised row; the interior-point duals of
        # the other rows are solver residue and are zeroed
        slack = np.asarray(rhs - w @ u)
        active = (slack < 1e-5) & (lam > 0)
        lam = np.where(active, lam, 0.0)
        dcost_db = -(2.0 if self.statistical else 1.0) * lam / bound
        costs = {s: self.sources[s].cost_of(specs[s]) for s in self.free}
        costs |= {s: 0.0 for s in self.fixed}
        return self._allocation(specs, costs, bound, achieved, contrib, active, dcost_db, lam)

    def _allocation(self, specs, costs, bound, achieved, contrib, active, dcost_db, lam):
        return Allocation(
            feasible=True,
            specs=specs,
            specs_display={s: _display(s, v) for s, v in specs.items()},
            cost=float(sum(costs.values())),
            cost_by_source=costs,
            times=self.times,
            bound=bound,
            achieved=achieved,
            contributions=contrib,
            critical_times=self.times[active],
            shadow_prices=dcost_db,
            shadow_price=float(dcost_db.sum()),
            margin=float(np.min(bound - achieved)),
            fixed=self.fixed,
            assumed_zero=self.assumed_zero,
            statistic=self.requirement.statistic,
            _solution=(specs, lam, bound),
        )

    def _infeasible(self, bound, best, best_err, best_contrib) -> Allocation:
        ratio = best_err / bound
        i = int(np.argmax(ratio))
        t = self.times[i]
        where = f"at t = {units.to(t, 'h'):.3g} h the bound is {units.to(bound[i], 'nmi'):.4g} nmi"
        fixed_err = (
            self._achieved(
                {s: self.sources[s].fixed for s in self.fixed} | {s: 0.0 for s in self.free}
            )[0]
            if self.fixed
            else np.zeros_like(bound)
        )
        if self.fixed and fixed_err[i] > bound[i]:
            shares = sorted(self.fixed, key=lambda s: -best_contrib[s][i])
            why = (
                f"infeasible: {where}, but the fixed sources alone give "
                f"{units.to(fixed_err[i], 'nmi'):.4g} nmi ("
                + ", ".join(
                    f"{s} = {_display(s, best[s])}: {units.to(best_contrib[s][i], 'nmi'):.3g} nmi"
                    for s in shares
                )
                + ")"
            )
        else:
            order = sorted(best_contrib, key=lambda s: -best_contrib[s][i])
            why = (
                f"infeasible: {where}, but even with every free source at its best available "
                f"spec (its lower limit) the error is {units.to(best_err[i], 'nmi'):.4g} nmi; "
                "largest contributions: "
                + ", ".join(
                    f"{s} ({'fixed' if s in self.fixed else 'at limit'} {_display(s, best[s])}): "
                    f"{units.to(best_contrib[s][i], 'nmi'):.3g} nmi"
                    for s in order[:3]
                )
            )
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
            margin=float(np.min(bound - best_err)),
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
        if self.mission is None:
            raise ValueError(
                "cost_derivative needs a Mission (this allocator was built from sensitivities)"
            )
        if allocation._solution is None:
            raise ValueError("the allocation carries no dual solution (it was not made by solve)")
        specs, lam, bound = allocation._solution
        s_free = np.array([specs[s] for s in self.free])
        s_fixed = np.array([specs[s] for s in self.fixed])
        idx_free = [self._budget_names.index(s) for s in self.free]
        idx_fixed = [self._budget_names.index(s) for s in self.fixed]
        k = self.k
        scale_b = float(  # the bound_scale of the last solve
            bound[-1] / np.asarray(self.requirement.bound_at(self.times[-1]))
        )

        def g(theta):
            lat, dur = theta[0], theta[1]
            t, sb = _sensitivity_rows(self.mission, self.requirement, lat, dur)
            b = scale_b * self.requirement.bound_at(t)
            if self.statistical:
                err2 = (sb[:, idx_free] ** 2) @ (s_free**2)
                if idx_fixed:
                    err2 = err2 + (sb[:, idx_fixed] ** 2) @ (s_fixed**2)
                return err2 - (b / k) ** 2
            err = jnp.abs(sb[:, idx_free]) @ s_free
            if idx_fixed:
                err = err + jnp.abs(sb[:, idx_fixed]) @ s_fixed
            return err - b

        theta = jnp.array([self.mission.latitude, self.mission.duration], DTYPE)
        jac = np.asarray(jax.jacfwd(g)(theta))  # (T, 2)
        # duals of the normalised rows -> duals of the un-normalised rows
        norm = (bound / k) ** 2 if self.statistical else bound
        mu = lam / norm
        d = mu @ jac
        return {"latitude": float(d[0]), "duration": float(d[1])}


def allocate(mission: Mission, requirement: Requirement, sources: dict) -> Allocation:
    """Cheapest continuous specs meeting ``requirement`` (see :class:`Allocator`)."""
    return Allocator(mission, requirement, sources).solve()


# --- catalog allocation (MILP) --------------------------------------------------------------


@contextlib.contextmanager
def _quiet_stdout():
    """Silence C-level writes to stdout (HiGHS prints a banner whatever its options say),
    which would otherwise corrupt the CLI's --json output."""
    sys.stdout.flush()
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # captured / not a real file
        yield
        return
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, fd)
        os.close(saved)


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
    return catalog_milp(alloc, list(catalog.grades), slots, catalog.spec, catalog.cost, fixed)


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
    with _quiet_stdout():
        prob.solve(solver=cp.HIGHS, output_flag=False)
    if prob.status not in ("optimal", "optimal_inaccurate"):
        best = {s: min(spec(gr, s) for gr in names) for s in slotted} | fixed
        err, contrib = alloc._achieved(best)
        i = int(np.argmax(err / bound))
        order = sorted(contrib, key=lambda s: -contrib[s][i])
        why = (
            f"infeasible: at t = {units.to(alloc.times[i], 'h'):.3g} h the bound is "
            f"{units.to(bound[i], 'nmi'):.4g} nmi, but the best grade of every slot gives "
            f"{units.to(err[i], 'nmi'):.4g} nmi; largest: "
            + ", ".join(
                f"{s} {_display(s, best[s])}: {units.to(contrib[s][i], 'nmi'):.3g} nmi"
                for s in order[:3]
            )
        )
        return CatalogAllocation(
            False, {}, math.inf, {}, alloc.times, bound, err, float(np.min(bound - err)), why
        )
    choice = np.asarray(z.value).argmax(axis=1)
    grades = {slot: names[choice[j]] for j, slot in enumerate(slots)}
    specs = {s: spec(grades[slot], s) for slot, srcs in slots.items() for s in srcs} | fixed
    err, _ = alloc._achieved(specs)
    total = float(sum(cost_of(grades[slot], slot) for slot in slots))
    return CatalogAllocation(
        True, grades, total, specs, alloc.times, bound, err, float(np.min(bound - err))
    )


# --- study files (TOML) ---------------------------------------------------------------------

_SOURCE_DIMENSION = {
    "psi0": "angle",
    "eps_a": "acceleration",
    "eps_g": "angular rate",
    "eps_gz": "angular rate",
    "v0": "velocity",
    "psi_z0": "angle",
}

#: The built-in study of ``inspro budget`` with no file (same as examples/cruise-4h.toml).
DEFAULT_STUDY = """
[mission]
duration = "4 h"
latitude = "45 deg"
alignment = "given"
points = 241

[requirement]
rate = "1 nmi/h"
grace = "1 h"
statistic = "95%"

[sources.eps_g]
reference = "0.01 deg/h"
cost = 30000
exponent = 1.0
lower = "0.0005 deg/h"
upper = "100 deg/h"

[sources.eps_gz]
reference = "0.01 deg/h"
cost = 20000
exponent = 1.0
lower = "0.0005 deg/h"
upper = "100 deg/h"

[sources.eps_a]
reference = "50 ug"
cost = 10000
exponent = 1.0
lower = "1 ug"
upper = "10000 ug"

[sources.psi0]
fixed = "5 arcsec"

[sources.psi_z0]
fixed = "0.5 arcmin"

[catalog]
slots = ["gyro", "accelerometer"]
"""


@dataclasses.dataclass(frozen=True)
class Study:
    """A budget study read from TOML: mission, requirement, sources, optional catalog."""

    mission: Mission
    requirement: Requirement
    sources: dict
    catalog: object | None = None
    slots: dict | None = None


def _parse(table: dict, key: str, dimension: str, where: str, default_unit: str | None = None):
    try:
        return units.parse(str(table[key]), dimension, default_unit=default_unit)
    except ValueError as err:
        raise ValueError(f"{where}.{key}: {err}") from None


def load_study(path=None) -> Study:
    """Read a study TOML file (``None``: :data:`DEFAULT_STUDY`). Schema in the README."""
    import tomllib
    from pathlib import Path

    from . import catalog as catalog_module

    if path is None:
        text, where, base = DEFAULT_STUDY, "built-in study", Path(".")
    else:
        p = Path(path)
        if not p.is_file():
            raise ValueError(f"study file {str(path)!r} does not exist")
        text, where, base = p.read_text(), str(path), p.parent
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{where}: not valid TOML: {err}") from None
    for section in ("mission", "requirement", "sources"):
        if section not in raw:
            raise ValueError(f"{where}: missing [{section}] table")
    m, r = raw["mission"], raw["requirement"]
    for key in ("duration", "latitude"):
        if key not in m:
            raise ValueError(f"{where}: [mission] needs {key!r}")
    mission = Mission(
        duration=_parse(m, "duration", "time", "mission", "h"),
        latitude=_parse(m, "latitude", "angle", "mission", "deg"),
        points=int(m.get("points", 241)),
        alignment=m.get("alignment", "given"),
        model=m.get("model", "single-channel"),
    )
    kw = {"statistic": r.get("statistic", "95%")}
    if "bound" in r:
        kw["bound"] = _parse(r, "bound", "length", "requirement")
    if "rate" in r:
        kw["rate"] = _parse(r, "rate", "velocity", "requirement")
    if "grace" in r:
        kw["grace"] = _parse(r, "grace", "time", "requirement", "h")
    if "profile" in r:
        try:
            kw["profile"] = tuple(
                (units.parse(str(tt), "time", default_unit="h"), units.parse(str(bb), "length"))
                for tt, bb in r["profile"]
            )
        except (ValueError, TypeError) as err:
            raise ValueError(f"requirement.profile: {err}") from None
    requirement = Requirement(**kw)
    sources = {}
    for name, body in raw["sources"].items():
        if name not in _SOURCE_DIMENSION:
            raise ValueError(
                f"{where}: unknown source [sources.{name}]; expected one of "
                f"{', '.join(_SOURCE_DIMENSION)}"
            )
        dim, here = _SOURCE_DIMENSION[name], f"sources.{name}"
        if "fixed" in body:
            sources[name] = SourceBudget(fixed=_parse(body, "fixed", dim, here))
            continue
        for key in ("reference", "cost"):
            if key not in body:
                raise ValueError(f"{where}: [{here}] needs {key!r} (or 'fixed')")
        sources[name] = SourceBudget(
            reference=_parse(body, "reference", dim, here),
            cost=float(body["cost"]),
            exponent=float(body.get("exponent", 1.0)),
            lower=_parse(body, "lower", dim, here) if "lower" in body else None,
            upper=_parse(body, "upper", dim, here) if "upper" in body else None,
        )
    cat, slots = None, None
    if "catalog" in raw:
        c = raw["catalog"]
        cat = catalog_module.load(base / c["file"] if "file" in c else None)
        names = c.get("slots", list(cat.slots))
        unknown = [s for s in names if s not in cat.slots]
        if unknown:
            raise ValueError(
                f"{where}: catalog.slots {unknown} not in the catalog ({', '.join(cat.slots)})"
            )
        slots = {s: cat.slots[s][0] for s in names}
    return Study(mission, requirement, sources, cat, slots)


# --- noise terms from the covariance analysis -------------------------------------------------

#: Covariance source groups with a single spec each, and the SensorSpec field that scales them.
NOISE_GROUPS = {
    "gyro random walk": ("gyro", "random_walk"),
    "accel random walk": ("accel", "random_walk"),
    "gyro rate random walk": ("gyro", "rate_random_walk"),
    "accel rate random walk": ("accel", "rate_random_walk"),
    "gyro bias instability": ("gyro", "instability"),
    "accel bias instability": ("accel", "instability"),
    "gyro turn-on bias": ("gyro", "bias"),
    "accel turn-on bias": ("accel", "bias"),
}


def covariance_sensitivities(cov, imu) -> dict:
    """Rows for :meth:`Allocator.from_sensitivities` from a covariance analysis, so the
    statistical rule budgets noise terms too: each group's horizontal variance is
    proportional to its spec squared (the models are linear in the noise amplitudes), so
    S_g(t) = sqrt(var_g(t)) / spec_g is exact. Gauss-Markov rows hold for the analysed
    correlation time. Groups whose spec is zero, or that mix axes with different specs, are
    left out.

    Args:
        cov: an :class:`inspro.covariance.Covariance` of the mission (3D horizontal, or the
            single channel's north error).
        imu: the :class:`inspro.sensors.IMUSpec` it was computed with.

    Returns:
        ``{group: (T,) array}`` in metres per unit of the group's spec (SI).
    """
    idx = cov._horizontal_idx()
    out = {}
    for group, (triad, field) in NOISE_GROUPS.items():
        if group not in cov.contributions:
            continue
        spec = getattr(imu, triad).axes(field)
        if not np.all(spec == spec[0]) or spec[0] <= 0:
            continue
        var = sum(np.asarray(cov.contributions[group])[:, i, i] for i in idx)
        out[group] = np.sqrt(np.maximum(var, 0.0)) / spec[0]
    return out
