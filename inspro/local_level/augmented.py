"""The 3D error states augmented with the sensor-error states of an IMU spec, on any
environment: a stationary vehicle or one step of a trajectory.

Each sensor process of :class:`inspro.sensors.IMUSpec` with a non-zero sigma on an axis is a
state: turn-on bias (random constant), bias instability (first-order Gauss-Markov), rate
random walk, scale factor, misalignment and the gyros' g-sensitivity (random constants:
three per gyro axis, one per direction of the specific force) and g^2-sensitivity (one per
gyro axis). They drive the navigation
errors through the body-to-NED map G of :func:`.dynamics.system_matrix`: a bias directly,
a scale factor times the sensed quantity on its axis, a misalignment theta as
[drive x] theta, with the drive the body angular rate (gyros) or the specific force in body
axes (accelerometers), a g-sensitivity k_ij as a gyro-i bias k_ij f_j, a g^2-sensitivity k_i as
k_i f_i^2. Angle and velocity random walks are white noise on the attitude and
velocity errors, G diag(N^2) G^T. Independent source groups (the budget's rows) carry their
own initial covariance and noise density.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from .. import sources as registry
from .._linear import gauss_markov_psd, skew
from ..earth import Earth
from .dynamics import STATE_INDEX, STATE_NAMES, Vertical, dcm, rates, scales, system_matrix

#: Sensor processes that are states, in state order, and their budget labels.
PROCESSES = (
    "bias", "instability", "rate_random_walk", "scale_factor", "misalignment", "g_sensitivity",
    "g2_sensitivity",
)  # fmt: skip
LABELS = {s.field: s.label.split(" ", 1)[1] for s in registry.IMU if s.triad == "gyro"}


class SensorState(NamedTuple):
    """One augmented state: a process of one triad on one body axis (a g-sensitivity: gyro
    ``axis`` to the specific force along ``drive``)."""

    process: str
    triad: str
    axis: int
    drive: int = -1


@dataclasses.dataclass(frozen=True)
class GroupNoise:
    """An independent source group: initial covariance P0 (n, n), constant white-noise
    density Q_c (n, n), and the per-axis angle / velocity random-walk variances whose noise
    enters through the attitude-dependent map G (so Q_c = const + G diag(N^2) G^T)."""

    p0: np.ndarray
    qc: np.ndarray
    arw2: np.ndarray
    vrw2: np.ndarray


@dataclasses.dataclass(frozen=True)
class AugmentedModel:
    """The static structure of the augmented system (SI; NumPy).

    Attributes:
        vertical: the vertical-channel option; nav_states: their indices in the full
            10-state vector; names: the navigation states' names.
        sensors: the sensor states (:class:`SensorState`), after the navigation states.
        correlation_time: (n_sensor,) tau [s] of the Gauss-Markov states (inf otherwise).
        groups: ``{name: GroupNoise}`` in budget order.
        scale: (n,) scaling to well-conditioned coordinates.
    """

    vertical: Vertical
    nav_states: tuple[int, ...]
    names: tuple[str, ...]
    sensors: tuple[SensorState, ...]
    correlation_time: np.ndarray
    groups: dict[str, GroupNoise]
    scale: np.ndarray

    @property
    def n_nav(self) -> int:
        return len(self.nav_states)

    @property
    def n(self) -> int:
        return self.n_nav + len(self.sensors)


def _merge(blocks) -> dict[str, GroupNoise]:
    """Blocks of one name are summed (the budget groups e.g. the three gyros' biases)."""
    out: dict[str, GroupNoise] = {}
    for name, g in blocks:
        if name in out:
            o = out[name]
            g = GroupNoise(o.p0 + g.p0, o.qc + g.qc, o.arw2 + g.arw2, o.vrw2 + g.vrw2)
        out[name] = g
    return out


def augmented_model(imu, initial, vertical: Vertical, earth: Earth) -> AugmentedModel:
    """The structure for ``imu`` (:class:`inspro.sensors.IMUSpec`) and ``initial`` (an
    :class:`inspro.covariance.InitialUncertainty`) with the ``vertical`` option."""
    nav = STATE_INDEX[vertical]
    n_nav = len(nav)
    sensors = tuple(
        SensorState(p, tr, a, j)
        for p in PROCESSES
        for tr in ("gyro", "accel")
        for a in range(3)
        if getattr(imu, tr).axes(p)[a] > 0
        for j in ((0, 1, 2) if p == "g_sensitivity" else (-1,))
    )
    n = n_nav + len(sensors)
    z3 = np.zeros(3)
    blocks = []
    for i, (proc, triad, axis, _drive) in enumerate(sensors):
        j = n_nav + i
        spec = getattr(imu, triad)
        sigma = spec.axes(proc)[axis]
        p0, qc = np.zeros((n, n)), np.zeros((n, n))
        if proc == "instability":
            p0[j, j] = sigma**2
            qc[j, j] = gauss_markov_psd(sigma, spec.axes("correlation_time")[axis])
        elif proc == "rate_random_walk":
            qc[j, j] = sigma**2
        else:
            p0[j, j] = sigma**2
        blocks.append((f"{triad} {LABELS[proc]}", GroupNoise(p0, qc, z3, z3)))
    zn = np.zeros((n, n))
    arw, vrw = imu.gyro.axes("random_walk"), imu.accel.axes("random_walk")
    if np.any(arw > 0):
        blocks.append(("gyro random walk", GroupNoise(zn, zn, arw**2, z3)))
    if np.any(vrw > 0):
        blocks.append(("accel random walk", GroupNoise(zn, zn, z3, vrw**2)))
    for name, base, sig in (
        ("initial position", 0, initial.axes("position")),
        ("initial velocity", 3, initial.axes("velocity")),
        ("initial attitude", 6, initial.axes("attitude")),
    ):
        p0 = np.zeros((n, n))
        for k in range(3):
            if sig[k] > 0 and base + k in nav:
                i = nav.index(base + k)
                p0[i, i] = sig[k] ** 2
        if np.any(p0):
            blocks.append((name, GroupNoise(p0, zn, z3, z3)))
    e64 = Earth(
        float(earth.radius),
        float(earth.gravity),
        float(earth.rate),
        float(earth.flattening),
        earth.shape,
    )
    d = np.asarray(scales(e64, vertical))[:n_nav]
    w0, g = float(earth.schuler_frequency), float(earth.gravity)
    # a gyro scale factor or misalignment drives the attitude by the body rate (0.1 rad/s in
    # a car's turn): scaled as 1 / w0, its column of the scaled F stays ~omega / 800 rather
    # than omega, so the exact discretisation's series needs no squaring in a turn
    sens_scale = [
        (1 / w0 if s.triad == "gyro" else 1.0) if s.process in ("scale_factor", "misalignment")
        else g / w0 if s.process == "g_sensitivity"
        else g * g / w0 if s.process == "g2_sensitivity"
        else (1 / w0 if s.triad == "gyro" else 1 / g)
        for s in sensors
    ]  # fmt: skip
    tau = np.array(
        [
            getattr(imu, s.triad).axes("correlation_time")[s.axis]
            if s.process == "instability"
            else np.inf
            for s in sensors
        ]
    )
    return AugmentedModel(
        vertical,
        nav,
        tuple(STATE_NAMES[i] for i in nav),
        sensors,
        tau,
        _merge(blocks),
        np.concatenate([d, np.asarray(sens_scale, dtype=float)]),
    )


def augmented_matrix(model: AugmentedModel, env: dict, earth: Earth, tau, omega_nb=None):
    """(F (n, n), G (n_nav, 7)) of one segment [SI, JAX]. ``env``: latitude, altitude,
    velocity (3,), specific force (3,), euler (3,) of the segment; ``omega_nb``: the body's
    angular rate relative to NED, in NED [rad/s] (zero when stationary), for the gyro drive."""
    lat, alt, vel, force, euler = env["lat"], env["alt"], env["vel"], env["force"], env["euler"]
    fn, gm = system_matrix(lat, alt, vel, force, euler, earth, model.vertical, tau)
    n_nav, n = model.n_nav, model.n
    c = dcm(euler)
    _r, _g, omega, rho = rates(lat, alt, vel, earth)
    w_n = omega + rho + (jnp.zeros(3, fn.dtype) if omega_nb is None else omega_nb)
    w_b = c.T @ w_n
    f_b = c.T @ force
    f = jnp.zeros((n, n), fn.dtype).at[:n_nav, :n_nav].set(fn)
    cols = []
    for s in model.sensors:
        g = gm[:, 0:3] if s.triad == "gyro" else gm[:, 3:6]
        drive = w_b if s.triad == "gyro" else f_b
        if s.process in ("bias", "instability", "rate_random_walk"):
            h = jnp.eye(3, dtype=fn.dtype)[:, s.axis]
        elif s.process == "scale_factor":
            h = jnp.eye(3, dtype=fn.dtype)[:, s.axis] * drive[s.axis]
        elif s.process == "g_sensitivity":  # gyro axis error k f_b[drive]
            h = jnp.eye(3, dtype=fn.dtype)[:, s.axis] * f_b[s.drive]
        elif s.process == "g2_sensitivity":  # gyro axis error k f_b[axis]^2
            h = jnp.eye(3, dtype=fn.dtype)[:, s.axis] * f_b[s.axis] ** 2
        else:  # misalignment: error = [drive x] theta
            h = skew(drive)[:, s.axis]
        cols.append(g @ h)
    if cols:
        f = f.at[:n_nav, n_nav:].set(jnp.stack(cols, axis=1))
    decay = np.where(np.isfinite(model.correlation_time), -1.0 / model.correlation_time, 0.0)
    idx = np.arange(n_nav, n)
    f = f.at[idx, idx].set(jnp.asarray(decay, fn.dtype))
    return f, gm


def group_noise(model: AugmentedModel, gm):
    """(P0s (G, n, n), Q_cs (G, n, n)) of the groups at a segment with input map ``gm``
    (n_nav, 7) from :func:`augmented_matrix` [SI, JAX]."""
    n_nav, n = model.n_nav, model.n
    if not model.groups:
        empty = jnp.zeros((0, n, n), gm.dtype)
        return empty, empty
    g_gyro, g_acc = gm[:, 0:3], gm[:, 3:6]
    p0s, qcs = [], []
    for grp in model.groups.values():
        q = jnp.asarray(grp.qc)
        if np.any(grp.arw2 > 0) or np.any(grp.vrw2 > 0):
            nav = g_gyro @ jnp.diag(jnp.asarray(grp.arw2)) @ g_gyro.T
            nav = nav + g_acc @ jnp.diag(jnp.asarray(grp.vrw2)) @ g_acc.T
            q = q.at[:n_nav, :n_nav].add(nav)
        p0s.append(jnp.asarray(grp.p0))
        qcs.append(q)
    return jnp.stack(p0s), jnp.stack(qcs)
