r"""Motion from legs, in closed form and in JAX: a differentiable input of the analyses.

A :class:`Legs` motion is a level-or-climbing path of legs, each of which over its duration
ramps the speed linearly to its end speed, turns the heading at a uniform rate by its turn,
and climbs its height at a uniform vertical rate; a leg may weave about that heading (an
S-turn: amplitude A_k, period P_k). Within leg k, with s the time since it began,
v(s) = v_k + a_k s, psi(s) = psi_k + w_k s + A_k sin(Omega_k s) (Omega_k = 2 pi / P_k),
h(s) = h_k + c_k s, so

- velocity (NED) ``(v cos psi, v sin psi, -c_k)`` and its derivative
  ``(a cos psi - v w sin psi, a sin psi + v w cos psi, 0)`` are exact;
- the horizontal displacement is the closed form of the integral of v(s) e^{i psi(s)}:
  int_0^s (v_k + a u) e^{i(psi_k + w u)} du = e^{i psi_k} (v_k s E1(w s) + a s^2 E2(w s)),
  E1(x) = int_0^1 e^{i x u} du, E2(x) = int_0^1 u e^{i x u} du (Taylor series near x = 0,
  so a straight leg and its turn-rate derivative are exact too); a weave expands by the
  Jacobi-Anger identity e^{i A sin(Omega u)} = sum_n J_n(A) e^{i n Omega u} into the same
  closed form at the turn rates w_k + n Omega_k, |n| <= 16 (|A| <= pi/2: the terms left out
  are below 1e-16 of the sum);
- the latitude is a function of the northward displacement N alone (the inverse of the
  meridian arc), taken by the midpoint rule lat0 + N / (R_N(lat0 + N / 2 R_N(lat0)) + h):
  exact on a sphere at constant altitude, third order in N on the ellipsoid (under a metre
  over 100 km); the longitude divides the eastward displacement by (R_E + h) cos of that
  midpoint's latitude (the error dynamics do not depend on the longitude);
- the attitude is roll = atan(v psi' / g) (a coordinated turn), pitch = atan2(c, v) (the
  flight path), heading = psi; its rates, the body's turn rate (dC/dt) C^T and the specific force
  f = dv/dt + (2 Omega + rho) x v - g come from these closed forms by forward-mode
  differentiation in time, not from differences of samples.

Every leg parameter is a JAX array leaf of the pytree, so ``jax.grad`` of any statistic of an
analysis run on the motion exists with respect to the legs (the issue of designing the
manoeuvre builds on it); the sampled :class:`~inspro.local_level.Trajectory` stays for
recorded paths (CSV), where the force comes from the samples.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from .. import _programs
from .._config import DTYPE
from ..earth import WGS84, Earth
from .dynamics import dcm, mean_turn_rate, rates
from .trajectory import Motion, Trajectory, inertial_body_rate, sample_count

__all__ = ["Legs"]


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Legs(Motion):
    """A path of legs in closed form (SI; angles in radians); build it with :meth:`build`.

    Attributes:
        latitude, longitude, altitude: where it starts [rad, rad, m].
        speed, heading: the speed [m/s] and heading [rad, from north] it starts with.
        duration: (L,) each leg's duration [s].
        end_speed: (L,) the speed each leg ends at [m/s] (ramped linearly over it).
        turn: (L,) each leg's change of heading [rad] (at a uniform rate).
        climb: (L,) each leg's gain of altitude [m] (at a uniform vertical rate).
        weave: (L,) the amplitude [rad] of each leg's weave about its heading (0: none):
            A sin(2 pi s / P) is added to the heading; a whole number of periods ends the
            leg on the heading its turn gives, else the next leg starts where the weave left.
        weave_period: (L,) the weave's period P [s] (the leg's duration where none is given).

    Every attribute is a leaf of the pytree: differentiate a statistic with respect to any.
    """

    latitude: jax.Array
    longitude: jax.Array
    altitude: jax.Array
    speed: jax.Array
    heading: jax.Array
    duration: jax.Array
    end_speed: jax.Array
    turn: jax.Array
    climb: jax.Array
    weave: jax.Array
    weave_period: jax.Array

    @classmethod
    def build(
        cls,
        latitude: float,
        legs,
        *,
        speed: float = 0.0,
        heading: float = 0.0,
        altitude: float = 0.0,
        longitude: float = 0.0,
    ) -> Legs:
        """Check and build from ``legs``, a sequence of ``(duration [s], end_speed [m/s] or
        None, turn [rad])``, ``(duration, end_speed, turn, climb [m])`` or ``(duration,
        end_speed, turn, climb, weave [rad], weave_period [s])``: None keeps the speed, 0
        stops; a weave's amplitude lies within +-pi/2 and its period is > 0; ``speed`` and ``heading`` are the start's (as
        :meth:`inspro.local_level.Trajectory.profile`, which samples the same path).

        Examples:
            >>> import math
            >>> m = Legs.build(0.7, [(60.0, 20.0, 0.0), (30.0, None, math.pi / 2)])
            >>> float(m.total_duration), float(m.end_speed[1])
            (90.0, 20.0)
        """
        if not math.isfinite(latitude) or abs(latitude) >= math.pi / 2:
            raise ValueError(f"latitude={latitude!r} rad must lie inside (-pi/2, pi/2)")
        for name, value in (("longitude", longitude), ("altitude", altitude), ("heading", heading)):
            if not math.isfinite(value):
                raise ValueError(f"{name}={value!r} must be finite")
        if not (math.isfinite(speed) and speed >= 0):
            raise ValueError(f"speed={speed!r} m/s must be finite and >= 0")
        legs = list(legs)
        if not legs:
            raise ValueError("legs is empty: give at least one (duration, end_speed, turn)")
        rows, v = [], float(speed)
        for k, leg in enumerate(legs):
            if len(leg) not in (3, 4, 6):
                raise ValueError(
                    f"legs[{k}]={leg!r}; expected (duration, end_speed, turn[, climb[, "
                    "weave, weave_period]])"
                )
            d, v_end, turn = leg[:3]
            climb = leg[3] if len(leg) >= 4 else 0.0
            weave, period = (leg[4], leg[5]) if len(leg) == 6 else (0.0, d)
            if not (math.isfinite(d) and d > 0):
                raise ValueError(f"legs[{k}] has duration {d!r} s; expected > 0")
            if v_end is not None and not (math.isfinite(v_end) and v_end >= 0):
                raise ValueError(f"legs[{k}] has end speed {v_end!r} m/s; expected >= 0")
            for name, value in (("turn", turn), ("climb", climb)):
                if not math.isfinite(value):
                    raise ValueError(f"legs[{k}] has {name} {value!r}; expected a finite number")
            if not (math.isfinite(weave) and abs(weave) <= math.pi / 2):
                raise ValueError(
                    f"legs[{k}] has weave {weave!r} rad; expected an amplitude within +-pi/2"
                )
            if not (math.isfinite(period) and period > 0):
                raise ValueError(f"legs[{k}] has weave period {period!r} s; expected > 0")
            v = v if v_end is None else float(v_end)
            rows.append((float(d), v, float(turn), float(climb), float(weave), float(period)))
        # float64 NumPy with its dtype: a transfer (Python numbers, or NumPy without the dtype,
        # compile a small conversion program)
        cols = [
            jnp.asarray(np.array(col, dtype=np.float64), DTYPE) for col in zip(*rows, strict=True)
        ]
        start = dict(latitude=latitude, longitude=longitude, altitude=altitude, speed=speed,
                     heading=heading)  # fmt: skip
        return cls(
            **{k: jnp.asarray(np.array(float(x)), DTYPE) for k, x in start.items()},
            duration=cols[0], end_speed=cols[1], turn=cols[2], climb=cols[3], weave=cols[4],
            weave_period=cols[5],
        )  # fmt: skip

    @property
    def total_duration(self) -> jax.Array:
        """The legs' total duration [s] (a JAX scalar: it may be traced)."""
        return jnp.sum(self.duration)

    def turn_rate_extremes(self):
        """(highest, lowest) heading rate [rad/s] of each leg, (L,) each: its turn over its
        duration, and with a weave +-|A| 2 pi / P at the weave's peaks (JAX on JAX leaves,
        which may be traced; NumPy on NumPy leaves, ``jax.tree.map(np.asarray, legs)``, with
        nothing to compile)."""
        rate = self.turn / self.duration
        peak = abs(self.weave) * (2 * math.pi) / self.weave_period
        return rate + peak, rate - peak

    def leg_end_altitudes(self):
        """(L + 1,) the altitude [m] at the start and at each leg's end (it changes
        linearly within a leg: these are its extremes); JAX or NumPy as the leaves are."""
        xp = np if isinstance(self.climb, np.ndarray) else jnp
        return self.altitude + xp.concatenate([xp.zeros(1), xp.cumsum(self.climb)])

    @property
    def constant(self) -> bool:  # type: ignore[override]
        """True when nothing moves (zero speeds, turns, climbs and weaves): the error
        dynamics are then constant and any step is exact."""
        arrays = (self.speed, self.end_speed, self.turn, self.climb, self.weave)
        return all(not np.any(np.asarray(a)) for a in arrays)

    # --- the closed forms ----------------------------------------------------------------

    def _starts(self):
        """Each leg's start: speed, acceleration, heading, turn rate, climb rate, altitude,
        north / east displacement from the origin [m], weave amplitude [rad] and angular
        frequency [rad/s] (L,)."""
        v_start = jnp.concatenate([self.speed[None], self.end_speed[:-1]])
        acc = (self.end_speed - v_start) / self.duration
        omega = 2 * jnp.pi / self.weave_period
        turned = self.turn + self.weave * jnp.sin(omega * self.duration)  # heading change
        psi = self.heading + jnp.concatenate([jnp.zeros(1, DTYPE), jnp.cumsum(turned)[:-1]])
        rate = self.turn / self.duration
        climb_rate = self.climb / self.duration
        h = self.altitude + jnp.concatenate([jnp.zeros(1, DTYPE), jnp.cumsum(self.climb)[:-1]])
        dn, de = _weaving_displacement(v_start, acc, psi, rate, self.weave, omega, self.duration)
        north = jnp.concatenate([jnp.zeros(1, DTYPE), jnp.cumsum(dn)[:-1]])
        east = jnp.concatenate([jnp.zeros(1, DTYPE), jnp.cumsum(de)[:-1]])
        return v_start, acc, psi, rate, climb_rate, h, north, east, self.weave, omega

    def _kinematics(self, t):
        """(leg index, and the functions of the time in the leg s that give the NED
        velocity and the Euler angles) at times ``t`` [s], shape (K,)."""
        t = jnp.asarray(t, DTYPE)
        bounds = jnp.concatenate([jnp.zeros(1, DTYPE), jnp.cumsum(self.duration)])
        k = jnp.clip(jnp.searchsorted(bounds, t, side="right") - 1, 0, self.duration.shape[0] - 1)
        s = t - bounds[k]
        return s, tuple(x[k] for x in self._starts())

    def environment(self, t, earth: Earth = WGS84) -> dict:
        """JAX arrays at times ``t`` [s] (K,): ``north``, ``east`` (the displacement from the
        start along the surface [m]), ``lat``, ``lon``, ``alt`` (K,), ``vel``,
        ``force``, ``euler``, ``turn_rate`` (the body's rate relative to NED, in NED [rad/s])
        (K, 3): :meth:`Trajectory.sample`'s keys and meanings plus the longitude and the rate
        (one compiled program per number of legs and of times)."""
        return _environment_jit(self, jnp.asarray(t, DTYPE), earth)

    def _environment(self, t, earth: Earth) -> dict:
        s, (v0, acc, psi0, rate, climb_rate, h0, north0, east0, amp, om) = self._kinematics(t)

        def motion(s):
            v = v0 + acc * s
            psi = psi0 + rate * s + amp * jnp.sin(om * s)
            psi_rate = rate + amp * om * jnp.cos(om * s)
            vel = jnp.stack([v * jnp.cos(psi), v * jnp.sin(psi), -climb_rate], -1)
            roll = jnp.arctan2(v * psi_rate, earth.gravity)
            euler = jnp.stack([roll, _path_angle(climb_rate, v), psi], -1)
            return vel, euler

        (vel, euler), (dvel, deuler) = jax.jvp(motion, (s,), (jnp.ones_like(s),))
        c, dc = jax.jvp(dcm, (euler,), (deuler,))
        w = jnp.einsum("...ij,...lj->...il", dc, c)
        turn_rate = jnp.stack([w[..., 2, 1], w[..., 0, 2], w[..., 1, 0]], -1)
        alt = h0 + climb_rate * s
        dn, de = _weaving_displacement(v0, acc, psi0, rate, amp, om, s)
        lat0 = self.latitude + 0.0 * s
        rn0, _ = earth.radii(lat0, self.altitude)
        lat_mid = lat0 + (north0 + 0.5 * dn) / rn0  # the midpoint's latitude, first order
        rn, re = earth.radii(lat_mid, 0.5 * (self.altitude + alt))
        lat = self.latitude + (north0 + dn) / rn
        lon = self.longitude + (east0 + de) / (re * jnp.cos(lat_mid))
        _r, g, omega, rho = rates(lat, alt, vel, earth)
        g_ned = jnp.stack([jnp.zeros_like(g), jnp.zeros_like(g), g * jnp.ones_like(lat)], -1)
        force = dvel + jnp.cross(2 * omega + rho, vel) - g_ned
        return {
            "north": north0 + dn,
            "east": east0 + de,
            "lat": lat,
            "lon": lon,
            "alt": alt,
            "vel": vel,
            "force": force,
            "euler": euler,
            "turn_rate": turn_rate,
        }

    # --- the interface the analyses share with a sampled Trajectory -----------------------

    @property
    def span(self) -> float:  # type: ignore[override]
        """The total duration [s] as a number (the motion must be concrete; summed in NumPy,
        which compiles nothing)."""
        return float(np.sum(np.asarray(self.duration)))

    def sample(self, t, earth: Earth = WGS84) -> dict:
        """NumPy latitude, altitude, velocity, attitude and specific force at ``t`` [s]
        (:meth:`Trajectory.sample`'s keys), in closed form."""
        t = np.asarray(t, dtype=float)
        if np.any(t > self.span * (1 + 1e-12)) or np.any(t < 0):
            raise ValueError(
                f"times from {float(t.min())!r} to {float(t.max())!r} s leave the motion "
                f"(0 to {self.span!r} s)"
            )
        env = self.environment(t.ravel(), earth)
        keys = ("lat", "alt", "vel", "force", "euler")
        return {k: np.asarray(env[k]).reshape(t.shape + env[k].shape[1:]) for k in keys}

    def turn_rate(self, t, earth: Earth = WGS84, half_width: float | None = None) -> np.ndarray:
        """(..., 3) the body's angular rate relative to NED, in NED [rad/s], in closed form
        (``half_width`` is accepted for the sampled trajectory's signature and unused)."""
        t = np.asarray(t, dtype=float)
        return np.asarray(self.environment(t.ravel(), earth)["turn_rate"]).reshape((*t.shape, 3))

    def body_rate(self, t, earth: Earth = WGS84, half_width: float | None = None) -> np.ndarray:
        """(..., 3) the body's inertial rate in body axes [rad/s] (what the gyros sense)."""
        t = np.asarray(t, dtype=float)
        env = self.environment(t.ravel(), earth)
        return np.asarray(inertial_body_rate(env, earth, env["turn_rate"])).reshape((*t.shape, 3))

    def to_trajectory(self, samples_per_second: float = 10.0, earth: Earth = WGS84) -> Trajectory:
        """The same path as a sampled :class:`Trajectory` (for export and plots; an analysis
        of the samples derives its force by differences, this motion's is exact)."""
        n = sample_count(self.span, samples_per_second)
        t = np.linspace(0.0, self.span, n)
        env = {k: np.asarray(v) for k, v in self.environment(t, earth).items()}
        return Trajectory(t, env["lat"], env["lon"], env["alt"], env["vel"], env["euler"])


