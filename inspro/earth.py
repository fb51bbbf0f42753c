"""The Earth model: a sphere (R, g, Omega) or the WGS84 ellipsoid with normal gravity.

The error models of inspro default to a spherical Earth, as the source lecture notes and the
classical error analyses do (Britting 1971, ch. 6; Titterton & Weston 2004, ch. 12): the
flattening changes the Schuler frequency by ~0.3 %, far below the uncertainty of any sensor
specification. The Earth is a parameter of every model, so a result can be reproduced with any
stated (R, g, Omega).

:data:`WGS84_ELLIPSOID` is the ellipsoid (NIMA TR8350.2, 3rd ed., 2000): the meridian and
prime-vertical radii of curvature

    R_N = a (1 - e^2) / (1 - e^2 sin^2 L)^(3/2),   R_E = a / (1 - e^2 sin^2 L)^(1/2),

with e^2 = f (2 - f), and Somigliana's normal gravity with its second-order altitude
correction (TR8350.2 eqs. 4-1 and 4-3),

    gamma(L) = gamma_e (1 + k sin^2 L) / sqrt(1 - e^2 sin^2 L),
    gamma(L, h) = gamma(L) (1 - 2 (1 + f + m - 2 f sin^2 L) h / a + 3 h^2 / a^2),

k = b gamma_p / (a gamma_e) - 1, m = Omega^2 a^2 b / GM. The 3D model, the covariance, the
Monte Carlo and the aided analysis use it when given ``earth=WGS84_ELLIPSOID``: the transport
rate and the positions with R_N and R_E, the gravity at the latitude and altitude, the
gravity gradient with sqrt(R_N R_E). The single-channel model keeps the sphere.
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np

from ._pytree import pytree_dataclass

__all__ = ["EARTHS", "MEAN_SPHERE", "WGS84", "WGS84_ELLIPSOID", "Earth", "earth_named"]

_GAMMA_E = 9.7803253359  #: WGS84 normal gravity at the equator [m/s^2]
_GAMMA_P = 9.8321849378  #: WGS84 normal gravity at the poles [m/s^2]
_GM = 3.986004418e14  #: WGS84 Earth's gravitational constant [m^3/s^2]


def _concrete(value) -> float | None:
    """The float of a concrete scalar, None for a tracer or an array."""
    try:
        return float(np.asarray(value))
    except Exception:
        return None


@pytree_dataclass
class Earth:
    """Earth constants (a JAX pytree: every number may be traced or differentiated).

    Attributes:
        radius: R [m] (the ellipsoid's semi-major axis a).
        gravity: magnitude of gravity at the surface, g [m/s^2] (the ellipsoid: the nominal
            g of the scalings and of g-units; its gravity is :meth:`gravity_at`).
        rate: sidereal rotation rate, Omega [rad/s].
        flattening: f of the ellipsoid (0 for the sphere).
        shape: ``"sphere"`` or ``"ellipsoid"`` (static: a choice of model).

    Examples:
        >>> from inspro import WGS84
        >>> round(WGS84.schuler_period / 60, 2)     # minutes
        84.45
    """

    radius: float = 6378137.0
    gravity: float = 9.80665
    rate: float = 7.292115e-5
    flattening: float = 0.0
    shape: str = dataclasses.field(default="sphere", metadata={"static": True})

    def __post_init__(self):
        if self.shape not in ("sphere", "ellipsoid"):
            raise ValueError(f"Earth shape={self.shape!r}; expected 'sphere' or 'ellipsoid'")
        f = _concrete(self.flattening)
        if f is not None and not (0.0 <= f < 0.1):
            raise ValueError(f"Earth flattening={self.flattening!r}; expected 0 <= f < 0.1")
        if f is not None and self.shape == "sphere" and f != 0.0:
            raise ValueError(
                f"Earth flattening={self.flattening!r} with shape='sphere': a sphere has none "
                "(give shape='ellipsoid')"
            )
        for name in ("radius", "gravity", "rate"):
            value = getattr(self, name)
            v = _concrete(value)
            if v is None:  # traced or array-valued: checked by the caller's own transform
                continue
            if not math.isfinite(v) or v < 0 or (v == 0 and name != "rate"):
                raise ValueError(
                    f"Earth {name}={value!r} must be a finite positive number"
                    f" ({'>= 0' if name == 'rate' else '> 0'}) in SI units"
                )

    def radii(self, lat, alt=0.0):
        """(R_N + h, R_E + h) [m]: the meridian and prime-vertical radii of curvature at
        latitude ``lat`` [rad], plus the altitude ``alt`` [m] (the sphere: R + h twice)."""
        if self.shape == "sphere":
            r = self.radius + alt
            return r, r
        e2 = self.flattening * (2.0 - self.flattening)
        w = 1.0 - e2 * jnp.sin(lat) ** 2
        return self.radius * (1.0 - e2) / w**1.5 + alt, self.radius / jnp.sqrt(w) + alt

    def gradient_radius(self, lat, alt=0.0):
        """The radius of the gravity gradient g / r [m]: R + h (sphere), sqrt(R_N R_E) + h."""
        if self.shape == "sphere":
            return self.radius + alt
        rn, re = self.radii(lat)
        return jnp.sqrt(rn * re) + alt

    def gravity_at(self, lat, alt=0.0):
        """Magnitude of gravity [m/s^2] at latitude ``lat`` [rad] and altitude ``alt`` [m]:
        g (R / (R + h))^2 on the sphere, Somigliana's normal gravity with the second-order
        altitude correction on the ellipsoid (module docstring)."""
        if self.shape == "sphere":
            return self.gravity * (self.radius / (self.radius + alt)) ** 2
        a, f = self.radius, self.flattening
        e2 = f * (2.0 - f)
        b = a * (1.0 - f)
        k = b * _GAMMA_P / (a * _GAMMA_E) - 1.0
        m = self.rate**2 * a**2 * b / _GM
        s2 = jnp.sin(lat) ** 2
        g0 = _GAMMA_E * (1.0 + k * s2) / jnp.sqrt(1.0 - e2 * s2)
        return g0 * (1.0 - 2.0 * (1.0 + f + m - 2.0 * f * s2) * alt / a + 3.0 * alt**2 / a**2)

    def describe(self) -> str:
        """One line: the shape and its constants."""
        if self.shape == "sphere":
            return (
                f"sphere, R = {float(self.radius):.10g} m, g = {float(self.gravity):.8g} m/s^2, "
                f"Omega = {float(self.rate):.7g} rad/s"
            )
        return (
            f"ellipsoid, a = {float(self.radius):.10g} m, 1/f = {1 / float(self.flattening):.12g}, "
            f"normal gravity, Omega = {float(self.rate):.7g} rad/s"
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

#: The WGS84 ellipsoid with normal gravity (a, 1/f = 298.257223563, Omega; TR8350.2).
WGS84_ELLIPSOID = Earth(
    radius=6378137.0,
    gravity=9.80665,
    rate=7.292115e-5,
    flattening=1 / 298.257223563,
    shape="ellipsoid",
)

#: The Earths a file or a flag can name.
EARTHS = {"sphere": WGS84, "wgs84-ellipsoid": WGS84_ELLIPSOID}


def earth_named(name: str, where: str = "earth") -> Earth:
    """:data:`EARTHS` by name (``"sphere"`` or ``"wgs84-ellipsoid"``); else a ValueError."""
    if name not in EARTHS:
        raise ValueError(f"{where} = {name!r}; expected one of {', '.join(EARTHS)}")
    return EARTHS[name]
