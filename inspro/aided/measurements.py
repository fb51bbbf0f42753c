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
  linear in phi = psi + D dr;
- odometer: the forward body speed error minus its scale factor times the speed;
- barometric altitude: -dr_D minus the barometer's bias.

Aids may bring error states of their own (:class:`AidState`: an odometer's scale factor, a
barometer's bias, a GNSS lever arm's error) that the truth and the filter both carry.

With the vertical channel aided (``vertical="none"``) only the horizontal rows exist, and the
held computer-frame vertical velocity error (dr_N v_N + dr_E v_E) / r enters where dv_D does.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._assembly import (
    ATTITUDE,
    N_FULL,
    POSITION,
    POSITION_D,
    POSITION_E,
    POSITION_N,
    VELOCITY,
    VELOCITY_D,
)
from .._config import DTYPE
from .._linear import skew
from ..local_level import dcm, euler_errors
from ..local_level.dynamics import rates

__all__ = [
    "AidState",
    "BaroAltitude",
    "GNSSPosition",
    "GNSSVelocity",
    "Heading",
    "Measurement",
    "NonHolonomic",
    "Odometer",
    "ZeroVelocity",
    "file_types",
]


class AidState(NamedTuple):
    """An error state an aid brings (truth and filter carry it): an odometer's scale factor,
    a barometer's bias, a lever arm's error.

    Attributes:
        label: its source group in the budget.
        sigma: initial 1-sigma [SI].
        tau: correlation time [s] (inf: a random constant).
        scale: scaling to radian-like coordinates (1 / R for a length, 1 for a
            dimensionless factor).
    """

    label: str
    sigma: float
    tau: float
    scale: float


def _windows(value, name: str, *, disjoint: bool = False) -> tuple[tuple[float, float], ...]:
    """Sorted (start, end) pairs [s]; ``disjoint``: none may overlap or touch."""
    out = []
    for w in value or ():
        try:
            a, b = (float(x) for x in w)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: {w!r} is not a (start [s], end [s]) pair") from None
        if not (math.isfinite(a) and math.isfinite(b) and 0 <= a < b):
            raise ValueError(f"{name}: ({a!r}, {b!r}) s must satisfy 0 <= start < end")
        out.append((a, b))
    out.sort()
    for (a0, b0), (a1, b1) in itertools.pairwise(out if disjoint else ()):
        if a1 <= b0:  # (start, end]: touching outages are one outage (one drift row)
            raise ValueError(
                f"{name}: ({a0:g}, {b0:g}) s and ({a1:g}, {b1:g}) s overlap or touch: give one "
                f"interval ({a0:g}, {max(b0, b1):g}) s"
            )
    return tuple(out)


#: The mission-file aids by their ``type``, as the classes are defined.
_FILE_TYPES: dict[str, type[Measurement]] = {}