_environment_jit = jax.jit(lambda motion, t, earth: motion._environment(t, earth))


def step_environment(motion: Legs, t, earth: Earth = WGS84):
    """(env at the midpoints of the steps of the grid ``t`` [s], env at their ends with the
    body's inertial rate ``"rate"`` in body axes [rad/s], each step's mean turn rate [rad/s,
    NED]): the inputs of an aided run's steps, JAX and differentiable w.r.t. ``motion``.

    A step that a leg ends inside takes the length-weighted mean of its two pieces' midpoint
    environments (the first leg end inside it: a step holding several is split at the first
    only), so the environment, and every statistic of the run, is continuous in the legs'
    durations; a step without a leg end inside is at its midpoint.

    The turn rate of a step is its rotation over the step, log(C(t_k+1) C(t_k)^T) / dt, not
    the rate at its midpoint: a leg's bank (and climb angle) is entered at once, and the
    step that holds the entry carries the whole roll-in, as any finite roll rate would give
    it (a gyro scale-factor error integrates to S times the angle rolled, whatever the
    rate), wherever the grid falls."""
    t = jnp.asarray(t, DTYPE)
    return _programs.call(
        "step-environment", _step_environment_jit, "", (motion, t, earth),
        lambda: _step_environment_jit(motion, t, earth),
    )  # fmt: skip


