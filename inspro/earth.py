"""The Earth model: a sphere of radius R, gravity g and rotation rate Omega.

The error models of inspro use a spherical Earth, as the source lecture notes and the
classical error analyses do (Britting 1971, ch. 6; Titterton & Weston 2004, ch. 12): the
flattening changes the Schuler frequency by ~0.3 %, far below the uncertainty of any sensor
specification. The Earth is a parameter of every model, so a result can be reproduced with any
stated (R, g, Omega).
"""

from __future__ import annotations

import math

import numpy as np

from ._pytree import pytree_dataclass

__all__ = ["MEAN_SPHERE", "WGS84", "Earth"]


@pytree_dataclass
class Earth:
    """Spherical Earth constants (a JAX pytree: every field may be traced or differentiated).

    Attributes:
        radius: R [m].
        gravity: magnitude of gravity at the surface, g [m/s^2].
        rate: sidereal rotation rate, Omega [rad/s].

    Example:
        >>> from inspro import WGS84
        >>> round(WGS84.schuler_period / 60, 2)     # minutes
        84.45
    """

    radius: float = 6378137.0
    gravity: float = 9.80665
    rate: float = 7.292115e-5

    def __post_init__(self):
        for name in ("radius", "gravity", "rate"):
            value = getattr(self, name)
            try:
                v = float(np.asarray(value))
            except Exception:  # traced or array-valued: checked by the caller's own transform
                continue
            if not math.isfinite(v) or v < 0 or (v == 0 and name != "rate"):
                raise ValueError(
                    f"Earth {name}={value!r} must be a finite positive number"
                    f" ({'>= 0' if name == 'rate' else '> 0'}) in SI units"
                )

    @property
    def schuler_frequency(self):
        """w0 = sqrt(g / R) [rad/s], the natural frequency of the Schuler loop."""
        return (self.gravity / self.radius) ** 0.5

    @property
    def schuler_period(self):
        """2 pi / w0 [s] (~84.4 min for the WGS84 equatorial radius)."""
        return 2 * math.pi * (self.radius / self.gravity) ** 0.5

    @property
    def vertical_time_constant(self):
        """sqrt(R / (2 g)) [s] (~570 s): e-folding time of the unaided vertical channel."""
        return (self.radius / (2 * self.gravity)) ** 0.5


#: Default Earth: WGS84 equatorial radius a, standard gravity, WGS84 rotation rate.
WGS84 = Earth(radius=6378137.0, gravity=9.80665, rate=7.292115e-5)

#: Sphere with the IUGG mean Earth radius (6371008.8 m); same g and Omega as WGS84.
MEAN_SPHERE = Earth(radius=6371008.8, gravity=9.80665, rate=7.292115e-5)