def file_types() -> Mapping[str, type[Measurement]]:
    """``{type: class}`` of every aid a mission file can name (``"gnss-position"``, ...): a
    read-only view, live (a measurement model defined later is in it)."""
    return MappingProxyType(_FILE_TYPES)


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
        try:
            sig = np.atleast_1d(np.asarray(self.sigma, dtype=float))
        except (TypeError, ValueError):
            sig = np.array([math.nan])  # e.g. a string with a unit: SI numbers here
        if not np.all(np.isfinite(sig)) or np.any(sig <= 0):
            raise ValueError(
                f"{type(self).__name__}.sigma={self.sigma!r} must be positive numbers (SI: m, "
                "m/s or rad)"
            )
        if not (isinstance(self.rate, int | float) and math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(
                f"{type(self).__name__}.rate={self.rate!r} must be a positive number [Hz]"
            )
        object.__setattr__(self, "outages", _windows(self.outages, "outages", disjoint=True))
        if self.windows is not None:
            object.__setattr__(self, "windows", _windows(self.windows, "windows"))
        if not self.name:
            object.__setattr__(self, "name", self.default_name)

    default_name = "measurement"
    #: How a mission file's ``[[aid]]`` table gives it: its ``type`` ("": not in files), the
    #: dimension of its ``sigma`` and its own fields with their dimensions. A subclass that
    #: names a ``file_type`` is a mission-file aid (:func:`file_types`).
    file_type = ""
    sigma_dimension = "length"
    file_fields: tuple[tuple[str, str], ...] = ()

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if cls.__dict__.get("file_type"):
            _FILE_TYPES[cls.file_type] = cls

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

    def aid_states(self, earth) -> tuple[AidState, ...]:
        """The error states this aid brings (none by default)."""
        return ()

    def state_rows(self, env: dict, earth, vertical: str):
        """(rows, k) H on the aid's own states [JAX], whether or not they are uncertain (the
        analysis keeps the columns of the states :meth:`aid_states` gives)."""
        return jnp.zeros((self.row_count(vertical), 0), DTYPE)

    def geometry(self) -> tuple:
        """What, besides the class, the rows depend on (hashable: part of a compiled run's
        key, so noise values can change without a recompilation)."""
        return ()


def _d_theta(env, earth):
    """D with delta theta = D dr (the radii of curvature at the segment's latitude)."""
    lat = env["lat"]
    rn, re = earth.radii(lat, env["alt"])
    z = jnp.zeros((), DTYPE)
    return jnp.stack(
        [
            jnp.stack([z, 1 / re, z]),
            jnp.stack([-1 / rn, z, z]),
            jnp.stack([z, -jnp.tan(lat) / re, z]),
        ]
    )


def _velocity_rows(env, earth, vertical):
    """True-frame velocity error rows dv_n = dv + [v x] D dr on (dr, dv, psi, baro)."""
    vel = env["vel"]
    h = jnp.zeros((3, N_FULL), DTYPE)
    h = h.at[:, VELOCITY].set(jnp.eye(3, dtype=DTYPE))
    h = h.at[:, POSITION].set(skew(vel) @ _d_theta(env, earth))
    if vertical == "none":
        h = _hold_vertical(h, vel, earth.radii(env["lat"], env["alt"]))
    return h


def _hold_vertical(h, vel, radii):
    """With the vertical aided, the computer-frame dv_D is dr_N v_N / R_N + dr_E v_E / R_E."""
    rn, re = radii
    col = h[:, VELOCITY_D]
    h = h.at[:, POSITION_N].add(col * vel[0] / rn).at[:, POSITION_E].add(col * vel[1] / re)
    return h.at[:, VELOCITY_D].set(0.0)


def _checked_lever_arm(m) -> None:
    """Validate and normalise ``m.lever_arm`` (3 lengths [m]) and ``m.lever_arm_sigma``."""
    name = type(m).__name__
    arm = np.asarray(m.lever_arm, dtype=float)
    if arm.shape != (3,) or not np.all(np.isfinite(arm)):
        raise ValueError(f"{name}.lever_arm={m.lever_arm!r} must be 3 finite lengths [m]")
    object.__setattr__(m, "lever_arm", tuple(float(x) for x in arm))
    sig = np.broadcast_to(np.asarray(m.lever_arm_sigma, dtype=float), (3,))
    if not np.all(np.isfinite(sig)) or np.any(sig < 0):
        raise ValueError(f"{name}.lever_arm_sigma={m.lever_arm_sigma!r} must be >= 0 [m]")


def _lever_states(m, label: str, earth) -> tuple[AidState, ...]:
    """The three random-constant lever-arm errors of ``m`` (none when its sigma is zero)."""
    sig = np.broadcast_to(np.asarray(m.lever_arm_sigma, dtype=float), (3,))
    if not np.any(sig > 0):
        return ()
    return tuple(AidState(label, float(x), math.inf, 1 / float(earth.radius)) for x in sig)


def _earth_relative_rate(env, earth):
    """omega_eb^b [rad/s]: the body's rate relative to the Earth, in body axes (the body
    rate ``env["rate"]`` less the Earth rate), what turns a lever arm."""
    _r, _g, omega, _rho = rates(env["lat"], env["alt"], env["vel"], earth)
    return env["rate"] - dcm(env["euler"]).T @ omega


@dataclasses.dataclass(frozen=True)
class GNSSPosition(Measurement):
    """GNSS position of the antenna: rows N, E (and D with a vertical channel), sigma [m].

    The antenna sits at ``lever_arm`` (body x, y, z [m]) from the IMU; the INS's value of it
    is wrong by ``lever_arm_sigma`` [m] per axis (random constants, the budget's "GNSS lever
    arm"). The antenna's position error is dr + [(C l) x] phi + C dl (the attitude error
    swings the lever arm)."""

    lever_arm: tuple = (0.0, 0.0, 0.0)
    lever_arm_sigma: float | tuple = 0.0
    default_name = "GNSS position noise"
    file_type = "gnss-position"
    sigma_dimension = "length"
    file_fields = (("lever_arm", "length"), ("lever_arm_sigma", "length"))

    def __post_init__(self):
        _checked_lever_arm(self)
        super().__post_init__()

    def row_count(self, vertical: str) -> int:
        return 2 if vertical == "none" else 3

    def geometry(self) -> tuple:
        return (("lever_arm", self.lever_arm),)

    def rows(self, env, earth, vertical):
        arm_n = dcm(env["euler"]) @ jnp.asarray(self.lever_arm, DTYPE)
        swing = skew(arm_n)
        h = jnp.zeros((3, N_FULL), DTYPE)
        h = h.at[:, POSITION].set(jnp.eye(3, dtype=DTYPE) + swing @ _d_theta(env, earth))
        h = h.at[:, ATTITUDE].set(swing)  # phi = psi + D dr
        return h[: self.row_count(vertical)]

    def aid_states(self, earth) -> tuple[AidState, ...]:
        return _lever_states(self, "GNSS lever arm", earth)

    def state_rows(self, env, earth, vertical):
        return dcm(env["euler"])[: self.row_count(vertical)]


@dataclasses.dataclass(frozen=True)
class GNSSVelocity(Measurement):
    """GNSS velocity of the antenna: the true-frame NED velocity error, rows N, E (and D),
    sigma [m/s].

    The antenna at ``lever_arm`` (body x, y, z [m]) from the IMU moves at v + C (w x l), w
    the body's rate relative to the Earth (body axes): the attitude error swings that term,
    [(C (w x l)) x] phi, and the INS's error dl in the lever arm (1-sigma
    ``lever_arm_sigma`` [m] per axis, random constants, the budget's "GNSS velocity lever
    arm") shows as C (w x dl): nothing on a straight drive, the turn rate times dl in a turn.
    One antenna seen by both GNSS aids: give the lever arm to both and its uncertainty to
    the position aid (each aid carries its own error states; w x dl is small beside dl)."""

    lever_arm: tuple = (0.0, 0.0, 0.0)
    lever_arm_sigma: float | tuple = 0.0
    default_name = "GNSS velocity noise"
    file_type = "gnss-velocity"
    sigma_dimension = "velocity"
    file_fields = (("lever_arm", "length"), ("lever_arm_sigma", "length"))

    def __post_init__(self):
        _checked_lever_arm(self)
        super().__post_init__()

    def row_count(self, vertical: str) -> int:
        return 2 if vertical == "none" else 3

    def geometry(self) -> tuple:
        return (("lever_arm", self.lever_arm),)

    def rows(self, env, earth, vertical):
        h = _velocity_rows(env, earth, vertical)
        if any(self.lever_arm):
            arm = jnp.asarray(self.lever_arm, DTYPE)
            swing = skew(dcm(env["euler"]) @ jnp.cross(_earth_relative_rate(env, earth), arm))
            h = h.at[:, ATTITUDE].add(swing).at[:, POSITION].add(swing @ _d_theta(env, earth))
        return h[: self.row_count(vertical)]

    def aid_states(self, earth) -> tuple[AidState, ...]:
        return _lever_states(self, "GNSS velocity lever arm", earth)

    def state_rows(self, env, earth, vertical):
        w = _earth_relative_rate(env, earth)
        return (dcm(env["euler"]) @ skew(w))[: self.row_count(vertical)]


@dataclasses.dataclass(frozen=True)
class ZeroVelocity(Measurement):
    """Zero-velocity update while the vehicle (or foot) stands still: the NED velocity error,
    sigma [m/s]; give the stance ``windows``."""

    default_name = "ZUPT noise"
    file_type = "zupt"
    sigma_dimension = "velocity"

    def row_count(self, vertical: str) -> int:
        return 2 if vertical == "none" else 3

    def rows(self, env, earth, vertical):
        return _velocity_rows(env, earth, vertical)[: self.row_count(vertical)]


@dataclasses.dataclass(frozen=True)
class NonHolonomic(Measurement):
    """Non-holonomic constraint of a land vehicle: zero lateral and vertical velocity of the
    vehicle, rows y, z, sigma [m/s].

    The IMU sits in the vehicle rotated by a small mounting misalignment mu (IMU to vehicle
    axes) known to ``mounting_sigma`` [rad] per axis (random constants, the budget's
    "vehicle mounting misalignment"): the vehicle's velocity is v_b + [v_b x] mu in IMU
    axes, so the constraint the INS applies along its own y, z axes is off by that much (a
    yaw mounting error makes a straight drive crab by v mu_z)."""

    mounting_sigma: float | tuple = 0.0
    default_name = "non-holonomic constraint noise"
    file_type = "nhc"
    sigma_dimension = "velocity"
    file_fields = (("mounting_sigma", "angle"),)

    def __post_init__(self):
        sig = np.broadcast_to(np.asarray(self.mounting_sigma, dtype=float), (3,))
        if not np.all(np.isfinite(sig)) or np.any(sig < 0):
            raise ValueError(
                f"NonHolonomic.mounting_sigma={self.mounting_sigma!r} must be >= 0 [rad]"
            )
        super().__post_init__()

    def row_count(self, vertical: str) -> int:
        return 2

    def aid_states(self, earth) -> tuple[AidState, ...]:
        sig = np.broadcast_to(np.asarray(self.mounting_sigma, dtype=float), (3,))
        if not np.any(sig > 0):
            return ()
        return tuple(
            AidState("vehicle mounting misalignment", float(x), math.inf, 1.0) for x in sig
        )

    def state_rows(self, env, earth, vertical):
        v_b = dcm(env["euler"]).T @ env["vel"]
        return -skew(v_b)[1:3]  # residual: -(v_b x mu) on rows y, z

    def full_rows(self, env, earth, vertical):
        """(3, 10) the body-frame velocity error C^T dv - C^T [v x] psi, rows x, y, z."""
        c = dcm(env["euler"])
        vel = env["vel"]
        h = jnp.zeros((3, N_FULL), DTYPE)
        h = h.at[:, VELOCITY].set(c.T)
        h = h.at[:, ATTITUDE].set(-c.T @ skew(vel))
        if vertical == "none":
            h = _hold_vertical(h, vel, earth.radii(env["lat"], env["alt"]))
        return h

    def rows(self, env, earth, vertical):
        return self.full_rows(env, earth, vertical)[1:3]


@dataclasses.dataclass(frozen=True)
class Heading(Measurement):
    """Heading (magnetometer, dual-antenna GNSS): the heading error, sigma [rad]."""

    default_name = "heading noise"
    file_type = "heading"
    sigma_dimension = "angle"

    def row_count(self, vertical: str) -> int:
        return 1

    def rows(self, env, earth, vertical):
        euler = env["euler"]
        row = jax.jacfwd(lambda phi: euler_errors(phi, euler)[2])(jnp.zeros(3, DTYPE))
        h = jnp.zeros((1, N_FULL), DTYPE)
        h = h.at[0, ATTITUDE].set(row)
        return h.at[0, POSITION].set(row @ _d_theta(env, earth))


@dataclasses.dataclass(frozen=True)
class Odometer(Measurement):
    """Wheel odometer: the forward body speed, sigma [m/s], with a scale-factor error of
    1-sigma ``scale_factor`` (dimensionless; a random constant both truth and filter carry).
    Residual: the INS's forward speed minus the odometer's, d v_bx - k v_fwd.

    The wheel sits at ``lever_arm`` (body x, y, z [m]) from the IMU: its body velocity is
    C^T v + w x l (w the body's rate relative to the Earth), which the INS predicts with its
    own lever arm, wrong by dl (1-sigma ``lever_arm_sigma`` [m] per axis, random constants,
    the budget's "odometer lever arm"): the residual gains (w x dl)_x, e.g. -r dl_y at a
    yaw rate r. The attitude error does not enter w x l (body axes)."""

    scale_factor: float = 0.0
    lever_arm: tuple = (0.0, 0.0, 0.0)
    lever_arm_sigma: float | tuple = 0.0
    default_name = "odometer noise"
    file_type = "odometer"
    sigma_dimension = "velocity"
    file_fields = (
        ("scale_factor", "dimensionless"),
        ("lever_arm", "length"),
        ("lever_arm_sigma", "length"),
    )

    def __post_init__(self):
        if not (math.isfinite(self.scale_factor) and self.scale_factor >= 0):
            raise ValueError(f"Odometer.scale_factor={self.scale_factor!r} must be >= 0")
        _checked_lever_arm(self)
        super().__post_init__()

    def row_count(self, vertical: str) -> int:
        return 1

    def geometry(self) -> tuple:
        # which error states it carries shapes its rows; their sizes do not (unit stand-ins)
        lever = float(np.any(np.asarray(self.lever_arm_sigma, dtype=float) > 0))
        return (("scale_factor", float(self.scale_factor > 0)), ("lever_arm_sigma", lever))

    def rows(self, env, earth, vertical):
        return NonHolonomic().full_rows(env, earth, vertical)[0:1]

    def aid_states(self, earth) -> tuple[AidState, ...]:
        scale = (
            (AidState("odometer scale factor", float(self.scale_factor), math.inf, 1.0),)
            if self.scale_factor > 0
            else ()
        )
        return scale + _lever_states(self, "odometer lever arm", earth)

    def state_rows(self, env, earth, vertical):
        cols = []
        if self.scale_factor > 0:
            forward = (dcm(env["euler"]).T @ env["vel"])[0]
            cols.append(jnp.reshape(-forward, (1, 1)))
        if np.any(np.asarray(self.lever_arm_sigma, dtype=float) > 0):
            cols.append(skew(_earth_relative_rate(env, earth))[0:1])
        return jnp.concatenate(cols, axis=1)


@dataclasses.dataclass(frozen=True)
class BaroAltitude(Measurement):
    """Barometric altitude, sigma [m], with a bias of 1-sigma ``bias`` [m] (a Gauss-Markov
    state of correlation time ``bias_time`` [s]; inf: a random constant). Needs the free
    vertical channel (``vertical="free"``). Residual: the INS's altitude minus the
    barometer's, -dr_D - b."""

    bias: float = 0.0
    bias_time: float = math.inf
    default_name = "baro noise"
    file_type = "baro"
    sigma_dimension = "length"
    file_fields = (("bias", "length"), ("bias_time", "time"))

    def __post_init__(self):
        if not (math.isfinite(self.bias) and self.bias >= 0):
            raise ValueError(f"BaroAltitude.bias={self.bias!r} m must be >= 0")
        if not self.bias_time > 0:
            raise ValueError(f"BaroAltitude.bias_time={self.bias_time!r} s must be positive")
        super().__post_init__()

    def row_count(self, vertical: str) -> int:
        if vertical == "none":
            raise ValueError(
                "BaroAltitude needs vertical='free' (with 'none' the altitude is held)"
            )
        return 1

    def rows(self, env, earth, vertical):
        return jnp.zeros((1, N_FULL), DTYPE).at[0, POSITION_D].set(-1.0)

    def aid_states(self, earth) -> tuple[AidState, ...]:
        if self.bias <= 0:
            return ()
        return (
            AidState("baro bias", float(self.bias), float(self.bias_time), 1 / float(earth.radius)),
        )

    def state_rows(self, env, earth, vertical):
        return jnp.full((1, 1), -1.0, DTYPE)
