r"""Measurement models of the aided INS: each a small frozen dataclass with its noise, its rate
and its availability, and the rows H it measures on the navigation error states.

Errors are computed minus true (as in :mod:`inspro.local_level`); a measurement residual is
what the INS computes minus what the aid reports, z = H x + v. In the psi-angle form the
rows on the full 10-state vector (dr, dv, psi, baro) at a segment with latitude L, NED
velocity v, attitude C (body to NED) and delta theta = D dr = (dr_E, -dr_N, -dr_E tan L) / r:

- GNSS position: z = dr (antenna at the IMU);
- GNSS velocity and zero-velocity update: the true-frame velocity error
  dv_n = dv - delta theta x v = dv + [v x] D dr;
- non-holonomic constraint (no lateral / vertical body velocity): the body-frame velocity
  error C^T dv_n - C^T [v x] phi = C^T dv - C^T [v x] psi (the delta theta terms cancel),
  rows y and z;
- heading (magnetometer, dual antenna): the heading error of :func:`local_level.euler_errors`,
  linear in phi = psi + D dr.

With the vertical channel aided (``vertical="none"``) only the horizontal rows exist, and the
held computer-frame vertical velocity error (dr_N v_N + dr_E v_E) / r enters where dv_D does.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from .._config import DTYPE
from .._linear import skew
from ..local_level import dcm, euler_errors

__all__ = [
    "GNSSPosition",
    "GNSSVelocity",
    "Heading",
    "Measurement",
    "NonHolonomic",
    "ZeroVelocity",
]


def _windows(value, name: str) -> tuple[tuple[float, float], ...]:
    out = []
    for w in value or ():
        try:
            a, b = (float(x) for x in w)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: {w!r} is not a (start [s], end [s]) pair") from None
        if not (math.isfinite(a) and math.isfinite(b) and 0 <= a < b):
            raise ValueError(f"{name}: ({a!r}, {b!r}) s must satisfy 0 <= start < end")
        out.append((a, b))
    return tuple(sorted(out))


@dataclasses.dataclass(frozen=True)
class Measurement:
    """What every aid has (SI).

    Attributes:
        sigma: 1-sigma noise per row [m, m/s or rad]: a scalar or one per row.
        rate: measurements per second [Hz] (at most the IMU step's rate; a measurement is
            taken at the end of every step that reaches the next 1/rate).
        outages: ((start [s], end [s]), ...) when the aid is unavailable: no measurement in
            (start, end], so the error reported at ``end`` is the drift through the outage.
        windows: ((start, end), ...) when it is available; None: always (outside outages).
        name: label of its noise in the error budget.
    """

    sigma: float | tuple = 1.0
    rate: float = 1.0
    outages: tuple = ()
    windows: tuple | None = None
    name: str = ""

    def __post_init__(self):
        sig = np.atleast_1d(np.asarray(self.sigma, dtype=float))
        if not np.all(np.isfinite(sig)) or np.any(sig <= 0):
            raise ValueError(f"{type(self).__name__}.sigma={self.sigma!r} must be positive")
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"{type(self).__name__}.rate={self.rate!r} Hz must be positive")
        object.__setattr__(self, "outages", _windows(self.outages, "outages"))
        if self.windows is not None:
            object.__setattr__(self, "windows", _windows(self.windows, "windows"))
        if not self.name:
            object.__setattr__(self, "name", self.default_name)

    default_name = "measurement"

    def row_count(self, vertical: str) -> int:
        raise NotImplementedError

    def sigmas(self, vertical: str) -> np.ndarray:
        """(rows,) noise sigma of each row."""
        return np.broadcast_to(np.asarray(self.sigma, dtype=float), (self.row_count(vertical),))

    def available(self, t) -> np.ndarray:
        """Boolean mask over times ``t`` [s]: inside a window (if any) and outside outages."""
        t = np.asarray(t, dtype=float)
        ok = np.ones(t.shape, bool)
        if self.windows is not None:
            inside = np.zeros(t.shape, bool)
            for a, b in self.windows:
                inside |= (t >= a) & (t <= b)
            ok &= inside
        for a, b in self.outages:  # (start, end]: the error at the end is before the next fix
            ok &= ~((t > a) & (t <= b))
        return ok

    def rows(self, env: dict, earth, vertical: str):
        """(rows, 10) H on the full navigation state (dr, dv, psi, baro) [JAX]."""
        raise NotImplementedError


def _d_theta(lat, r):
    """D with delta theta = D dr."""
    z = jnp.zeros((), DTYPE)
    return jnp.stack(
        [jnp.stack([z, 1 / r, z]), jnp.stack([-1 / r, z, z]), jnp.stack([z, -jnp.tan(lat) / r, z])]
    )


def _velocity_rows(env, earth, vertical):
    """True-frame velocity error rows dv_n = dv + [v x] D dr on (dr, dv, psi, baro)."""
    r = earth.radius + env["alt"]
    vel = env["vel"]
    h = jnp.zeros((3, 10), DTYPE)
    h = h.at[:, 3:6].set(jnp.eye(3, dtype=DTYPE))
    h = h.at[:, 0:3].set(skew(vel) @ _d_theta(env["lat"], r))
    if vertical == "none":
        h = _hold_vertical(h, vel, r)
    return h


def _hold_vertical(h, vel, r):
    """With the vertical aided, the computer-frame dv_D is (dr_N v_N + dr_E v_E) / r."""
    col = h[:, 5]
    h = h.at[:, 0].add(col * vel[0] / r).at[:, 1].add(col * vel[1] / r)
    return h.at[:, 5].set(0.0)


@dataclasses.dataclass(frozen=True)
class GNSSPosition(Measurement):
    """GNSS position (antenna at the IMU): rows N, E (and D with a vertical channel), sigma
    [m]."""

    default_name = "GNSS position noise"

    def row_count(self, vertical: str) -> int:
        return 2 if vertical == "none" else 3

    def rows(self, env, earth, vertical):
        h = jnp.zeros((3, 10), DTYPE).at[:, 0:3].set(jnp.eye(3, dtype=DTYPE))
        return h[: self.row_count(vertical)]


@dataclasses.dataclass(frozen=True)
class GNSSVelocity(Measurement):
    """GNSS velocity: the true-frame NED velocity error, rows N, E (and D), sigma [m/s]."""

    default_name = "GNSS velocity noise"

    def row_count(self, vertical: str) -> int:
        return 2 if vertical == "none" else 3

    def rows(self, env, earth, vertical):
        return _velocity_rows(env, earth, vertical)[: self.row_count(vertical)]


@dataclasses.dataclass(frozen=True)
class ZeroVelocity(GNSSVelocity):
    """Zero-velocity update while the vehicle (or foot) stands still: the NED velocity error,
    sigma [m/s]; give the stance ``windows``."""

    default_name = "ZUPT noise"


@dataclasses.dataclass(frozen=True)
class NonHolonomic(Measurement):
    """Non-holonomic constraint of a land vehicle: zero lateral and vertical body velocity,
    rows body y, z, sigma [m/s]."""

    default_name = "non-holonomic constraint noise"

    def row_count(self, vertical: str) -> int:
        return 2

    def rows(self, env, earth, vertical):
        c = dcm(env["euler"])
        vel = env["vel"]
        h = jnp.zeros((3, 10), DTYPE)
        h = h.at[:, 3:6].set(c.T)
        h = h.at[:, 6:9].set(-c.T @ skew(vel))
        if vertical == "none":
            h = _hold_vertical(h, vel, earth.radius + env["alt"])
        return h[1:3]


@dataclasses.dataclass(frozen=True)
class Heading(Measurement):
    """Heading (magnetometer, dual-antenna GNSS): the heading error, sigma [rad]."""

    default_name = "heading noise"

    def row_count(self, vertical: str) -> int:
        return 1

    def rows(self, env, earth, vertical):
        r = earth.radius + env["alt"]
        euler = env["euler"]
        row = jax.jacfwd(lambda phi: euler_errors(phi, euler)[2])(jnp.zeros(3, DTYPE))
        h = jnp.zeros((1, 10), DTYPE)
        h = h.at[0, 6:9].set(row)
        return h.at[0, 0:3].set(row @ _d_theta(env["lat"], r))
