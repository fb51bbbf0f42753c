"""What-ifs without editing code: a study swept over latitude, duration, requirement,
statistic and model, one allocation (and catalog choice) per combination, as a table.

Each combination is the study with those fields replaced (:func:`dataclasses.replace` on its
mission and requirement); the forward model's compiled functions are shared by every
combination of one model (latitude and duration are traced arguments, so no combination
recompiles), and the rows are the same exact propagations as :func:`run_study`'s.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence

from .. import units
from .._table import Table, column
from .allocate import Allocator
from .milp import allocate_catalog
from .specs import SPEC_UNITS
from .study import Study

__all__ = ["Sweep", "sweep", "what_if"]

_AXES = ("model", "statistic", "latitude", "duration", "rate", "bound")


class Sweep(Table):
    """One row per combination; columns named with their units.

    Attributes:
        columns: ``{name: (N,) array}``: the swept values (``latitude [deg]``,
            ``duration [h]``, ``rate [nmi/h]`` or ``bound [nmi]``, ``statistic``,
            ``model``), then ``feasible``, ``cost``, ``margin [nmi]`` (NaN where
            infeasible), one ``SOURCE [unit]`` per allocated source (its spec in its datasheet
            unit), and with a catalog ``grade SLOT`` per slot and ``catalog cost``.
        diagnoses: (N,) why a combination is infeasible ('' where feasible).
    """


def _values(name: str, given) -> list:
    if given is None:
        return [None]
    vals = [given] if isinstance(given, (str, float, int)) else list(given)
    if not vals:
        raise ValueError(f"{name}=[]: give at least one value (or None to keep the study's)")
    return vals


def sweep(
    study: Study,
    *,
    latitude: Sequence[float] | float | None = None,
    duration: Sequence[float] | float | None = None,
    rate: Sequence[float] | float | None = None,
    bound: Sequence[float] | float | None = None,
    statistic: Sequence[str] | str | None = None,
    model: Sequence[str] | str | None = None,
    catalog: bool = True,
    progress=None,
) -> Sweep:
    """Allocate ``study`` for every combination of the values given (the others kept).

    Args:
        study: a :class:`~inspro.budget.study.Study` (:func:`inspro.budget.load_study`).
        latitude: [rad], one value or several.
        duration: [s].
        rate: requirement drift rate [m/s] (replaces the study's bound or rate).
        bound: requirement bound [m] (replaces the study's bound or rate).
        statistic: ``"95%"``, ``"1-sigma"``, ``"CEP50"``, ``"worst-case"``, ...
        model: ``"single-channel"`` or ``"local-level"``.
        catalog: choose catalog grades too (when the study has a catalog).
        progress: an :class:`inspro.progress.ProgressMeter` (one step per combination).

    Returns:
        A :class:`Sweep`, rows in the order of the product model x statistic x latitude x
        duration x rate (or bound).

    Examples:
        >>> from inspro import budget, units
        >>> s = budget.sweep(budget.load_study(), latitude=[0.0, 60 * units.DEG], catalog=False)
        >>> [round(float(c)) for c in s.columns["latitude [deg]"]], bool(s.columns["feasible"].all())
        ([0, 60], True)
    """
    from ..progress import as_meter

    if not isinstance(study, Study):
        raise ValueError(f"study must be an inspro.budget.Study, got {type(study).__name__}")
    if rate is not None and bound is not None:
        raise ValueError("give rate or bound, not both (the requirement is one or the other)")
    axes = {
        "model": _values("model", model),
        "statistic": _values("statistic", statistic),
        "latitude": _values("latitude", latitude),
        "duration": _values("duration", duration),
        "rate": _values("rate", rate),
        "bound": _values("bound", bound),
    }
    combos = list(itertools.product(*(axes[a] for a in _AXES)))
    cases = []  # every combination checked before any work
    for combo in combos:
        values = dict(zip(_AXES, combo, strict=True))
        try:
            cases.append(what_if(study, **values))
        except ValueError as err:
            shown = {k: v for k, v in values.items() if v is not None}
            raise ValueError(f"sweep {shown}: {err}") from None
    meter = as_meter(progress)
    names = [s for s, sb in study.sources.items() if sb.fixed is None]
    rows, diagnoses = [], []
    meter.start(len(cases), "sweep")
    try:
        for case in cases:
            mission, req = case.mission, case.requirement
            alloc = Allocator(mission, req, study.sources).solve()
            row: dict = {
                "model": mission.model,
                "statistic": req.statistic,
                "latitude [deg]": math.degrees(mission.latitude),
                "duration [h]": mission.duration / units.HOUR,
            }
            if req.rate is not None:
                row["rate [nmi/h]"] = req.rate / units.NMI_PER_HOUR
            else:
                row["bound [nmi]"] = (req.bound or math.nan) / units.NMI
            row["feasible"] = bool(alloc.feasible)
            row["cost"] = alloc.cost if alloc.feasible else math.nan
            row["margin [nmi]"] = alloc.margin / units.NMI if alloc.feasible else math.nan
            for s in names:
                unit = SPEC_UNITS.get(s)
                value = alloc.specs.get(s, math.nan) if alloc.feasible else math.nan
                key = f"{s} [{unit}]" if unit else f"{s} [SI]"
                row[key] = units.to(value, unit) if unit and math.isfinite(value) else value
            if catalog and study.catalog is not None:
                fixed = {s: sb.fixed for s, sb in study.sources.items() if sb.fixed is not None}
                cat = allocate_catalog(mission, req, study.catalog, study.slots, fixed)
                for slot in study.slots or {}:
                    row[f"grade {slot}"] = cat.grades.get(slot, "-") if cat.feasible else "-"
                row["catalog cost"] = cat.cost if cat.feasible else math.nan
            rows.append(row)
            diagnoses.append("" if alloc.feasible else str(alloc.diagnosis))
            meter.update()
    finally:
        meter.close()
    keys = list(dict.fromkeys(k for r in rows for k in r))
    columns = {k: column([r.get(k) for r in rows]) for k in keys}
    return Sweep(columns, tuple(diagnoses))


def what_if(
    study: Study,
    *,
    latitude: float | None = None,
    duration: float | None = None,
    rate: float | None = None,
    bound: float | None = None,
    statistic: str | None = None,
    model: str | None = None,
) -> Study:
    """``study`` with the fields given replaced (SI: latitude [rad], duration [s], rate
    [m/s] or bound [m], which replaces the requirement's rate, bound or profile); the others
    kept. A bad value is a ValueError naming it, as is a duration within the requirement's
    grace (nothing left to bound). One row of :func:`sweep`; ``inspro budget``'s overrides."""
    if rate is not None and bound is not None:
        raise ValueError("give rate or bound, not both (the requirement is one or the other)")
    given: dict = {"latitude": latitude, "duration": duration, "model": model}
    mission_kw = {k: v for k, v in given.items() if v is not None}
    req_kw: dict = {}
    if statistic is not None:
        req_kw["statistic"] = statistic
    if rate is not None:
        req_kw |= {"rate": float(rate), "bound": None, "profile": None}
    if bound is not None:
        req_kw |= {"bound": float(bound), "rate": None, "profile": None}
    try:
        mission = dataclasses.replace(study.mission, **mission_kw)
        req = dataclasses.replace(study.requirement, **req_kw)
    except TypeError as err:
        raise ValueError(str(err)) from None
    if req.rate is not None and not req.grace < mission.duration:
        raise ValueError(
            f"duration={mission.duration / 3600:g} h is within the requirement's grace "
            f"({req.grace / 3600:g} h): nothing to bound"
        )
    return dataclasses.replace(study, mission=mission, requirement=req)
