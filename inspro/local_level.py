r"""Full 3D error model of a local-level (NED) INS, psi-angle form.

Formulation: the psi-angle ("perturbation in the computer frame") error equations of
Benson (1975) as restated by Titterton & Weston (2004, sec. 12.3) and Britting (1971, ch. 6).
Errors are computed minus true; sensor errors measured minus true, given in the **body**
frame and mapped into the navigation frame by the body attitude C_b^n::

    dr'  = -rho x dr + dv
    dv'  = -(2 Omega + rho) x dv + f x psi + C_b^n nabla + dg(dr)
    psi' = -(Omega + rho) x psi - C_b^n eps

with dr, dv the position and velocity errors [m, m/s] in NED, psi the attitude error of the
computed frame [rad], Omega = Omega (cos L, 0, -sin L) Earth rate in NED, rho = (v_E / r,
-v_N / r, -v_E tan L / r) transport rate, f the specific force in NED (stationary:
(0, 0, -g)), r = R + h and the gravity error dg = (g/r) (-dr_N, -dr_E, 2 dr_D) (the
horizontal Schuler feedback and the unstable vertical feedback).

Conversions to what a user reads (position error is the same in both forms):

- delta theta = (dr_E / r, -dr_N / r, -dr_E tan L / r), the angle between the true and the
  computer navigation frames;
- phi = psi + delta theta: the attitude error in the true NED frame, C~_b^n = (I - [phi x]) C_b^n
  (tilts about north and east, and the heading error about down; :func:`euler_errors` turns
  it into roll / pitch / heading errors);
- true-frame velocity error dv_n = dv - delta theta x v (zero difference when stationary).

The single-channel model of :mod:`inspro.schuler` is the north channel of this one without
the Earth-rate cross-coupling: psi = phi_E, eps_a = nabla_N, eps_g = -eps_E, psi_z = phi_D,
eps_gz = -eps_D (tested).

Vertical channel: ``"none"`` drops dr_D and dv_D (7 states; a height aid holds the
true-frame vertical position and velocity errors at zero, which on a moving vehicle leaves
a computer-frame dv_D = (dr_N v_N + dr_E v_E) / r coupling back into the horizontal
channels, kept); ``"free"`` keeps the unstable pair +-sqrt(2 g / R); ``"baro"`` closes a third-order
baro-inertial loop on the altitude difference e = dr_D + b (b the barometer's altitude error,
up-positive, an input)::

    dr_D' = ... - k1 e,    dv_D' = ... - k2 e - a,    a' = k3 e

whose characteristic polynomial s^3 + k1 s^2 + (k2 - 2 g / r) s + k3 is placed at (s + 1/tau)^3:
k1 = 3 / tau, k2 = 3 / tau^2 + 2 g / r, k3 = 1 / tau^3 (Widnall & Sinha 1980 discuss the loop).

Trajectories: stationary (a latitude), or a :class:`Trajectory` (samples of time, latitude,
longitude, altitude, NED velocity and roll / pitch / heading). Over each output interval the
system matrix is evaluated at the interval's midpoint and held constant; the transition over
the interval is then exact (matrix exponential), so the only approximation is that of a
piecewise-constant trajectory, second order in the step. A trajectory whose matrices do not
change (stationary, or constant velocity due east or west at constant altitude) is exact for
any step.

References: J. W. Benson, "A comparison of two approaches to pure-inertial and
Doppler-inertial error analysis", IEEE Trans. AES-11(4), 1975; K. R. Britting, *Inertial
Navigation Systems Analysis*, Wiley 1971; D. H. Titterton and J. L. Weston, *Strapdown
Inertial Navigation Technology*, 2nd ed., IET 2004; W. S. Widnall and P. K. Sinha,
"Optimizing the gains of the baro-inertial vertical channel", J. Guidance Control 3(2), 1980.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from . import _checks, _propagation, schuler
from ._config import DTYPE, ensure_x64
from ._pytree import pytree_dataclass
from .earth import WGS84, Earth

__all__ = [
    "SOURCES",
    "VERTICAL",
    "DriftTable",
    "INSErrors",
    "ModelComparison",
    "Modes",
    "NavErrors",
    "Trajectory",
    "align",
    "compare_models",
    "dcm",
    "drift_table",
    "euler_errors",
    "growth",
    "heading_sensitivity",
    "latitude_sensitivity",
    "modes",
    "propagate",
    "sensitivity",
    "to_ins_errors",
]

VERTICAL = ("none", "free", "baro")
_STATES = {"none": (0, 1, 3, 4, 6, 7, 8), "free": tuple(range(9)), "baro": tuple(range(10))}
#: Names of the 3D sources (fields of :class:`INSErrors`).
SOURCES = ("gyro_bias", "accel_bias", "attitude0", "velocity0", "position0", "baro_bias")


def _zeros3():
    return np.zeros(3)


@pytree_dataclass
class INSErrors:
    """Error sources of a 3D INS, SI units (a JAX pytree; leading axes broadcast to a batch).

    Attributes:
        gyro_bias: (..., 3) gyro errors in the body frame, measured - true [rad/s].
        accel_bias: (..., 3) accelerometer errors in the body frame, measured - true [m/s^2].
        attitude0: (..., 3) initial attitude error phi in NED [rad] (tilts about north and
            east, heading error about down).
        velocity0: (..., 3) initial NED velocity error [m/s].
        position0: (..., 3) initial NED position error [m].
        baro_bias: (...) barometric altitude error, up-positive [m] (``vertical="baro"``).
    """

    gyro_bias: Any = dataclasses.field(default_factory=_zeros3)
    accel_bias: Any = dataclasses.field(default_factory=_zeros3)
    attitude0: Any = dataclasses.field(default_factory=_zeros3)
    velocity0: Any = dataclasses.field(default_factory=_zeros3)
    position0: Any = dataclasses.field(default_factory=_zeros3)
    baro_bias: Any = 0.0


@pytree_dataclass
class NavErrors:
    """3D navigation errors on a time grid (JAX pytree). Shapes: ``batch + (T, 3)``.

    Attributes:
        position: NED position error [m].
        velocity: true-frame NED velocity error [m/s].
        attitude: true-frame attitude error phi [rad] (about N, E, D).
        psi: the psi-angle attitude error of the computer frame [rad].
        horizontal: ``batch + (T,)`` horizontal radial error sqrt(dr_N^2 + dr_E^2) [m].
    """

    position: Any
    velocity: Any
    attitude: Any
    psi: Any
    horizontal: Any


def dcm(euler):
    """Body-to-NED direction cosine matrix from (roll, pitch, heading) [rad] (ZYX order)."""
    r, p, y = euler[..., 0], euler[..., 1], euler[..., 2]
    cr, sr, cp, sp, cy, sy = jnp.cos(r), jnp.sin(r), jnp.cos(p), jnp.sin(p), jnp.cos(y), jnp.sin(y)
    return jnp.stack(
        [
            jnp.stack([cp * cy, -cr * sy + sr * sp * cy, sr * sy + cr * sp * cy], -1),
            jnp.stack([cp * sy, cr * cy + sr * sp * sy, -sr * cy + cr * sp * sy], -1),
            jnp.stack([-sp, sr * cp, cr * cp], -1),
        ],
        -2,
    )


def euler_errors(phi, euler):
    """Roll / pitch / heading errors [rad] (computed - true) from the NED attitude error phi.

    With C~ = (I - [phi x]) C(e) = C(e + de), each partial derivative dC/de_i C^T is a skew
    matrix [a_i x]; then -phi = sum_i a_i de_i. The a_i come from autodiff of :func:`dcm`.
    For a level vehicle: d roll = -(phi_N cos h + phi_E sin h), d heading = -phi_D.
    """
    euler = jnp.asarray(euler, DTYPE)
    c = dcm(euler)
    jac = jax.jacfwd(dcm)(euler)  # (3, 3, 3): dC/de_i in the last axis
    axes = []
    for i in range(3):
        s = jac[..., i] @ c.T
        axes.append(jnp.stack([s[2, 1], s[0, 2], s[1, 0]]))
    a = jnp.stack(axes, axis=1)  # columns a_i
    return jnp.linalg.solve(
        a, -jnp.moveaxis(jnp.asarray(phi, DTYPE), -1, 0).reshape(3, -1)
    ).T.reshape(jnp.shape(phi))


def _skew(w):
    z = jnp.zeros_like(w[..., 0])
    return jnp.stack(
        [
            jnp.stack([z, -w[..., 2], w[..., 1]], -1),
            jnp.stack([w[..., 2], z, -w[..., 0]], -1),
            jnp.stack([-w[..., 1], w[..., 0], z], -1),
        ],
        -2,
    )


def baro_gains(time_constant: float, earth: Earth = WGS84, altitude: float = 0.0):
    """(k1 [1/s], k2 [1/s^2], k3 [1/s^3]) placing the baro loop's three poles at -1/tau."""
    r = earth.radius + altitude
    g = earth.gravity * (earth.radius / r) ** 2
    tau = time_constant
    return 3.0 / tau, 3.0 / tau**2 + 2.0 * g / r, 1.0 / tau**3


