"""Vehicle trajectories (samples, constant velocity, legs and turns) and the per-interval
environment (latitude, altitude, velocity, attitude, specific force) the model is evaluated on."""

from __future__ import annotations

import dataclasses
import math
import numbers

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks, _linear
from .._config import DTYPE
from ..earth import WGS84, Earth
from .dynamics import dcm, rates


class Motion:
    """What an analysis needs of a moving vehicle: :attr:`span` [s], :attr:`constant` and,
    at times [s], :meth:`sample` (latitude, altitude, NED velocity, attitude, specific force),
    :meth:`turn_rate` and :meth:`body_rate`. Two kinds: :class:`Trajectory` (samples, e.g. a
    recorded path) and :class:`inspro.local_level.motion.Legs` (closed form, differentiable).
    """

    span: float
    constant: bool

    def sample(self, t, earth: Earth = WGS84) -> dict:
        raise NotImplementedError

    def turn_rate(self, t, earth: Earth = WGS84, half_width: float = 0.05) -> np.ndarray:
        raise NotImplementedError

    def body_rate(self, t, earth: Earth = WGS84, half_width: float = 0.05) -> np.ndarray:
        raise NotImplementedError


@dataclasses.dataclass(frozen=True)
class Trajectory(Motion):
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
        """The last sample's time [s]."""
        return float(self.time[-1])

    @property
    def span(self) -> float:  # type: ignore[override]
        """The last sample's time [s] (:class:`Motion`'s name for it)."""
        return float(self.time[-1])

    @property
    def constant(self) -> bool:  # type: ignore[override]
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
        rn, re = (np.asarray(x) for x in earth.radii(lat, alt))
        g = np.asarray(earth.gravity_at(lat, alt))
        omega = earth.rate * np.stack([np.cos(lat), 0 * lat, -np.sin(lat)], -1)
        rho = np.stack([vel[..., 1] / re, -vel[..., 0] / rn, -vel[..., 1] * np.tan(lat) / re], -1)
        force = acc + np.cross(2 * omega + rho, vel) - np.stack([0 * g, 0 * g, g], -1)
        return {"lat": lat, "alt": alt, "vel": vel, "force": force, "euler": euler}

    def turn_rate(self, t, earth: Earth = WGS84, half_width: float = 0.05) -> np.ndarray:
        """(..., 3) angular rate of the body relative to NED, in NED [rad/s], at ``t`` [s]:
        (dC/dt) C^T by a central difference of the attitude over +-``half_width`` [s]
        (one-sided at the ends)."""
        t = np.asarray(t, dtype=float)
        lo = np.clip(t - half_width, 0.0, self.duration)
        hi = np.clip(t + half_width, 0.0, self.duration)
        c_lo = np.asarray(_dcm(self.sample(lo, earth)["euler"]))
        c_hi = np.asarray(_dcm(self.sample(hi, earth)["euler"]))
        c = np.asarray(_dcm(self.sample(t, earth)["euler"]))
        w = np.einsum("...ij,...lj->...il", (c_hi - c_lo) / (hi - lo)[..., None, None], c)
        return np.stack([w[..., 2, 1], w[..., 0, 2], w[..., 1, 0]], -1)

    def body_rate(self, t, earth: Earth = WGS84, half_width: float = 0.05) -> np.ndarray:
        """(..., 3) the body's inertial angular rate in body axes [rad/s] (what the gyros
        sense): C^T (Omega + rho + :meth:`turn_rate`)."""
        s = self.sample(t, earth)
        return body_rate(s, earth, self.turn_rate(t, earth, half_width))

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
        n = sample_count(total, samples_per_second)
        t = np.linspace(0.0, total, n)
        bounds = np.cumsum([0.0] + [leg[0] for leg in legs])
        track0 = float(legs[0][1])
        rate = np.zeros(n)
        for k, (d, _tr, w) in enumerate(legs):
            if d <= 0:
                raise ValueError(f"leg {k} has duration {d!r} s; expected > 0")
            rate[(t >= bounds[k]) & (t < bounds[k + 1])] = w
        return cls._integrate(t, np.full(n, float(speed)), rate, track0, latitude, longitude,
                              altitude, earth)  # fmt: skip

    @classmethod
    def profile(
        cls,
        latitude: float,
        legs,
        *,
        speed: float = 0.0,
        heading: float = 0.0,
        altitude: float = 0.0,
        longitude: float = 0.0,
        samples_per_second: float = 10.0,
        earth: Earth = WGS84,
    ) -> Trajectory:
        """A level drive or flight from legs that hold, change speed or turn (a land vehicle
        stopping at a junction, an aircraft slowing on approach).

        Args:
            legs: sequence of ``(duration [s], end_speed [m/s] or None, turn [rad])``: over
                its duration a leg ramps the speed linearly to ``end_speed`` (None: keeps it;
                0: a stop) and turns the heading by ``turn`` at a uniform rate (coordinated:
                banked at atan(V w / g)).
            speed: the speed at the start [m/s]; heading: the heading at the start [rad].
        """
        if not legs:
            raise ValueError("legs is empty")
        if not (math.isfinite(speed) and speed >= 0):
            raise ValueError(f"speed={speed!r} m/s must be finite and >= 0")
        bounds = [0.0]
        for k, (d, v_end, turn) in enumerate(legs):
            if not (math.isfinite(d) and d > 0):
                raise ValueError(f"leg {k} has duration {d!r} s; expected > 0")
            if v_end is not None and not (math.isfinite(v_end) and v_end >= 0):
                raise ValueError(f"leg {k} has end speed {v_end!r} m/s; expected >= 0")
            if not math.isfinite(turn):
                raise ValueError(f"leg {k} has turn {turn!r} rad; expected a finite angle")
            bounds.append(bounds[-1] + float(d))
        n = sample_count(bounds[-1], samples_per_second)
        t = np.linspace(0.0, bounds[-1], n)
        v, rate, psi = np.zeros(n), np.zeros(n), np.zeros(n)
        v0, h0 = float(speed), float(heading)
        for k, (d, v_end, turn) in enumerate(legs):
            inside = (t >= bounds[k]) & (t <= bounds[k + 1])
            v1 = v0 if v_end is None else float(v_end)
            u = (t[inside] - bounds[k]) / d
            v[inside] = v0 + (v1 - v0) * u
            psi[inside] = h0 + turn * u  # the heading, exact (piecewise linear)
            rate[inside & (t < bounds[k + 1])] = turn / d
            v0, h0 = v1, h0 + turn
        return cls._integrate(t, v, rate, psi, latitude, longitude, altitude, earth)

    @classmethod
    def _integrate(cls, t, speed, rate, heading0, latitude, longitude, altitude, earth):
        """Samples from speed and turn rate along a level path (trapezoidal integration);
        ``heading0`` the initial heading, or the heading at every sample."""
        n = len(t)
        if np.ndim(heading0):
            heading = np.asarray(heading0, dtype=float)
        else:
            heading = heading0 + np.concatenate(
                [[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))]
            )
        vel = np.stack([speed * np.cos(heading), speed * np.sin(heading), np.zeros(n)], -1)
        rn, re = (np.asarray(x) for x in earth.radii(latitude, altitude))
        lat = (
            latitude
            + np.concatenate([[0.0], np.cumsum(0.5 * (vel[1:, 0] + vel[:-1, 0]) * np.diff(t))]) / rn
        )
        if earth.shape != "sphere":  # the radii at each latitude (a second pass: e^2 dlat)
            rn, re = (np.asarray(x) for x in earth.radii(lat, altitude))
            rate_n = vel[:, 0] / rn
            lat = latitude + np.concatenate(
                [[0.0], np.cumsum(0.5 * (rate_n[1:] + rate_n[:-1]) * np.diff(t))]
            )
            rn, re = (np.asarray(x) for x in earth.radii(lat, altitude))
        re = np.broadcast_to(re, lat.shape)
        dlon = (
            0.5
            * (vel[1:, 1] / (re[1:] * np.cos(lat[1:])) + vel[:-1, 1] / (re[:-1] * np.cos(lat[:-1])))
            * np.diff(t)
        )
        lon = longitude + np.concatenate([[0.0], np.cumsum(dlon)])
        roll = np.arctan2(speed * rate, earth.gravity)
        att = np.stack([roll, np.zeros(n), heading], -1)
        return cls(t, lat, lon, np.full(n, float(altitude)), vel, att)


