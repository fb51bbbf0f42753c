"""What aids the INS, and the filter that weighs the aids: the second half of an aided
analysis' input (the first is the :class:`inspro.Scenario`).

Every aided analysis (:func:`~inspro.aided.aided_covariance`,
:func:`~inspro.aided.aided_monte_carlo`, :func:`~inspro.aided.tuning_sensitivity`,
:func:`~inspro.aided.motion_statistic`, :func:`~inspro.aided.design_motion`) takes
``(scenario, aiding)``; its keyword front door (``imu, motion, measurements=..., duration=...,
...``) builds the two here, in :func:`scenario_and_aiding`, the one place that knows the
keywords.
"""

from __future__ import annotations

import dataclasses
import difflib

from .._uncertainty import InitialUncertainty
from ..earth import WGS84
from ..scenario import Scenario
from .design import FilterDesign
from .measurements import Measurement

__all__ = ["FRONT_DOOR", "Aiding", "scenario_and_aiding"]


@dataclasses.dataclass(frozen=True)
class Aiding:
    """The aids and the filter design (SI).

    Attributes:
        measurements: the aids (:mod:`inspro.aided.measurements`), each with its rate, noise,
            outages and name (the names differ: they are the budget's rows).
        filter: the :class:`FilterDesign` (default: the true IMU and initial uncertainty).

    Examples:
        >>> from inspro import aided
        >>> a = aided.Aiding([aided.GNSSPosition(sigma=2.0, outages=[(600.0, 660.0)])])
        >>> a.names, a.outages
        (('GNSS position noise',), ((600.0, 660.0),))
    """

    measurements: tuple = ()
    filter: FilterDesign = dataclasses.field(default_factory=FilterDesign)

    def __post_init__(self):
        try:
            measurements = tuple(self.measurements)
        except TypeError:
            raise ValueError(
                f"measurements={self.measurements!r} must be a sequence of inspro.aided "
                "measurement models"
            ) from None
        for mz in measurements:
            if not isinstance(mz, Measurement):
                raise ValueError(f"measurements: {mz!r} is not an inspro.aided measurement model")
        object.__setattr__(self, "measurements", measurements)
        names = self.names
        if len(set(names)) != len(names):
            raise ValueError(f"measurement names must differ (the budget's rows): {list(names)}")
        filt = FilterDesign() if self.filter is None else self.filter
        if not isinstance(filt, FilterDesign):
            raise ValueError(
                f"filter must be an inspro.aided.FilterDesign, got {type(filt).__name__}"
            )
        unknown = [k for k in filt.measurement_sigma or {} if k not in names]
        if unknown:
            raise ValueError(
                f"filter.measurement_sigma names {unknown}; the measurements are {list(names)}"
            )
        object.__setattr__(self, "filter", filt)

    @property
    def names(self) -> tuple[str, ...]:
        """The measurements' names."""
        return tuple(mz.name for mz in self.measurements)

    @property
    def outages(self) -> tuple[tuple[float, float], ...]:
        """Every outage of any aid, (start [s], end [s]), sorted, each once."""
        return tuple(sorted({w for mz in self.measurements for w in mz.outages}))

    def check(self, scenario: Scenario) -> None:
        """Refuse what this aiding cannot do on ``scenario`` (the combination's checks): a
        vertical channel the aided analyses do not take, an aid faster than the step or
        too slow to measure once, an outage that begins after the run (windows may: a
        periodic stance's last one)."""
        if scenario.vertical not in ("none", "free"):
            raise ValueError(
                f"vertical={scenario.vertical!r}: an aided analysis takes 'none' (altitude "
                "aided) or 'free' (with a BaroAltitude aid for a damped height)"
            )
        end = scenario.end
        for mz in self.measurements:
            what = f"{type(mz).__name__} {mz.name!r}"
            if mz.rate > 1.0 / scenario.step * (1 + 1e-9):
                raise ValueError(
                    f"{type(mz).__name__}.rate={mz.rate!r} Hz is faster than the step "
                    f"({scenario.step!r} s)"
                )
            if 1.0 / mz.rate > end * (1 + 1e-9):
                raise ValueError(
                    f"{what}: rate={mz.rate!r} Hz measures first at {1.0 / mz.rate:g} s, after "
                    f"the run's end ({end:g} s): it would never measure"
                )
            late = [w for w in mz.outages if w[0] >= end]  # its drift would never be reported
            if late:
                raise ValueError(
                    f"{what}: outages {late[0][0]:g}-{late[0][1]:g} s starts at or after the "
                    f"run's end ({end:g} s): shorten it or lengthen the run"
                )


#: The keyword front door's arguments and their defaults: the Scenario's fields (but the
#: true IMU and the motion, given by position) and the Aiding's.
FRONT_DOOR = {
    "duration": None,
    "step": 1.0,
    "initial": None,
    "vertical": "none",
    "attitude": (0.0, 0.0, 0.0),
    "baro_time_constant": 100.0,
    "earth": WGS84,
    "measurements": (),
    "filter": None,
}


def scenario_and_aiding(first, second, keywords: dict, where: str) -> tuple[Scenario, Aiding]:
    """The (Scenario, Aiding) of an analysis called as ``where(first, second, **keywords)``:
    either ``(scenario, aiding or None)`` with no front-door keywords, or the front door
    ``(imu, motion, duration=..., step=..., measurements=..., filter=..., ...)``."""
    unknown = [k for k in keywords if k not in FRONT_DOOR]
    if unknown:
        k = unknown[0]
        near = difflib.get_close_matches(k, FRONT_DOOR, n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise ValueError(
            f"{where}() got an unexpected keyword {k!r}{hint}; the scenario's and aiding's "
            f"keywords are {', '.join(FRONT_DOOR)}"
        )
    if isinstance(first, Scenario):
        if keywords:
            raise ValueError(
                f"{where}(scenario, aiding): {', '.join(sorted(keywords))} belong in the Scenario "
                "or the Aiding (scenario.replace(...), Aiding(...)), not beside them"
            )
        aiding = Aiding() if second is None else second
        if not isinstance(aiding, Aiding):
            raise ValueError(
                f"{where}(scenario, aiding): aiding must be an inspro.aided.Aiding, got "
                f"{type(aiding).__name__}"
            )
    else:
        kw = {**FRONT_DOOR, **keywords}
        if second is None:
            raise ValueError(
                f"{where}(imu, motion, ...): the motion (a latitude [rad] or a Legs / "
                "Trajectory) is missing"
            )
        first = Scenario(
            first, second, duration=kw["duration"], step=kw["step"],
            initial=kw["initial"] or InitialUncertainty(), vertical=kw["vertical"],
            attitude=kw["attitude"], baro_time_constant=kw["baro_time_constant"],
            earth=kw["earth"],
        )  # fmt: skip
        aiding = Aiding(kw["measurements"], kw["filter"] or FilterDesign())
    aiding.check(first)
    return first, aiding