def _rates(lat, alt, vel, earth):
    r = earth.radius + alt
    g = earth.gravity * (earth.radius / r) ** 2
    omega = earth.rate * jnp.stack([jnp.cos(lat), jnp.zeros_like(lat), -jnp.sin(lat)], -1)
    rho = jnp.stack([vel[..., 1] / r, -vel[..., 0] / r, -vel[..., 1] * jnp.tan(lat) / r], -1)
    return r, g, omega, rho


def _system(lat, alt, vel, force, euler, earth: Earth, vertical: str, tau):
    """SI (F, G) of one piecewise-constant segment, full 10-state form before selection."""
    r, g, omega, rho = _rates(lat, alt, vel, earth)
    c = dcm(euler)
    eye = jnp.eye(3, dtype=DTYPE)
    f = jnp.zeros((10, 10), DTYPE)
    f = f.at[0:3, 0:3].set(-_skew(rho))
    f = f.at[0:3, 3:6].set(eye)
    f = f.at[3:6, 3:6].set(-_skew(2.0 * omega + rho))
    f = f.at[3:6, 6:9].set(_skew(force))
    f = f.at[3:6, 0:3].set(jnp.diag(jnp.stack([-g / r, -g / r, 2.0 * g / r])))
    f = f.at[6:9, 6:9].set(-_skew(omega + rho))
    gm = jnp.zeros((10, 7), DTYPE)
    gm = gm.at[6:9, 0:3].set(-c)
    gm = gm.at[3:6, 3:6].set(c)
    if vertical == "baro":
        k1, k2, k3 = 3.0 / tau, 3.0 / tau**2 + 2.0 * g / r, 1.0 / tau**3
        f = f.at[2, 2].add(-k1)
        f = f.at[5, 2].add(-k2)
        f = f.at[5, 9].set(-1.0)
        f = f.at[9, 2].set(k3)
        gm = gm.at[2, 6].set(-k1)  # e = dr_D + b: the baro error enters like dr_D
        gm = gm.at[5, 6].set(-k2)
        gm = gm.at[9, 6].set(k3)
    if vertical == "none":
        # An altitude aid holds the *true-frame* vertical errors at zero. In the psi form the
        # computer-frame vertical velocity error is then not zero but (delta theta x v)_D =
        # (dr_N v_N + dr_E v_E) / r, and it feeds the horizontal channels through the
        # Coriolis / transport terms -(2 Omega + rho) x dv. (Zero when stationary.)
        w = 2.0 * omega + rho
        f = f.at[3, 0:2].add(-w[1] * vel[0:2] / r)
        f = f.at[4, 0:2].add(w[0] * vel[0:2] / r)
    idx = jnp.array(_STATES[vertical])
    return f[jnp.ix_(idx, idx)], gm[idx, :]