@jax.jit
def _dcm(euler):
    return dcm(jnp.asarray(euler, DTYPE))


def body_rate(env: dict, earth: Earth, turn_rate=None) -> np.ndarray:
    """(..., 3) body-axis inertial angular rate C^T (Omega + rho + turn rate) [rad/s] at the
    samples ``env`` (lat, alt, vel, euler) and the turn rate (body relative to NED, in NED;
    None: zero), as NumPy (:func:`inertial_body_rate` in JAX)."""
    keys = ("lat", "alt", "vel", "euler")
    return np.asarray(_inertial_body_rate_jit({k: env[k] for k in keys}, earth, turn_rate))


def inertial_body_rate(env: dict, earth: Earth, turn_rate=None):
    """:func:`body_rate` in JAX (traceable and differentiable)."""
    _r, _g, omega, rho = rates(
        jnp.asarray(env["lat"], DTYPE), jnp.asarray(env["alt"], DTYPE),
        jnp.asarray(env["vel"], DTYPE), earth,
    )  # fmt: skip
    w_n = omega + rho + (0.0 if turn_rate is None else jnp.asarray(turn_rate, DTYPE))
    return jnp.einsum("...ji,...j->...i", _dcm(env["euler"]), w_n)


_inertial_body_rate_jit = jax.jit(inertial_body_rate)


