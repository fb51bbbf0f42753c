"""What is navigated: one typed, frozen, validated object every analysis takes.

A :class:`Scenario` holds the true IMU, the motion (a latitude for a stationary vehicle, or a
:class:`inspro.local_level.Motion`: closed-form :class:`~inspro.local_level.Legs` or sampled
:class:`~inspro.local_level.Trajectory`), the true initial uncertainty, the vertical channel,
the Earth and the time grid. It is checked once, when it is built: an analysis given one
does not check its arguments again, and an invalid combination (a duration past the end of
the trajectory, the baro loop on a moving vehicle, an attitude given with a motion that has
its own) is refused here, with the argument named.

What the vehicle is aided by, and the filter that weighs the aids, is the other half:
:class:`inspro.aided.Aiding`.

Examples:
    >>> from inspro import Scenario, sensors, units
    >>> imu = sensors.IMUSpec.from_datasheet(gyro_bias="0.01 deg/h", accel_bias="50 ug")
    >>> s = Scenario(imu, 45 * units.DEG, duration=3600.0, step=60.0)
    >>> s.times[-1], s.stationary, round(s.latitude / units.DEG, 6)
    (np.float64(3600.0), True, 45.0)
    >>> s.replace(duration=7200.0).times.size
    121
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import _checks
from ._uncertainty import InitialUncertainty
from .earth import WGS84, Earth
from .local_level import VERTICAL, Motion, Vertical
from .sensors import IMUSpec

__all__ = ["Scenario", "refuse_front_door"]


@dataclasses.dataclass(frozen=True)
class Scenario:
    """The true vehicle and its sensors over a time grid (SI units; angles in radians).

    Attributes:
        imu: the true sensor errors (:class:`inspro.sensors.IMUSpec`).
        motion: a latitude [rad] (a stationary vehicle, at ``attitude``) or a
            :class:`inspro.local_level.Motion` (its own attitude; ``jax.grad`` with respect
            to a :class:`~inspro.local_level.Legs` through :func:`inspro.aided.motion_statistic`).
        duration: [s], a multiple of ``step`` (default: the motion's span; needed when
            stationary).
        step: the analysis step [s] (the IMU / filter step of the aided analyses, the
            discretisation step on a trajectory; exact at any step on constant dynamics).
        initial: the true initial 1-sigma errors (default: none).
        vertical: ``"none"`` (altitude held), ``"free"`` (the unstable vertical channel) or
            ``"baro"`` (baro-damped; stationary only: on a trajectory aid the height with an
            :class:`inspro.aided.BaroAltitude` and ``vertical="free"``).
        attitude: (roll, pitch, heading) [rad] of a stationary vehicle.
        baro_time_constant: [s] of the baro loop (``vertical="baro"``).
        earth: the :class:`inspro.Earth` (default the sphere,
            :data:`inspro.earth.WGS84_ELLIPSOID` for the ellipsoid).
    """

    imu: IMUSpec
    motion: Motion | float
    duration: float | None = None
    step: float = 1.0
    initial: InitialUncertainty = dataclasses.field(default_factory=InitialUncertainty)
    vertical: Vertical = "none"
    attitude: tuple = (0.0, 0.0, 0.0)
    baro_time_constant: float = 100.0
    earth: Earth = WGS84

    def __post_init__(self):
        if not isinstance(self.imu, IMUSpec):
            raise ValueError(
                f"imu must be an inspro.sensors.IMUSpec, got {type(self.imu).__name__}"
            )
        initial = InitialUncertainty() if self.initial is None else self.initial
        if not isinstance(initial, InitialUncertainty):
            raise ValueError(
                f"initial must be an inspro.aided.InitialUncertainty, got {type(initial).__name__}"
            )
        object.__setattr__(self, "initial", initial)
        _checks.check_earth(self.earth)
        if self.vertical not in VERTICAL:
            raise ValueError(
                f"vertical={self.vertical!r}; expected one of {', '.join(map(repr, VERTICAL))}"
            )
        try:
            attitude = tuple(float(a) for a in np.broadcast_to(self.attitude, (3,)))
        except (TypeError, ValueError):
            raise ValueError(
                f"attitude={self.attitude!r} must be (roll, pitch, heading) in radians"
            ) from None
        if not all(map(math.isfinite, attitude)):
            raise ValueError(f"attitude={self.attitude!r} must be finite (radians)")
        object.__setattr__(self, "attitude", attitude)
        if not (_real(self.baro_time_constant) and self.baro_time_constant > 0):
            raise ValueError(
                f"baro_time_constant={self.baro_time_constant!r} s must be a positive number"
            )
        if isinstance(self.motion, Motion):
            if any(attitude):
                raise ValueError(
                    f"attitude={self.attitude!r} is for a stationary vehicle: the motion "
                    "carries its own attitude"
                )
            if self.vertical == "baro":
                raise ValueError(
                    "vertical='baro' (the baro-damped loop) is modelled for a stationary vehicle; "
                    "on a trajectory use vertical='free' with an inspro.aided.BaroAltitude aid"
                )
            span = float(self.motion.span)
        elif _real(self.motion):
            _checks.check_latitude(self.motion, "motion (the latitude of a stationary vehicle)")
            object.__setattr__(self, "motion", float(self.motion))
            span = math.inf
        else:
            raise ValueError(
                f"motion={self.motion!r}: expected a latitude [rad] or an inspro.local_level "
                "Motion (Legs or Trajectory)"
            )
        step, duration = self.step, span if self.duration is None else self.duration
        if duration == math.inf:
            raise ValueError("duration [s] is needed for a stationary vehicle")
        if not (_real(step) and math.isfinite(step) and step > 0):
            raise ValueError(f"step={step!r} s must be a positive number")
        if not (_real(duration) and math.isfinite(duration) and duration >= step):
            raise ValueError(f"duration={duration!r} s must be a number >= step ({step!r} s)")
        if duration > span * (1 + 1e-12):
            raise ValueError(f"duration={duration!r} s goes beyond the motion ({span!r} s)")
        n = round(duration / step)
        if abs(n * step - duration) > 1e-9 * duration:
            raise ValueError(f"duration={duration!r} s must be a multiple of step={step!r} s")
        object.__setattr__(self, "duration", float(duration))
        object.__setattr__(self, "step", float(step))

    @property
    def stationary(self) -> bool:
        """True for a vehicle at rest at a latitude (``motion`` is a number)."""
        return not isinstance(self.motion, Motion)

    @property
    def latitude(self) -> float:
        """The (starting) latitude [rad]."""
        if isinstance(self.motion, Motion):
            return float(self.motion.sample(np.array([0.0]), self.earth)["lat"][0])
        return float(self.motion)

    @property
    def steps(self) -> int:
        """The number of steps of the time grid."""
        return round(float(self.duration) / self.step)  # type: ignore[arg-type]

    @property
    def end(self) -> float:
        """The last time of the grid [s] (``times[-1]``, without building the grid)."""
        return self.steps * self.step

    @property
    def times(self) -> np.ndarray:
        """The time grid [s]: 0, step, ..., duration."""
        return self.step * np.arange(self.steps + 1)

    def replace(self, **changes) -> Scenario:
        """A copy with ``changes`` (checked again); a new motion keeps ``duration`` only
        when it is given (default: the new motion's span)."""
        if "motion" in changes and "duration" not in changes and not self.stationary:
            changes["duration"] = None
        return dataclasses.replace(self, **changes)


def refuse_front_door(where: str, **given) -> None:
    """A ValueError when a function called with a Scenario is also given its keyword front
    door's arguments (``latitude``, ``initial``, ``attitude``, ``vertical``,
    ``baro_time_constant``, ``earth``) at other than their defaults: one source of truth."""
    defaults = {
        "latitude": None, "initial": None, "attitude": (0.0, 0.0, 0.0), "vertical": "none",
        "baro_time_constant": 100.0, "earth": WGS84,
    }  # fmt: skip
    mixed = []
    for name, value in given.items():
        default = defaults[name]
        if name == "attitude":
            changed = bool(np.any(np.asarray(value, dtype=float) != 0.0))
        elif name == "earth":
            changed = value is not default
        else:
            changed = value is not default and value != default
        if changed:
            mixed.append(name)
    if mixed:
        raise ValueError(
            f"{where}(scenario, ...): {', '.join(mixed)} belong in the Scenario "
            "(scenario.replace(...)), not beside it"
        )


def _real(x) -> bool:
    """A real number (Python, NumPy or a concrete JAX scalar), not a bool or a string."""
    if isinstance(x, bool | str | bytes) or np.ndim(x) != 0 or np.iscomplexobj(x):
        return False
    try:
        float(x)
    except (TypeError, ValueError):
        return False
    return True