@jax.jit
def _step_environment_jit(motion: Legs, t, earth: Earth):
    keys = ("lat", "alt", "vel", "force", "euler")
    # a step that a leg ends inside is two pieces, each at its own midpoint, weighed by its
    # length: the step's environment then moves continuously with the leg's end (at the
    # step's midpoint alone a whole step of turning force came or went as the end crossed
    # it: the statistic was a saw-tooth in the durations, its derivative of the wrong sign)
    lo, hi = t[:-1], t[1:]
    ends = jnp.cumsum(motion.duration)
    # a leg end on a step's end splits it too (the second piece empty): the derivative with
    # respect to the duration is then the one from below, whose weights it moves
    inside = (ends[None, :] > lo[:, None]) & (ends[None, :] <= hi[:, None])
    # the first leg end inside (by index: a min over ties would share its derivative)
    split = jnp.where(inside.any(axis=1), ends[jnp.argmax(inside, axis=1)], hi)
    w = (split - lo) / (hi - lo)
    n = lo.shape[0]  # one evaluation of the closed forms at every time (one graph to compile)
    env = motion._environment(jnp.concatenate([0.5 * (lo + split), 0.5 * (split + hi), t]), earth)
    first, second = ({k: v[a : a + n] for k, v in env.items()} for a in (0, n))
    mid = {k: (w * first[k].T + (1.0 - w) * second[k].T).T for k in keys}
    at = {k: v[2 * n :] for k, v in env.items()}
    end = {k: v[1:] for k, v in at.items()}
    rate = inertial_body_rate(end, earth, end["turn_rate"])
    turned = mean_turn_rate(at["euler"], t)
    return {k: mid[k] for k in keys}, {**{k: end[k] for k in keys}, "rate": rate}, turned