def stationary_env(latitude, attitude):
    """The (1-segment) environment of a stationary vehicle; the caller adds the force."""
    lat = jnp.reshape(jnp.asarray(latitude, DTYPE), (1,))
    att = jnp.reshape(jnp.asarray(attitude, DTYPE), (1, 3))
    return {
        "lat": lat,
        "alt": jnp.zeros((1,), DTYPE),
        "vel": jnp.zeros((1, 3), DTYPE),
        "euler": att,
    }


def env_arrays(trajectory_or_latitude, t_np, attitude, earth):
    """(env_steps, env_out, constant) for a stationary latitude or a :class:`Motion`."""
    if isinstance(trajectory_or_latitude, Motion):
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
    env = _stationary_jit(*_linear.as_f64((lat, attitude, earth)))
    return env, env, True


def _stationary(lat, attitude, earth):
    env = stationary_env(lat, attitude)
    g = jnp.asarray(earth.gravity_at(jnp.asarray(lat, DTYPE)), DTYPE)  # f = -g at rest
    env["force"] = jnp.stack([0.0 * g, 0.0 * g, -g])[None]
    return env


# one program (op by op, each step compiled its own in every process)
_stationary_jit = jax.jit(_stationary)


#: The most samples a built trajectory may hold (each ~0.2 kB: 4 GB at the limit).
MAX_SAMPLES = 20_000_000


def sample_count(duration: float, samples_per_second) -> int:
    """Samples of a built trajectory of ``duration`` [s], refused before any allocation when
    the rate is not a positive number or the count exceeds :data:`MAX_SAMPLES`."""
    real = isinstance(samples_per_second, numbers.Real) and not isinstance(samples_per_second, bool)
    rate = float(samples_per_second) if real else math.nan
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(
            f"samples_per_second={samples_per_second!r} must be a positive number [1/s]"
        )
    if not (math.isfinite(duration) and duration * rate <= MAX_SAMPLES):
        raise ValueError(
            f"samples_per_second={rate!r} over {duration:g} s would hold "
            f"{duration * rate:.3g} samples (at most {MAX_SAMPLES:,}, about 4 GB): "
            "lower samples_per_second"
        )
    return max(2, math.ceil(duration * rate) + 1)
