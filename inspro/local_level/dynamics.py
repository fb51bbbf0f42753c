"""The psi-angle error dynamics of a NED INS: sources, states, F and G, frames."""

from __future__ import annotations

import dataclasses
import functools
from typing import Literal, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from .._config import DTYPE
from .._linear import skew
from .._pytree import pytree_dataclass
from ..earth import WGS84, Earth

#: Vertical-channel options (see the package docstring).
Vertical = Literal["none", "free", "baro"]
VERTICAL: tuple[Vertical, ...] = ("none", "free", "baro")
#: Indices, in the full 10-state vector (dr N E D, dv N E D, psi N E D, baro state), of the
#: states each vertical option keeps.
STATE_INDEX = {"none": (0, 1, 3, 4, 6, 7, 8), "free": tuple(range(9)), "baro": tuple(range(10))}
#: Names of the 3D sources (fields of :class:`INSErrors`).
SOURCES = (
    "gyro_bias", "accel_bias", "attitude0", "velocity0", "position0", "baro_bias",
    "gyro_g_sensitivity", "gyro_g2_sensitivity", "mounting",
)  # fmt: skip
#: The optional inputs (None: absent, and the propagation does not carry them) and their
#: sizes: the 3 x 3 g-sensitivity matrix (row-major) and the 3 g^2 coefficients.
FORCE_INPUTS = {"gyro_g_sensitivity": 9, "gyro_g2_sensitivity": 3}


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
        gyro_g_sensitivity: (..., 3, 3) g-sensitive gyro bias K [rad/s per m/s^2]: the gyros
            err by K f_b, f_b the specific force in body axes (datasheets: deg/h/g); None:
            absent (not carried).
        gyro_g2_sensitivity: (..., 3) g^2-sensitive gyro bias k [rad/s per (m/s^2)^2]: gyro
            i errs by k_i f_b,i^2 (deg/h/g^2); None: absent.
        mounting: (..., 3) small rotation mu of the IMU's axes from the vehicle's [rad]
            (C_imu^n = C_b^n (I + [mu x])), unknown to the INS, which takes the IMU's axes for
            the vehicle's. ``attitude0`` stays the error of the INS's initial *vehicle*
            attitude, so the IMU frame starts with attitude0 + C_b^n mu (an INS initialised
            from the vehicle's attitude); the reported vehicle attitude is off by phi - C_b^n
            mu. A self-aligned INS (:func:`align`) aligns the IMU itself: the mounting then
            leaves the navigation alone and shows in the vehicle attitude only. The sensor
            errors keep the vehicle's axes (the difference, mu x error, is second order).
            None: absent.
    """

    gyro_bias: ArrayLike = dataclasses.field(default_factory=_zeros3)
    accel_bias: ArrayLike = dataclasses.field(default_factory=_zeros3)
    attitude0: ArrayLike = dataclasses.field(default_factory=_zeros3)
    velocity0: ArrayLike = dataclasses.field(default_factory=_zeros3)
    position0: ArrayLike = dataclasses.field(default_factory=_zeros3)
    baro_bias: ArrayLike = 0.0
    gyro_g_sensitivity: ArrayLike | None = None
    gyro_g2_sensitivity: ArrayLike | None = None
    mounting: ArrayLike | None = None


@pytree_dataclass
class NavErrors:
    """3D navigation errors on a time grid (JAX pytree). Shapes: ``batch + (T, 3)``.

    Attributes:
        position: NED position error [m].
        velocity: true-frame NED velocity error [m/s].
        attitude: true-frame attitude error phi [rad] (about N, E, D).
        psi: the psi-angle attitude error of the computer frame [rad] (of the IMU's axes,
            when the errors carry a mounting misalignment; ``attitude`` is the vehicle's).
        horizontal: ``batch + (T,)`` horizontal radial error sqrt(dr_N^2 + dr_E^2) [m].
    """

    position: jax.Array
    velocity: jax.Array
    attitude: jax.Array
    psi: jax.Array
    horizontal: jax.Array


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


def baro_gains(
    time_constant: float, earth: Earth = WGS84, altitude: float = 0.0, latitude: float = 0.0
):
    """(k1 [1/s], k2 [1/s^2], k3 [1/s^3]) placing the baro loop's three poles at -1/tau."""
    r = earth.gradient_radius(latitude, altitude)
    g = earth.gravity_at(latitude, altitude)
    tau = time_constant
    return 3.0 / tau, 3.0 / tau**2 + 2.0 * g / r, 1.0 / tau**3


def rotation_vector(r):
    """(K, 3) the rotation vector theta of rotation matrices (K, 3, 3), R = exp([theta x]),
    for angles below pi; smooth (and differentiable) through theta = 0."""
    v = 0.5 * jnp.stack(
        [r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], -1
    )
    s2 = jnp.sum(v**2, axis=-1)  # sin^2 theta
    small = s2 < 1e-8
    s = jnp.sqrt(jnp.where(small, 1.0, s2))
    cos = 0.5 * (jnp.trace(r, axis1=-2, axis2=-1) - 1.0)
    factor = jnp.where(small, 1.0 + s2 / 6.0 + 3.0 * s2**2 / 40.0, jnp.arctan2(s, cos) / s)
    return v * factor[:, None]  # theta / sin(theta) times the axis's sin(theta)


@jax.jit
def mean_turn_rate(euler, t):
    """(K - 1, 3) each step's mean turn rate [rad/s, NED]: the rotation of the body between
    the grid times ``t`` (K,) at attitudes ``euler`` (K, 3), log(C(t_k+1) C(t_k)^T) / dt.
    A bank entered between two times counts whole, whatever the rate it is rolled at."""
    c = dcm(euler)
    return rotation_vector(jnp.einsum("kij,klj->kil", c[1:], c[:-1])) / (t[1:] - t[:-1])[:, None]


def rates(lat, alt, vel, earth):
    """(r [m] of the gravity gradient, g [m/s^2], Earth rate (3,) and transport rate (3,) in
    NED [rad/s]); on the ellipsoid the transport rate takes the radii of curvature R_N, R_E
    and r = sqrt(R_N R_E) + h (:class:`inspro.earth.Earth`)."""
    rn, re = earth.radii(lat, alt)
    r = earth.gradient_radius(lat, alt)
    g = earth.gravity_at(lat, alt)
    omega = earth.rate * jnp.stack([jnp.cos(lat), jnp.zeros_like(lat), -jnp.sin(lat)], -1)
    rho = jnp.stack([vel[..., 1] / re, -vel[..., 0] / rn, -vel[..., 1] * jnp.tan(lat) / re], -1)
    return r, g, omega, rho


def system_matrix(lat, alt, vel, force, euler, earth: Earth, vertical: Vertical, tau):
    """SI (F (n, n), G (n, 7)) of one piecewise-constant segment at latitude [rad], altitude
    [m], NED velocity [m/s], specific force [m/s^2] and attitude [rad], for the states of
    ``vertical`` (:data:`STATE_INDEX`); G maps the inputs (gyro errors [rad/s], accelerometer
    errors [m/s^2], baro altitude error [m]) in the body frame. Pure JAX."""
    r, g, omega, rho = rates(lat, alt, vel, earth)
    c = dcm(euler)
    eye = jnp.eye(3, dtype=DTYPE)
    f = jnp.zeros((10, 10), DTYPE)
    f = f.at[0:3, 0:3].set(-skew(rho))
    f = f.at[0:3, 3:6].set(eye)
    f = f.at[3:6, 3:6].set(-skew(2.0 * omega + rho))
    f = f.at[3:6, 6:9].set(skew(force))
    rn, re = earth.radii(lat, alt)  # the gravity direction turns with dr_N / R_N, dr_E / R_E
    f = f.at[3:6, 0:3].set(jnp.diag(jnp.stack([-g / rn, -g / re, 2.0 * g / r])))
    f = f.at[6:9, 6:9].set(-skew(omega + rho))
    gm = jnp.zeros((10, 7), DTYPE)
    gm = gm.at[6:9, 0:3].set(-c)
    gm = gm.at[3:6, 3:6].set(c)
    if vertical == "baro":
        k1, k2, k3 = baro_gains(tau, earth, alt, lat)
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
        held = vel[0:2] / jnp.stack([rn, re])  # d(dv_D) / d(dr_N, dr_E)
        f = f.at[3, 0:2].add(-w[1] * held)
        f = f.at[4, 0:2].add(w[0] * held)
    idx = jnp.array(STATE_INDEX[vertical])
    return f[jnp.ix_(idx, idx)], gm[idx, :]


#: :func:`system_matrix` compiled (for the callers that give it numbers)
_system_matrix_jit = jax.jit(system_matrix, static_argnames="vertical")


def scales(earth: Earth, vertical: Vertical, force_inputs: tuple[str, ...] = ()):
    """Diagonal scaling of the augmented state (positions / R, velocities / (R w0), ...),
    then of the optional inputs ``force_inputs`` (names of :data:`FORCE_INPUTS`)."""
    r, w, g = earth.radius, earth.schuler_frequency, earth.gravity
    full = [1 / r] * 3 + [1 / (r * w)] * 3 + [1.0] * 3 + [1 / g]
    states = [full[i] for i in STATE_INDEX[vertical]]
    inputs = [1 / w] * 3 + [1 / g] * 3 + [1 / r]
    for name in force_inputs:  # a gyro error per g (per g^2): scaled like a gyro error
        inputs += [(g if name == "gyro_g_sensitivity" else g * g) / w] * FORCE_INPUTS[name]
    values = states + inputs
    if not any(isinstance(v, jax.core.Tracer) for v in values):  # numbers: one transfer
        return jnp.asarray(np.array([float(v) for v in values], dtype=np.float64), DTYPE)
    return jnp.stack([jnp.asarray(s, DTYPE) for s in values])


def force_input_map(gm, force, euler, force_inputs: tuple[str, ...]):
    """(n, sum of sizes) columns of the optional inputs: the g-sensitivity K (row-major)
    drives the gyro errors by kron(I, f_b^T) vec K, the g^2 coefficients by diag(f_b^2)."""
    f_b = dcm(euler).T @ force
    g_gyro = gm[:, 0:3]
    cols = []
    for name in force_inputs:
        if name == "gyro_g_sensitivity":
            cols.append(g_gyro @ jnp.kron(jnp.eye(3, dtype=DTYPE), f_b[None, :]))
        else:
            cols.append(g_gyro @ jnp.diag(f_b**2))
    return jnp.concatenate(cols, axis=1)


@functools.partial(jax.jit, static_argnames=("vertical", "force_inputs"))
def augmented(env, earth, vertical: Vertical, tau, force_inputs: tuple[str, ...] = ()):
    """Scaled augmented matrices for every segment of ``env`` (leading axis S), with the
    optional inputs ``force_inputs`` after the seven constant ones (jit-compiled: given
    numbers, one program per shape rather than each operation's own)."""
    n_extra = sum(FORCE_INPUTS[k] for k in force_inputs)

    def one(lat, alt, vel, force, euler):
        f, gm = system_matrix(lat, alt, vel, force, euler, earth, vertical, tau)
        if force_inputs:
            gm = jnp.concatenate([gm, force_input_map(gm, force, euler, force_inputs)], 1)
        n = f.shape[0]
        m = jnp.zeros((n + 7 + n_extra, n + 7 + n_extra), DTYPE)
        m = m.at[:n, :n].set(f).at[:n, n:].set(gm)
        d = scales(earth, vertical, force_inputs)
        return d[:, None] * m / d[None, :]

    return jax.vmap(one)(env["lat"], env["alt"], env["vel"], env["force"], env["euler"])


def delta_theta(dr, lat, rn, re):
    """delta theta = (dr_E / R_E, -dr_N / R_N, -dr_E tan L / R_E) [rad]: true vs computer
    frame (R_N, R_E: the radii of curvature plus altitude; R + h twice on the sphere)."""
    return jnp.stack([dr[..., 1] / re, -dr[..., 0] / rn, -dr[..., 1] * jnp.tan(lat) / re], -1)


#: Names of the navigation error states, in the order of the full 10-state vector.
STATE_NAMES = (
    "position_N",
    "position_E",
    "position_D",
    "velocity_N",
    "velocity_E",
    "velocity_D",
    "psi_N",
    "psi_E",
    "psi_D",
    "baro_accel",
)


class ErrorDynamics(NamedTuple):
    """The error dynamics of a stationary vehicle, dr' ... = F x + G u (SI, NumPy).

    Attributes:
        F: (n, n) system matrix of the kept states [1/s].
        G: (n, 7) input map: gyro errors (3, body) [rad/s], accelerometer errors (3, body)
            [m/s^2], baro altitude error [m].
        states: indices of the kept states in the full 10-state vector.
        names: their names (:data:`STATE_NAMES`).
        scale: (n,) scaling of the states to well-conditioned (radian-like) coordinates.
    """

    F: np.ndarray
    G: np.ndarray
    states: tuple[int, ...]
    names: tuple[str, ...]
    scale: np.ndarray


def error_dynamics(
    latitude,
    *,
    attitude=(0.0, 0.0, 0.0),
    vertical: Vertical = "none",
    baro_time_constant: float = 100.0,
    earth: Earth = WGS84,
) -> ErrorDynamics:
    """F and G of a stationary vehicle at ``latitude`` [rad] and ``attitude`` (roll, pitch,
    heading) [rad], specific force (0, 0, -g): what the covariance analysis and the mode
    analysis build on."""
    lat = jnp.asarray(latitude, DTYPE)
    zero = jnp.zeros((), DTYPE)
    e64 = jax.tree.map(lambda x: jnp.asarray(x, DTYPE), earth)
    force = jnp.stack([zero, zero, -e64.gravity_at(lat)])
    f, g = _system_matrix_jit(
        lat, zero, jnp.zeros(3, DTYPE), force, jnp.asarray(attitude, DTYPE), e64, vertical,
        jnp.asarray(baro_time_constant, DTYPE),
    )  # fmt: skip
    n = f.shape[0]
    states = STATE_INDEX[vertical]
    return ErrorDynamics(
        np.asarray(f),
        np.asarray(g),
        states,
        tuple(STATE_NAMES[i] for i in states),
        np.asarray(scales(e64, vertical))[:n],
    )