def _path_angle(climb_rate, speed):
    """atan2(climb rate, speed) [rad], 0 (with zero derivatives) where both are zero."""
    still = (climb_rate == 0) & (speed == 0)
    return jnp.where(still, 0.0, jnp.arctan2(climb_rate, jnp.where(still, 1.0, speed)))


#: |w s| below which E1 and E2 come from their Taylor series (8 terms: error < 1e-17).
_SERIES_BELOW = 0.1


def _displacement(v0, acc, psi0, rate, s):
    """(north, east) [m] travelled over the time s [s] from speed v0, acceleration acc,
    heading psi0 and turn rate ``rate``: e^{i psi0} (v0 s E1(x) + acc s^2 E2(x)), x = rate s."""
    x = rate * s
    small = jnp.abs(x) < _SERIES_BELOW
    xs = jnp.where(small, 1.0, x)  # the closed forms only where they are well conditioned
    sin, cos = jnp.sin(xs), jnp.cos(xs)
    e1 = jnp.where(small, _series(x, 1), sin / xs), jnp.where(small, _series(x, 2), (1 - cos) / xs)
    e2 = (
        jnp.where(small, _series(x, 3), (xs * sin + cos - 1) / xs**2),
        jnp.where(small, _series(x, 4), (sin - xs * cos) / xs**2),
    )
    re = v0 * s * e1[0] + acc * s**2 * e2[0]  # the real and imaginary parts of the sum
    im = v0 * s * e1[1] + acc * s**2 * e2[1]
    c, sn = jnp.cos(psi0), jnp.sin(psi0)
    return c * re - sn * im, sn * re + c * im