def _scales(earth: Earth, vertical: str):
    """Diagonal scaling of the augmented state (positions / R, velocities / (R w0), ...)."""
    r, w, g = earth.radius, earth.schuler_frequency, earth.gravity
    full = [1 / r] * 3 + [1 / (r * w)] * 3 + [1.0] * 3 + [1 / g]
    states = [full[i] for i in _STATES[vertical]]
    inputs = [1 / w] * 3 + [1 / g] * 3 + [1 / r]
    return jnp.stack([jnp.asarray(s, DTYPE) for s in states + inputs])


def _augmented(env, earth, vertical, tau):
    """Scaled augmented matrices for every segment of ``env`` (leading axis S)."""

    def one(lat, alt, vel, force, euler):
        f, gm = _system(lat, alt, vel, force, euler, earth, vertical, tau)
        n = f.shape[0]
        m = jnp.zeros((n + 7, n + 7), DTYPE)
        m = m.at[:n, :n].set(f).at[:n, n:].set(gm)
        d = _scales(earth, vertical)
        return d[:, None] * m / d[None, :]

    return jax.vmap(one)(env["lat"], env["alt"], env["vel"], env["force"], env["euler"])


def _delta_theta(dr, lat, r):
    return jnp.stack([dr[..., 1] / r, -dr[..., 0] / r, -dr[..., 1] * jnp.tan(lat) / r], -1)


