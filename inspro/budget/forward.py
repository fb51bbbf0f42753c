"""The forward model of an allocation: the rows of every allocator entry at any times.

An :class:`~.allocate.Allocator` knows no physics: it takes rows (times -> per-entry
sensitivities) and returns numbers. A :class:`MissionRows` computes them from a
free-inertial :class:`~.specs.Mission` (the single channel or the 3D model, the noise
terms from the covariance analysis, tied parts combined) at the constraint grid, at any
times of a re-check, and as a JAX function of the latitude and the duration for the cost
derivatives; :class:`GivenRows` stands for rows computed elsewhere (the 3D sensitivities of
a caller, an aided covariance), which cannot be re-evaluated.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from .. import _programs, schuler
from .rows import combine_tied, noise_rows, rows_at, sensitivity_rows
from .specs import NOISE_SOURCES, Mission, Requirement, SourceBudget, budget_sources

__all__ = ["GivenRows", "MissionRows", "check_sources"]


def check_sources(valid: tuple, sources: dict, statistical: bool, alignment: str = "") -> None:
    """Refuse a budget's ``sources`` that ``valid`` (the model's sources) cannot carry: ties
    to unknown or doubly used sources, noise terms under a worst-case requirement, unknown
    names, every source fixed."""
    if not isinstance(sources, dict) or not sources:
        raise ValueError("sources must be a non-empty dict {source name: SourceBudget}")
    tied: dict[str, str] = {}
    for name, sb in sources.items():
        if not isinstance(sb, SourceBudget):
            raise ValueError(f"sources[{name!r}] must be a SourceBudget, got {type(sb).__name__}")
        if sb.tie is not None:
            for m in sb.tie:
                if m not in valid:
                    raise ValueError(
                        f"sources[{name!r}].tie names {m!r}; expected sources of the mission "
                        f"({', '.join(valid)})"
                    )
                if m in sources or m in tied:
                    where = "has its own entry" if m in sources else f"is tied in {tied[m]!r}"
                    raise ValueError(f"sources[{name!r}].tie: {m!r} {where} already")
                tied[m] = name
            continue
        if name in NOISE_SOURCES:
            if not statistical:
                raise ValueError(
                    f"sources[{name!r}]: a noise term needs a statistical requirement (1-sigma, "
                    "95%, CEP50); its worst case is unbounded"
                )
            continue
        if name not in valid:
            extra = ""
            if name in schuler.SOURCES:
                extra = f" (alignment={alignment!r} determines it)"
            raise ValueError(
                f"unknown source {name!r}{extra}; expected one of {', '.join(valid)}, a noise "
                f"term ({', '.join(NOISE_SOURCES)}) or a part with tie = [...]"
            )
    if all(sb.fixed is not None for sb in sources.values()):
        raise ValueError("every source is fixed: there is nothing to allocate")


class GivenRows:
    """Rows computed elsewhere: fixed at their times, not re-evaluated (no dense re-check,
    no cost derivative). ``length``: the unit the diagnosis speaks; ``as_given``: fixed
    rows that are contributions as they stand (spec 1), shown as such."""

    differentiable = False
    refines = False  # its constraint times stay the given ones

    def __init__(self, times, rows: dict, *, radial: bool, length: str, as_given: tuple):
        self.grid_times, self.grid_rows = times, rows
        self.radial, self.length, self.as_given = radial, length, tuple(as_given)
        self.unit_of: dict = {}

    def at(self, times, *, uniform: bool = False, pad: bool = True) -> dict:
        raise ValueError(
            "achieved_at needs a Mission (this allocator was built from sensitivities)"
        )

    def dense(self, t0: float, t1: float, points: int):
        return None


#: The cost derivative's jitted Jacobian by its key (:meth:`MissionRows.constraint_jacobian`):
#: another allocation of the same mission and requirement in this process reuses the
#: compiled program instead of tracing a new closure (the 32 most recent keys).
_JACOBIANS: dict[str, Callable] = {}


class MissionRows:
    """The rows of a free-inertial :class:`Mission` for ``sources`` under ``requirement``:
    one per budget source the mission models, per noise term (its covariance group's) and
    per tied part (its sources combined, :func:`~.rows.combine_tied`)."""

    length = "nmi"  # the unit a free-inertial diagnosis speaks
    as_given = ()
    refines = True  # the dense re-check adds its peaks to the constraint times

    def __init__(self, mission: Mission, requirement: Requirement, sources: dict):
        self.statistical = requirement.k is not None
        check_sources(mission.sources, sources, self.statistical, mission.alignment)
        self.mission = mission
        self.radial = mission.model == "local-level"
        self._budget_names = budget_sources(mission.alignment)
        self._ties = {n: sb.tie for n, sb in sources.items() if sb.tie is not None}
        self._noise = {n: sb for n, sb in sources.items() if n in NOISE_SOURCES}
        self.unit_of = {n: tie[0] for n, tie in self._ties.items()}  # a part shows its sources'
        t, s_budget = sensitivity_rows(
            mission,
            requirement,
            np.asarray(mission.latitude, dtype=np.float64),  # NumPy: a transfer, not a
            np.asarray(mission.duration, dtype=np.float64),  # small program to compile
        )
        self.grid_times = np.asarray(t)
        self.grid_rows = self._entries(self.grid_times, np.asarray(s_budget))
        self._dense: tuple | None = None

    @property
    def differentiable(self) -> bool:
        """No noise terms: their covariance rows are not traced through latitude and duration."""
        return not self._noise

    def _entries(self, times, s_budget) -> dict:
        """``{entry: (T,)}`` from the mission's (T, n_budget) sensitivities at ``times``."""
        cols = {s: s_budget[:, i] for i, s in enumerate(self._budget_names)}
        cols = {s: cols[s] for s in self.mission.sources}
        if self._noise:
            cols |= noise_rows(self.mission, self._noise, times)
        return combine_tied(cols, self._ties, self.statistical)

    def at(self, times, *, uniform: bool = False, pad: bool = True) -> dict:
        """The rows at ``times`` [s] (concrete; ``uniform``: a uniform grid); with ``pad``
        evaluated on a grid padded to a multiple of 64 times (so the refinements reuse one
        compiled shape)."""
        times = np.asarray(times, dtype=float)
        m = self.mission
        if uniform or not pad:
            rows = rows_at(m, times, m.latitude, statistical=self.statistical, uniform=uniform)
            return self._entries(times, np.asarray(rows))
        padded = np.concatenate([times, np.full(-len(times) % 64, times[-1])])
        rows = np.asarray(rows_at(m, padded, m.latitude, statistical=self.statistical))
        return self._entries(times, rows[: len(times)])

    def dense(self, t0: float, t1: float, points: int):
        """(times, rows) of the dense re-check: ``points`` uniform times (computed once)."""
        if self._dense is None:
            t = np.linspace(t0, t1, points)
            self._dense = (t, self.at(t, uniform=True))
        return self._dense

    def constraint_jacobian(self, times, requirement: Requirement, specs: dict, scale: float):
        """(T, 2) d g_t / d theta of the un-normalised constraint rows g_t at ``specs``
        (``sum_s row_s^2 spec_s^2 - (scale b)^2``, worst case ``sum_s |row_s| spec_s -
        scale b``, b the requirement's bound at t), theta = (latitude [rad], duration [s]):
        forward mode through the exact propagator, the constraint grid moving with the
        duration as :func:`~.rows.constraint_times` moves it; a time not on the grid (a peak
        the re-check added) stays where it is (at a peak d g / d t = 0: the envelope theorem
        over t). One program, kept between the command's runs (its numbers are inputs; what
        it holds, the mission and the requirement, is its key)."""
        m = self.mission
        first0 = float(times[0])
        data = (
            np.asarray((times - first0) / (m.duration - first0), dtype=np.float64),  # grid u
            np.asarray(~np.isin(times, self.grid_times)),  # a re-check's peak: a fixed time
            np.asarray(times, dtype=np.float64),
        )
        start = requirement.start(float(m.duration))
        statistical, budget_names, ties = self.statistical, self._budget_names, self._ties
        names = tuple(specs)

        def rows_of(theta, data):
            (u, peak, fixed_t), lat, dur = data, theta[0], theta[1]
            first = jnp.maximum(start, dur / m.points)
            t = jnp.where(peak, fixed_t, first + (dur - first) * u)
            sb = rows_at(m, t, lat, statistical=statistical)
            cols = {s: sb[:, i] for i, s in enumerate(budget_names)}
            return t, combine_tied(cols, ties, statistical)

        def jacobian(theta, data, spec, scale):
            def g(theta):
                t, cols = rows_of(theta, data)
                b = scale * requirement.bound_at(t)
                if statistical:
                    return sum(cols[s] ** 2 * spec[i] ** 2 for i, s in enumerate(names)) - b**2
                return sum(jnp.abs(cols[s]) * spec[i] for i, s in enumerate(names)) - b

            return jax.jacfwd(g)(theta)

        args = (np.array([m.latitude, m.duration]), data,
                np.array([specs[s] for s in names], dtype=np.float64),
                np.asarray(scale, dtype=np.float64))  # fmt: skip
        key = repr((m, requirement, start, names, sorted(ties.items())))
        if key not in _JACOBIANS:  # the key holds all the closure reads: one jit per key
            if len(_JACOBIANS) >= 32:
                _JACOBIANS.pop(next(iter(_JACOBIANS)))
            _JACOBIANS[key] = jax.jit(jacobian)
        own = functools.partial(_JACOBIANS[key], *args)  # without a folder: this process's
        return np.asarray(_programs.call("budget-cost-derivative", jacobian, key, args, own))