#: The Jacobi-Anger terms kept, n = -16 ... 16: |J_17(pi/2)| < 1e-16.
_WEAVE_TERMS = 16


def _jacobi_anger(amp):
    """(..., 33) J_n(amp) for n = -16 ... 16, |amp| <= pi/2: the power series in amp / 2,
    20 terms each (the first left out is below 1e-30), from the powers formed by products
    (differentiable at amp = 0, where a weave is absent)."""
    half = 0.5 * amp
    powers = [jnp.ones_like(half)]
    for _ in range(2 * 19 + _WEAVE_TERMS):
        powers.append(powers[-1] * half)
    j_pos = jnp.stack(powers, -1) @ jnp.asarray(_JN_COEFFICIENTS.T, DTYPE)  # (..., 17)
    n = np.arange(-_WEAVE_TERMS, _WEAVE_TERMS + 1)
    sign = np.where((n < 0) & (n % 2 == 1), -1.0, 1.0)  # J_-n = (-1)^n J_n
    return j_pos[..., np.abs(n)] * jnp.asarray(sign, DTYPE)


def _jn_coefficients() -> np.ndarray:
    """(17, 55): J_n(x) = sum_j c[n, j] (x / 2)^j, c[n, 2k + n] = (-1)^k / (k! (k + n)!)."""
    c = np.zeros((_WEAVE_TERMS + 1, 2 * 19 + _WEAVE_TERMS + 1))
    for n in range(_WEAVE_TERMS + 1):
        for k in range(20):
            c[n, 2 * k + n] = (-1) ** k / (math.factorial(k) * math.factorial(k + n))
    return c