# --- trajectories ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """A vehicle trajectory given by samples (SI; angles in radians).

    Attributes:
        time: (K,) increasing sample times [s], starting at 0.
        latitude, longitude, altitude: (K,) [rad, rad, m].
        velocity: (K, 3) NED velocity [m/s].
        attitude: (K, 3) roll, pitch, heading [rad].

    Between samples every quantity is interpolated linearly (heading unwrapped). The
    specific force is derived from the velocity: f = dv/dt + (2 Omega + rho) x v - g.
    """

    time: np.ndarray
    latitude: np.ndarray
    longitude: np.ndarray
    altitude: np.ndarray
    velocity: np.ndarray
    attitude: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.time, dtype=float)
        k = t.shape[0] if t.ndim == 1 else -1
        if t.ndim != 1 or k < 2:
            raise ValueError(
                f"trajectory time must be a 1-d array of >= 2 samples, got shape {t.shape}"
            )
        for name, shape in (
            ("latitude", (k,)),
            ("longitude", (k,)),
            ("altitude", (k,)),
            ("velocity", (k, 3)),
            ("attitude", (k, 3)),
        ):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != shape:
                raise ValueError(f"trajectory {name} must have shape {shape}, got {a.shape}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"trajectory {name} contains NaN or inf")
            object.__setattr__(self, name, a)
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0) or t[0] != 0:
            raise ValueError("trajectory time must be finite, strictly increasing and start at 0 s")
        if np.any(np.abs(self.latitude) >= math.pi / 2):
            raise ValueError("trajectory latitude must stay strictly inside (-90, 90) deg")
        object.__setattr__(self, "time", t)
        att = self.attitude.copy()
        att[:, 2] = np.unwrap(att[:, 2])
        object.__setattr__(self, "attitude", att)

    @property
    def duration(self) -> float:
        return float(self.time[-1])

    @property
    def constant(self) -> bool:
        """True when the error dynamics do not change along it (latitude, altitude,
        velocity and attitude constant): then any step is exact."""
        return all(
            np.ptp(a, axis=0).max() == 0
            for a in (self.latitude, self.altitude, self.velocity, self.attitude)
        )

    def sample(self, t, earth: Earth = WGS84) -> dict:
        """Interpolated latitude, altitude, velocity, attitude and specific force at ``t``."""
        t = np.asarray(t, dtype=float)
        if np.any(t > self.time[-1] * (1 + 1e-12)):
            raise ValueError(
                f"times up to {float(t.max())!r} s go beyond the trajectory's end "
                f"({self.duration!r} s)"
            )
        lat = np.interp(t, self.time, self.latitude)
        alt = np.interp(t, self.time, self.altitude)
        vel = np.stack([np.interp(t, self.time, self.velocity[:, i]) for i in range(3)], -1)
        euler = np.stack([np.interp(t, self.time, self.attitude[:, i]) for i in range(3)], -1)
        acc_s = np.gradient(self.velocity, self.time, axis=0)
        acc = np.stack([np.interp(t, self.time, acc_s[:, i]) for i in range(3)], -1)
        r = earth.radius + alt
        g = earth.gravity * (earth.radius / r) ** 2
        omega = earth.rate * np.stack([np.cos(lat), 0 * lat, -np.sin(lat)], -1)
        rho = np.stack([vel[..., 1] / r, -vel[..., 0] / r, -vel[..., 1] * np.tan(lat) / r], -1)
        force = acc + np.cross(2 * omega + rho, vel) - np.stack([0 * g, 0 * g, g], -1)
        return {"lat": lat, "alt": alt, "vel": vel, "force": force, "euler": euler}

    @classmethod
    def constant_velocity(
        cls,
        latitude: float,
        *,
        speed: float,
        track: float = math.pi / 2,
        duration: float,
        altitude: float = 0.0,
        longitude: float = 0.0,
        samples: int = 2001,
        earth: Earth = WGS84,
    ) -> Trajectory:
        """Straight flight at constant NED velocity (speed [m/s], track [rad] from north),
        level, heading = track. Due east (track pi/2) keeps latitude and the dynamics fixed."""
        return cls.legs(
            latitude,
            [(duration, track, 0.0)],
            speed=speed,
            altitude=altitude,
            longitude=longitude,
            samples_per_second=(samples - 1) / duration,
            earth=earth,
        )

    @classmethod
    def legs(
        cls,
        latitude: float,
        legs,
        *,
        speed: float,
        altitude: float = 0.0,
        longitude: float = 0.0,
        samples_per_second: float = 1.0,
        earth: Earth = WGS84,
    ) -> Trajectory:
        """Straight legs and coordinated turns at constant speed and altitude.

        Args:
            legs: sequence of ``(duration [s], track [rad], turn_rate [rad/s])``: the first
                leg starts on ``track``; a leg with a non-zero turn rate turns at that rate
                (banked at atan(V w / g)) for its duration, its track entry ignored except
                for the first leg.
        """
        if not legs:
            raise ValueError("legs is empty")
        total = float(sum(leg[0] for leg in legs))
        n = max(2, math.ceil(total * samples_per_second) + 1)
        t = np.linspace(0.0, total, n)
        bounds = np.cumsum([0.0] + [leg[0] for leg in legs])
        track0 = float(legs[0][1])
        rate = np.zeros(n)
        for k, (d, _tr, w) in enumerate(legs):
            if d <= 0:
                raise ValueError(f"leg {k} has duration {d!r} s; expected > 0")
            rate[(t >= bounds[k]) & (t < bounds[k + 1])] = w
        # heading: integral of the turn rate
        heading = track0 + np.concatenate(
            [[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))]
        )
        vel = np.stack([speed * np.cos(heading), speed * np.sin(heading), np.zeros(n)], -1)
        r = earth.radius + altitude
        lat = (
            latitude
            + np.concatenate([[0.0], np.cumsum(0.5 * (vel[1:, 0] + vel[:-1, 0]) * np.diff(t))]) / r
        )
        dlon = (
            0.5 * (vel[1:, 1] / np.cos(lat[1:]) + vel[:-1, 1] / np.cos(lat[:-1])) * np.diff(t) / r
        )
        lon = longitude + np.concatenate([[0.0], np.cumsum(dlon)])
        roll = np.arctan2(speed * rate, earth.gravity)
        att = np.stack([roll, np.zeros(n), heading], -1)
        return cls(t, lat, lon, np.full(n, float(altitude)), vel, att)


def _stationary_env(latitude, attitude):
    lat = jnp.reshape(jnp.asarray(latitude, DTYPE), (1,))
    att = jnp.reshape(jnp.asarray(attitude, DTYPE), (1, 3))
    return {
        "lat": lat,
        "alt": jnp.zeros((1,), DTYPE),
        "vel": jnp.zeros((1, 3), DTYPE),
        "euler": att,
    }


# --- propagation ----------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class _Static:
    vertical: str
    grid: _propagation.Grid
    constant: bool


def _initial(errors: INSErrors, env0, earth, vertical, batch):
    lat, alt, vel = env0["lat"], env0["alt"], env0["vel"]
    r = earth.radius + alt
    dr = jnp.broadcast_to(jnp.asarray(errors.position0, DTYPE), (*batch, 3))
    dv_n = jnp.broadcast_to(jnp.asarray(errors.velocity0, DTYPE), (*batch, 3))
    phi = jnp.broadcast_to(jnp.asarray(errors.attitude0, DTYPE), (*batch, 3))
    dth = _delta_theta(dr, lat, r)
    psi = phi - dth
    dv = dv_n + jnp.cross(dth, jnp.broadcast_to(vel, (*batch, 3)))
    full = (
        [dr[..., i] for i in range(3)]
        + [dv[..., i] for i in range(3)]
        + [psi[..., i] for i in range(3)]
    )
    full.append(jnp.zeros(batch, DTYPE))
    states = [full[i] for i in _STATES[vertical]]
    eps = jnp.broadcast_to(jnp.asarray(errors.gyro_bias, DTYPE), (*batch, 3))
    nab = jnp.broadcast_to(jnp.asarray(errors.accel_bias, DTYPE), (*batch, 3))
    b = jnp.broadcast_to(jnp.asarray(errors.baro_bias, DTYPE), batch)
    inputs = [eps[..., i] for i in range(3)] + [nab[..., i] for i in range(3)] + [b]
    z = jnp.stack(states + inputs, -1).reshape(-1, len(states) + 7)
    return z * _scales(earth, vertical)[None, :]


def _batch_shape(errors: INSErrors):
    shapes = [
        jnp.shape(errors.gyro_bias)[:-1],
        jnp.shape(errors.accel_bias)[:-1],
        jnp.shape(errors.attitude0)[:-1],
        jnp.shape(errors.velocity0)[:-1],
        jnp.shape(errors.position0)[:-1],
        jnp.shape(errors.baro_bias),
    ]
    return jnp.broadcast_shapes(*shapes)


def _core(errors, tparams, env_steps, env_out, earth, tau, static: _Static):
    """Pure propagation: errors (batched), per-interval env, output-time env -> NavErrors."""
    vertical, grid = static.vertical, static.grid
    batch = _batch_shape(errors)
    env0 = {k: v[0] for k, v in env_out.items()} if static.constant else env_out["initial"]
    z0 = _initial(errors, env0, earth, vertical, batch)
    ms = _augmented(env_steps, earth, vertical, tau)
    n = len(_STATES[vertical])
    if grid.uniform and static.constant:
        out = _propagation.scan_uniform(ms[0], z0, tparams[0], tparams[1], grid, n)
    else:
        dts = _propagation.interval_lengths(tparams[0])
        out = _propagation.scan_intervals(ms[0] if static.constant else ms, z0, dts, n)
    d = _scales(earth, vertical)[:n]
    out = jnp.moveaxis(out / d, 0, 1)  # (b, T, n) SI
    full = jnp.zeros((*out.shape[:-1], 10), DTYPE).at[..., jnp.array(_STATES[vertical])].set(out)
    lat_o = env_out["lat"] if not static.constant else env_out["lat"][:1]
    alt_o = env_out["alt"] if not static.constant else env_out["alt"][:1]
    vel_o = env_out["vel"] if not static.constant else env_out["vel"][:1]
    r_o = earth.radius + alt_o
    if vertical == "none":  # the held true-frame vertical velocity error, in the psi form
        held = (full[..., 0] * vel_o[..., 0] + full[..., 1] * vel_o[..., 1]) / r_o
        full = full.at[..., 5].set(held)
    dr, dv, psi = full[..., 0:3], full[..., 3:6], full[..., 6:9]
    dth = _delta_theta(dr, lat_o, r_o)
    phi = psi + dth
    dv_n = dv - jnp.cross(dth, vel_o)
    shape = batch + (() if grid.scalar else (grid.n,))

    def shaped(x):
        return x.reshape((*shape, 3))

    return NavErrors(
        position=shaped(dr),
        velocity=shaped(dv_n),
        attitude=shaped(phi),
        psi=shaped(psi),
        horizontal=jnp.hypot(dr[..., 0], dr[..., 1]).reshape(shape),
    )


_core_jit = jax.jit(_core, static_argnames="static")


def _env_arrays(trajectory_or_latitude, t_np, attitude, earth):
    """(env_steps, env_out, constant) for a stationary latitude or a Trajectory."""
    if isinstance(trajectory_or_latitude, Trajectory):
        traj = trajectory_or_latitude
        if t_np is None:
            raise ValueError("with a Trajectory the output times must be concrete (not traced)")
        flat = np.atleast_1d(t_np)
        if traj.constant:
            s = traj.sample(np.array([0.0]), earth)
            env = {k: jnp.asarray(v, DTYPE) for k, v in s.items()}
            return env, env, True
        prev = np.concatenate([[0.0], flat[:-1]])
        mids = traj.sample(0.5 * (prev + flat), earth)
        outs = traj.sample(flat, earth)
        start = traj.sample(np.array([0.0]), earth)
        env_steps = {k: jnp.asarray(v, DTYPE) for k, v in mids.items()}
        env_out = {k: jnp.asarray(v, DTYPE) for k, v in outs.items()}
        env_out["initial"] = {k: jnp.asarray(v[0], DTYPE) for k, v in start.items()}
        return env_steps, env_out, False
    lat = trajectory_or_latitude
    _checks.check_latitude(lat)
    env = _stationary_env(lat, attitude)
    env["force"] = jnp.asarray([[0.0, 0.0, -float(earth.gravity)]], DTYPE)  # f = -g at rest
    return env, env, True


def _prepare(errors, t, trajectory_or_latitude, vertical, attitude, earth, baro_time_constant):
    ensure_x64()
    if not isinstance(errors, INSErrors):
        raise ValueError(
            f"errors must be an inspro.local_level.INSErrors, got {type(errors).__name__}"
        )
    if vertical not in VERTICAL:
        raise ValueError(f"vertical={vertical!r}; expected one of {', '.join(VERTICAL)}")
    if not (math.isfinite(baro_time_constant) and baro_time_constant > 0):
        raise ValueError(f"baro_time_constant={baro_time_constant!r} s must be positive")
    _checks.check_earth(earth)
    for name in ("gyro_bias", "accel_bias", "attitude0", "velocity0", "position0"):
        shape = np.shape(getattr(errors, name))
        if len(shape) == 0 or shape[-1] != 3:
            raise ValueError(
                f"errors.{name} must have a last axis of length 3 (N, E, D or body x, y, z), got shape {shape}"
            )
    _checks.check_finite_leaves(errors, "errors")
    t_np = _checks.check_time_grid(t)
    if isinstance(trajectory_or_latitude, Trajectory) and t_np is not None:
        trajectory_or_latitude.sample(np.atleast_1d(t_np)[-1:], earth)  # range check
    att = jnp.asarray(attitude, DTYPE)
    if att.shape != (3,):
        raise ValueError(f"attitude must be (roll, pitch, heading) [rad], got shape {att.shape}")
    earth64 = jax.tree.map(lambda x: jnp.asarray(x, DTYPE), earth)
    env_steps, env_out, constant = _env_arrays(trajectory_or_latitude, t_np, att, earth)
    grid, tparams = _propagation.grid_for(t_np, np.shape(t))
    if t_np is None or not constant:  # traced times or time-varying dynamics: per interval
        grid = _propagation.Grid(False, grid.n, 0, grid.scalar)
        tparams = (jnp.reshape(jnp.asarray(t, DTYPE), (grid.n,)),)
    static = _Static(vertical, grid, constant)
    errors = jax.tree.map(lambda x: jnp.asarray(x, DTYPE), errors)
    return (
        errors,
        tparams,
        env_steps,
        env_out,
        earth64,
        jnp.asarray(baro_time_constant, DTYPE),
        static,
    )


def propagate(
    errors: INSErrors,
    t,
    trajectory_or_latitude,
    *,
    vertical: str = "none",
    attitude=(0.0, 0.0, 0.0),
    alignment: str = "given",
    baro_time_constant: float = 100.0,
    earth: Earth = WGS84,
) -> NavErrors:
    """Propagate 3D INS errors by exact piecewise-constant transitions (jit, ``lax.scan``).

    Args:
        errors: :class:`INSErrors` (SI; leading axes broadcast to a batch).
        t: output times [s], scalar or strictly increasing 1-d grid, t[0] >= 0.
        trajectory_or_latitude: a latitude [rad] (stationary, at ``attitude``) or a
            :class:`Trajectory` covering ``t``.
        vertical: ``"none"``, ``"free"`` or ``"baro"``.
        attitude: (roll, pitch, heading) [rad] of the stationary vehicle.
        alignment: ``"given"`` (attitude0 as given) or ``"self"`` (attitude0 from stationary
            levelling and gyrocompassing on the sensor errors themselves, :func:`align`).
        baro_time_constant: tau [s] of the baro loop (all three poles at -1/tau).
        earth: Earth constants.

    Returns:
        :class:`NavErrors` with fields of shape ``batch + t.shape + (3,)``.

    Example:
        >>> import numpy as np
        >>> from inspro import local_level, units
        >>> e = local_level.INSErrors(gyro_bias=np.array([0.0, 0.0, 0.01]) * units.DEG_PER_HOUR)
        >>> s = local_level.propagate(e, np.arange(0, 8 * 3600 + 1, 60.0), 45 * units.DEG)
        >>> s.position.shape
        (481, 3)
    """
    if alignment not in ("given", "self"):
        raise ValueError(f"alignment={alignment!r}; expected 'given' or 'self'")
    if alignment == "self":
        if isinstance(trajectory_or_latitude, Trajectory):
            lat0, att0 = trajectory_or_latitude.latitude[0], trajectory_or_latitude.attitude[0]
        else:
            lat0, att0 = trajectory_or_latitude, attitude
        errors = align(errors, lat0, attitude=att0, earth=earth)
    args = _prepare(
        errors, t, trajectory_or_latitude, vertical, attitude, earth, baro_time_constant
    )
    return _core_jit(*args[:-1], static=args[-1])


def align(
    errors: INSErrors, latitude, *, attitude=(0.0, 0.0, 0.0), earth: Earth = WGS84
) -> INSErrors:
    """Initial attitude errors of a stationary self-alignment (levelling + gyrocompassing).

    At rest the alignment drives the velocity error rate and the horizontal tilt rates to
    zero. With the NED sensor errors nabla_n = C nabla, eps_n = C eps at the alignment
    attitude (phi-angle form, f = (0, 0, -g)):

    - levelling, dv' = f x phi + nabla_n = 0:  phi_N = nabla_E / g,  phi_E = -nabla_N / g
      (the tilt cancels the accelerometer bias: the Schuler loop is not excited by it);
    - gyrocompassing, phi_E' = Omega sin L phi_N + Omega cos L phi_D - eps_E = 0:
      phi_D = eps_E / (Omega cos L) - tan L nabla_E / g  (east gyro bias -> heading error).

    The north gyro bias is not observable at rest and stays as a drift. Returns ``errors``
    with ``attitude0`` replaced (initial position and velocity errors are kept).
    """
    _checks.check_latitude(latitude)
    lat = jnp.asarray(latitude, DTYPE)
    lat_c = _checks.concrete(latitude)
    if lat_c is not None and abs(math.cos(float(lat_c))) < 1e-6:
        raise ValueError("self-alignment (gyrocompassing) is impossible at the poles")
    c = dcm(jnp.asarray(attitude, DTYPE))
    nab = jnp.einsum("ij,...j->...i", c, jnp.asarray(errors.accel_bias, DTYPE))
    eps = jnp.einsum("ij,...j->...i", c, jnp.asarray(errors.gyro_bias, DTYPE))
    g, w = earth.gravity, earth.rate
    phi_n = nab[..., 1] / g
    phi_e = -nab[..., 0] / g
    phi_d = eps[..., 1] / (w * jnp.cos(lat)) - jnp.tan(lat) * nab[..., 1] / g
    return dataclasses.replace(errors, attitude0=jnp.stack([phi_n, phi_e, phi_d], -1))


# --- sensitivities --------------------------------------------------------------------------


def _zero_errors():
    z3 = jnp.zeros(3, DTYPE)
    return INSErrors(z3, z3, z3, z3, z3, jnp.zeros((), DTYPE))


def sensitivity(
    t,
    trajectory_or_latitude,
    *,
    vertical: str = "none",
    attitude=(0.0, 0.0, 0.0),
    baro_time_constant: float = 100.0,
    earth: Earth = WGS84,
    output: str = "position",
) -> INSErrors:
    """d output(t) / d source for every source, by ``jax.jacfwd`` through :func:`propagate`.

    Returns :class:`INSErrors` whose vector fields have shape ``t.shape + (3, 3)`` (output
    axis N/E/D, then source axis) and ``baro_bias`` ``t.shape + (3,)``. ``output`` is
    ``"position"``, ``"velocity"`` or ``"attitude"``.
    """
    if output not in ("position", "velocity", "attitude"):
        raise ValueError(f"output={output!r}; expected 'position', 'velocity' or 'attitude'")
    args = _prepare(
        _zero_errors(), t, trajectory_or_latitude, vertical, attitude, earth, baro_time_constant
    )
    return _sens_jit(*args[1:-1], static=args[-1], output=output)


def _sens(tparams, env_steps, env_out, earth, tau, static, output):
    return jax.jacfwd(
        lambda e: getattr(_core(e, tparams, env_steps, env_out, earth, tau, static), output)
    )(_zero_errors())


_sens_jit = jax.jit(_sens, static_argnames=("static", "output"))


def _stationary_fn(errors, t, vertical, baro_time_constant, earth):
    ensure_x64()
    if np.ndim(t) > 1:
        raise ValueError("t must be a scalar or a 1-d grid")

    def position(lat, heading):
        att = jnp.stack([jnp.zeros((), DTYPE), jnp.zeros((), DTYPE), heading])
        args = _prepare(errors, t, 0.0, vertical, (0.0, 0.0, 0.0), earth, baro_time_constant)
        env = _stationary_env(lat, att)
        env["force"] = args[2]["force"]
        return _core(args[0], args[1], env, env, args[4], args[5], args[6]).position

    return position


def latitude_sensitivity(
    errors, t, latitude, *, heading=0.0, vertical="none", baro_time_constant=100.0, earth=WGS84
):
    """d position(t) / d latitude [m/rad] (stationary, level, at ``heading``), by autodiff."""
    _checks.check_latitude(latitude)
    f = _stationary_fn(errors, t, vertical, baro_time_constant, earth)
    return jax.jacfwd(f, argnums=0)(jnp.asarray(latitude, DTYPE), jnp.asarray(heading, DTYPE))


def heading_sensitivity(
    errors, t, latitude, *, heading=0.0, vertical="none", baro_time_constant=100.0, earth=WGS84
):
    """d position(t) / d heading [m/rad] (stationary, level): body errors rotate with heading."""
    _checks.check_latitude(latitude)
    f = _stationary_fn(errors, t, vertical, baro_time_constant, earth)
    return jax.jacfwd(f, argnums=1)(jnp.asarray(latitude, DTYPE), jnp.asarray(heading, DTYPE))


# --- modes ----------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Modes:
    """Eigen-structure of the error dynamics.

    Attributes:
        eigenvalues: complex eigenvalues of F [1/s].
        periods: sorted periods [s] of the oscillatory modes (one per conjugate pair).
        time_constants: 1/|Re| [s] of the real non-zero eigenvalues (vertical channel).
        schuler_periods: the Foucault-split Schuler pair [s]: 2 pi / (sqrt(w0^2 + Wd^2) +- (Wd + rho_D)).
        earth_period: 2 pi / |Omega + rho| [s] (24 h sidereal when stationary).
        foucault_period: 2 pi / |Omega sin L + v_E tan L / r| [s].
    """

    eigenvalues: np.ndarray
    periods: np.ndarray
    time_constants: np.ndarray
    schuler_periods: tuple
    earth_period: float
    foucault_period: float


def modes(
    latitude,
    *,
    velocity=(0.0, 0.0, 0.0),
    altitude: float = 0.0,
    vertical: str = "none",
    baro_time_constant: float = 100.0,
    earth: Earth = WGS84,
) -> Modes:
    """Periods and time constants of the model at a latitude and constant NED velocity.

    The predicted Schuler pair comes from the horizontal position/velocity block, which in
    complex form z = dr_N + i dr_E reads z'' + i(2 W_D + 2 rho_D) z' + ... ; its roots are
    omega = -(W_D + rho_D) +- sqrt(w0^2 + W_D^2) with W_D = -Omega sin L, rho_D = -v_E tan L / r.
    """
    _checks.check_latitude(latitude)
    if vertical not in VERTICAL:
        raise ValueError(f"vertical={vertical!r}; expected one of {', '.join(VERTICAL)}")
    vel = jnp.asarray(velocity, DTYPE)
    lat = jnp.asarray(latitude, DTYPE)
    alt = jnp.asarray(altitude, DTYPE)
    r, g, omega, rho = _rates(lat, alt, vel, earth)
    force = jnp.cross(2 * omega + rho, vel) - jnp.stack([0.0 * g, 0.0 * g, g])
    f, _ = _system(lat, alt, vel, force, jnp.zeros(3, DTYPE), earth, vertical, baro_time_constant)
    lam = np.linalg.eigvals(np.asarray(f))
    osc = lam[(np.abs(lam.imag) > 1e-9)]
    periods = np.sort(2 * np.pi / np.abs(osc[osc.imag > 0].imag))
    real = lam[(np.abs(lam.imag) <= 1e-9) & (np.abs(lam.real) > 1e-9)]
    w0sq = float(g / r)
    wd = float(omega[2])
    rd = float(rho[2])
    ws = math.sqrt(w0sq + wd**2)
    schuler = (2 * math.pi / (ws + abs(wd + rd)), 2 * math.pi / (ws - abs(wd + rd)))
    earth_rate = float(jnp.linalg.norm(omega + rho))
    fouc = abs(wd + rd)
    return Modes(
        eigenvalues=lam,
        periods=periods,
        time_constants=np.sort(1 / np.abs(real.real)),
        schuler_periods=schuler,
        earth_period=2 * math.pi / earth_rate if earth_rate > 0 else math.inf,
        foucault_period=2 * math.pi / fouc if fouc > 0 else math.inf,
    )


# --- where the single channel holds ---------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class ModelComparison:
    """Single-channel vs full-model position error per source.

    Attributes:
        t: times [s]; sources: names (single-channel sources).
        single: ``{source: (T,) north error of the single-channel model [m]}``.
        full: ``{source: (T, 3) NED error of the 3D model [m]}``.
        divergence_time: ``{source: first t [s] where |full_N - single| exceeds
            fraction x max |single| so far}`` (inf if never within the grid).
        fraction: the threshold used.
    """

    t: np.ndarray
    sources: tuple
    single: dict
    full: dict
    divergence_time: dict
    fraction: float


def to_ins_errors(errors: schuler.ChannelErrors) -> INSErrors:
    """The 3D sources equivalent to single-channel ones (level vehicle heading north):
    psi0 -> phi_E, eps_a -> nabla_N, eps_g -> -eps_E, eps_gz -> -eps_D, v0 -> dv_N,
    psi_z0 -> phi_D."""

    def f(x):
        return jnp.asarray(x, DTYPE)

    z = jnp.zeros_like(
        f(errors.psi0)
        + f(errors.eps_a)
        + f(errors.eps_g)
        + f(errors.eps_gz)
        + f(errors.v0)
        + f(errors.psi_z0)
    )
    return INSErrors(
        gyro_bias=jnp.stack([z, z - f(errors.eps_g), z - f(errors.eps_gz)], -1),
        accel_bias=jnp.stack([z + f(errors.eps_a), z, z], -1),
        attitude0=jnp.stack([z, z + f(errors.psi0), z + f(errors.psi_z0)], -1),
        velocity0=jnp.stack([z + f(errors.v0), z, z], -1),
        position0=jnp.stack([z, z, z], -1),
        baro_bias=z,
    )


def compare_models(
    errors: schuler.ChannelErrors, t, latitude, *, fraction: float = 0.1, earth: Earth = WGS84
) -> ModelComparison:
    """Per source: the single-channel north error vs the 3D model's, and when they part.

    Args:
        errors: single-channel sources (scalars); mapped to 3D by :func:`to_ins_errors`.
        t: times [s], 1-d grid.
        fraction: relative difference that counts as "differ".
    """
    if not (0 < fraction < 10):
        raise ValueError(f"fraction={fraction!r} must be a positive fraction")
    single = schuler.contributions(errors, t, latitude, earth)
    names = tuple(single)
    rows = {
        s: np.array([float(np.asarray(getattr(errors, s))) if a == s else 0.0 for a in names])
        for s in schuler.SOURCES
    }
    full = propagate(
        to_ins_errors(schuler.ChannelErrors(**rows)), t, latitude, vertical="none", earth=earth
    )
    tt = np.asarray(t)
    out_single, out_full, div = {}, {}, {}
    for i, s in enumerate(names):
        x1 = np.asarray(single[s].position)
        x3 = np.asarray(full.position[i])
        out_single[s], out_full[s] = x1, x3
        scale = np.maximum.accumulate(np.abs(x1))
        bad = np.flatnonzero(np.abs(x3[:, 0] - x1) > fraction * np.where(scale > 0, scale, np.inf))
        div[s] = float(tt[bad[0]]) if bad.size else math.inf
    return ModelComparison(tt, names, out_single, out_full, div, fraction)


# --- growth class and the table behind `inspro drift --model local-level` --------------------


def growth(errors: INSErrors, latitude, *, vertical: str = "none", earth: Earth = WGS84):
    """Growth class of the horizontal position error caused by ``errors`` (stationary, level,
    heading north), derived algebraically from the system matrix (see :mod:`inspro._growth`).

    Example:
        >>> import numpy as np
        >>> from inspro import local_level, units
        >>> e_east = local_level.INSErrors(gyro_bias=np.array([0.0, 1e-7, 0.0]))
        >>> local_level.growth(e_east, 45 * units.DEG).label      # linear in the single channel
        'bounded'
    """
    from . import _growth

    args = _prepare(errors, 1.0, latitude, vertical, (0.0, 0.0, 0.0), earth, 100.0)
    errs, _tp, env, _eo, earth64, tau, _static = args
    m = np.asarray(_augmented(env, earth64, vertical, tau)[0])
    z0 = np.asarray(_initial(errs, {k: v[0] for k, v in env.items()}, earth64, vertical, ()))[0]
    results = []
    for axis in (0, 1):
        c = np.zeros(m.shape[0])
        c[axis] = 1.0
        results.append(_growth.classify(m, c, z0))
    return _growth.Growth(
        degree=max(r.degree for r in results), exponential=any(r.exponential for r in results)
    )


@dataclasses.dataclass(frozen=True)
class DriftTable:
    """Per-source 3D errors at the marks (single-channel sources mapped by :func:`to_ins_errors`).

    Attributes:
        sources, values: as :class:`inspro.schuler.DriftTable`.
        growth: horizontal growth class per source (3D model).
        marks: [s]. position: (S, M, 3) NED [m]; horizontal: (S, M) [m];
        max_horizontal: (S,) over the grid [m]; total_position (M, 3), total_horizontal (M,),
        total_max_horizontal: all sources together [m]. vertical: the channel option.
    """

    sources: tuple
    values: tuple
    growth: tuple
    marks: np.ndarray
    position: np.ndarray
    horizontal: np.ndarray
    max_horizontal: np.ndarray
    total_position: np.ndarray
    total_horizontal: np.ndarray
    total_max_horizontal: float
    latitude: float
    duration: float
    step: float
    vertical: str
    earth: Earth


def drift_table(
    errors: schuler.ChannelErrors,
    duration: float,
    latitude,
    *,
    step: float = 10.0,
    marks=None,
    vertical: str = "none",
    earth: Earth = WGS84,
) -> DriftTable:
    """The 3D counterpart of :func:`inspro.schuler.drift_table` (same sources, full model)."""
    t = schuler.time_grid(duration, step)
    marks = schuler.default_marks(duration) if marks is None else np.asarray(marks, dtype=float)
    _checks.check_time_grid(marks, "marks")
    _checks.check_finite_leaves(errors, "errors")
    names = tuple(s for s in schuler.SOURCES if float(np.asarray(getattr(errors, s))) != 0.0)
    rows = schuler.ChannelErrors(
        **{
            s: np.array(
                [float(np.asarray(getattr(errors, s))) if a == s else 0.0 for a in names]
                + [float(np.asarray(getattr(errors, s)))]
            )
            for s in schuler.SOURCES
        }
    )
    e3 = to_ins_errors(rows)
    at = propagate(e3, marks, latitude, vertical=vertical, earth=earth)
    grid = propagate(e3, t, latitude, vertical=vertical, earth=earth)
    pos = np.asarray(at.position)
    hor = np.asarray(at.horizontal)
    gmax = np.max(np.asarray(grid.horizontal), axis=1)
    kinds = tuple(
        growth(
            to_ins_errors(schuler.ChannelErrors(**{s: float(np.asarray(getattr(errors, s)))})),
            latitude,
            vertical=vertical,
            earth=earth,
        )
        for s in names
    )
    return DriftTable(
        sources=names,
        values=tuple(float(np.asarray(getattr(errors, s))) for s in names),
        growth=kinds,
        marks=marks,
        position=pos[:-1],
        horizontal=hor[:-1],
        max_horizontal=gmax[:-1],
        total_position=pos[-1],
        total_horizontal=hor[-1],
        total_max_horizontal=float(gmax[-1]),
        latitude=float(latitude),
        duration=float(duration),
        step=float(step),
        vertical=vertical,
        earth=earth,
    )
