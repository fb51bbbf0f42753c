"""What a budget is for and what it may spend: requirement, mission, cost models per source."""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import jax
import jax.numpy as jnp
import numpy as np

from .. import schuler, units
from .. import sources as registry
from .._cost import SourceBudget as SourceBudget
from ..earth import WGS84, Earth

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

#: Statistic names of a requirement.
Statistic = Literal["worst-case", "1-sigma", "95%", "CEP50"]
#: Alignment of a budget's mission (see the package docstring).
Alignment = Literal["given", "levelled", "self"]
#: Error model of a budget's mission.
ModelName = registry.Model
ALIGNMENTS: tuple[Alignment, ...] = ("given", "levelled", "self")
MODELS = registry.MODELS


def budget_sources(alignment: str) -> tuple[str, ...]:
    """The single-channel sources a budget allocates under ``alignment`` (the others follow
    from the alignment: levelling fixes psi0, gyrocompassing psi_z0)."""
    drop = {"given": (), "levelled": ("psi0",), "self": ("psi0", "psi_z0")}[alignment]
    return tuple(s for s in schuler.SOURCES if s not in drop)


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

    statistic: Statistic = "95%"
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
    alignment: Alignment = "given"
    earth: Earth = WGS84
    model: ModelName = "single-channel"

    def __post_init__(self):
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration={self.duration!r} s must be a finite positive number")
        if not (math.isfinite(self.latitude) and abs(self.latitude) <= math.pi / 2):
            raise ValueError(
                f"latitude={self.latitude!r} rad is outside [-90, 90] deg (radians expected)"
            )
        if not (isinstance(self.points, int) and self.points >= 2):
            raise ValueError(f"points={self.points!r} must be an integer >= 2")
        if self.alignment not in ALIGNMENTS:
            raise ValueError(
                f"alignment={self.alignment!r}; expected one of {', '.join(ALIGNMENTS)}"
            )
        if self.model not in MODELS:
            raise ValueError(f"model={self.model!r}; expected one of {', '.join(MODELS)}")
        if self.alignment == "self" and abs(math.cos(self.latitude)) < 1e-6:
            raise ValueError("alignment='self' (gyrocompassing) is impossible at the poles")

    @property
    def sources(self) -> tuple[str, ...]:
        """The sources a budget allocates (those alignment does not determine)."""
        return budget_sources(self.alignment)


#: Noise terms a budget can allocate (statistical requirements only; their rows come from
#: the covariance analysis): name -> (triad, SensorSpec field, dimension, covariance group),
#: the noise entries of the aided budget's table.
NOISE_SOURCES = {
    s.key: (s.triad, s.field, s.dimension, s.label)
    for s in map(
        registry.by_key,
        ("arw", "vrw", "gyro_instability", "accel_instability", "gyro_rrw", "accel_rrw"),
    )
}

#: The datasheet unit of every spec a budget prints: the single-channel sources, the IMU
#: sources by their budget names and by their covariance groups' names.
SPEC_UNITS = dict(schuler.DISPLAY_UNITS)
for _s in registry.IMU:
    SPEC_UNITS[_s.key] = SPEC_UNITS[_s.label] = _s.unit


def display_spec(source: str, value: float) -> str:
    """A spec in its datasheet unit (``"0.0042 deg/h"``); ``(SI)`` only for a name no table
    knows."""
    unit = SPEC_UNITS.get(source)
    if unit is None:
        return f"{value:.4g} (SI)"
    return f"{units.to(value, unit):.4g} {unit}"