_JN_COEFFICIENTS = _jn_coefficients()


def _weaving_displacement(v0, acc, psi0, rate, amp, omega, s):
    """(north, east) [m] of :func:`_displacement` with the heading weaving by
    amp sin(omega u): sum_n J_n(amp) of the same closed form at the turn rate rate + n omega
    (Jacobi-Anger), n = -16 ... 16."""
    n = jnp.arange(-_WEAVE_TERMS, _WEAVE_TERMS + 1).astype(DTYPE)
    jn = _jacobi_anger(amp)
    dn, de = _displacement(
        v0[..., None], acc[..., None], psi0[..., None], rate[..., None] + n * omega[..., None],
        s[..., None],
    )  # fmt: skip
    return jnp.sum(jn * dn, axis=-1), jnp.sum(jn * de, axis=-1)


def _series(x, which: int):
    """Taylor series of int_0^1 u^p cos(x u) du (which 1, 3: p = 0, 1) and int_0^1 u^p
    sin(x u) du (which 2, 4), eight terms: sum_j (+-) x^n / (n! (n + p + 1))."""
    p = 0 if which in (1, 2) else 1
    first = 0 if which in (1, 3) else 1  # cos: even powers; sin: odd
    total = jnp.zeros_like(x)
    for j in range(8):
        n = first + 2 * j
        total = total + (-1) ** j * x**n / (math.factorial(n) * (n + p + 1))
    return total
