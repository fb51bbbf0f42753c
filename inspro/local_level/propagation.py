"""Exact propagation of the 3D errors (jit, ``lax.scan``), self-alignment, and the
autodiff sensitivities to the sources, latitude and heading."""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks, _linear, _programs
from .._config import DTYPE, ensure_x64
from ..earth import WGS84, Earth
from .dynamics import (
    FORCE_INPUTS,
    STATE_INDEX,
    VERTICAL,
    INSErrors,
    NavErrors,
    Vertical,
    augmented,
    dcm,
    delta_theta,
    scales,
)
from .trajectory import Motion, env_arrays, stationary_env


@dataclasses.dataclass(frozen=True)
class _Static:
    vertical: Vertical
    grid: _linear.Grid
    constant: bool
    force_inputs: tuple[str, ...] = ()


def force_inputs_of(errors: INSErrors) -> tuple[str, ...]:
    """The optional inputs (:data:`FORCE_INPUTS`) that ``errors`` carries (not None)."""
    return tuple(k for k in FORCE_INPUTS if getattr(errors, k) is not None)


def mounting_in(errors: INSErrors, c, batch):
    """C_b^n mu, ``batch + (3,)`` or ``batch + (T, 3)`` [rad], of the mounting misalignment
    at the body-to-NED matrices ``c`` (3, 3) or (T, 3, 3) (a scalar zero when absent)."""
    if errors.mounting is None:
        return jnp.zeros((), DTYPE)
    mu = jnp.broadcast_to(jnp.asarray(errors.mounting, DTYPE), (*batch, 3))
    if c.ndim == 2:
        return jnp.einsum("ij,...j->...i", c, mu)
    return jnp.einsum("tij,...j->...ti", c, mu)


def initial_state(errors: INSErrors, env0, earth, vertical: Vertical, batch):
    """(prod(batch), n + 7 + optional inputs) scaled initial augmented states (errors and
    constant inputs; the IMU frame starts at attitude0 + C mu with a mounting error)."""
    lat, alt, vel = env0["lat"], env0["alt"], env0["vel"]
    rn, re = earth.radii(lat, alt)
    dr = jnp.broadcast_to(jnp.asarray(errors.position0, DTYPE), (*batch, 3))
    dv_n = jnp.broadcast_to(jnp.asarray(errors.velocity0, DTYPE), (*batch, 3))
    phi = jnp.broadcast_to(jnp.asarray(errors.attitude0, DTYPE), (*batch, 3))
    phi = phi + mounting_in(errors, dcm(env0["euler"]), batch)
    dth = delta_theta(dr, lat, rn, re)
    psi = phi - dth
    dv = dv_n + jnp.cross(dth, jnp.broadcast_to(vel, (*batch, 3)))
    full = (
        [dr[..., i] for i in range(3)]
        + [dv[..., i] for i in range(3)]
        + [psi[..., i] for i in range(3)]
    )
    full.append(jnp.zeros(batch, DTYPE))
    states = [full[i] for i in STATE_INDEX[vertical]]
    eps = jnp.broadcast_to(jnp.asarray(errors.gyro_bias, DTYPE), (*batch, 3))
    nab = jnp.broadcast_to(jnp.asarray(errors.accel_bias, DTYPE), (*batch, 3))
    b = jnp.broadcast_to(jnp.asarray(errors.baro_bias, DTYPE), batch)
    inputs = [eps[..., i] for i in range(3)] + [nab[..., i] for i in range(3)] + [b]
    extra = force_inputs_of(errors)
    for name in extra:
        size = FORCE_INPUTS[name]
        shape = (*batch, 3, 3) if size == 9 else (*batch, 3)
        k = jnp.broadcast_to(jnp.asarray(getattr(errors, name), DTYPE), shape)
        k = k.reshape((*batch, size))
        inputs += [k[..., i] for i in range(size)]
    z = jnp.stack(states + inputs, -1).reshape(-1, len(states) + len(inputs))
    return z * scales(earth, vertical, extra)[None, :]


def _batch_shape(errors: INSErrors):
    shapes = [
        jnp.shape(errors.gyro_bias)[:-1],
        jnp.shape(errors.accel_bias)[:-1],
        jnp.shape(errors.attitude0)[:-1],
        jnp.shape(errors.velocity0)[:-1],
        jnp.shape(errors.position0)[:-1],
        jnp.shape(errors.baro_bias),
    ]
    if errors.gyro_g_sensitivity is not None:
        shapes.append(jnp.shape(errors.gyro_g_sensitivity)[:-2])
    for name in ("gyro_g2_sensitivity", "mounting"):
        if getattr(errors, name) is not None:
            shapes.append(jnp.shape(getattr(errors, name))[:-1])
    return jnp.broadcast_shapes(*shapes)


def _core(errors, tparams, env_steps, env_out, earth, tau, static: _Static):
    """Pure propagation: errors (batched), per-interval env, output-time env -> NavErrors."""
    vertical, grid = static.vertical, static.grid
    batch = _batch_shape(errors)
    env0 = {k: v[0] for k, v in env_out.items()} if static.constant else env_out["initial"]
    z0 = initial_state(errors, env0, earth, vertical, batch)
    ms = augmented(env_steps, earth, vertical, tau, static.force_inputs)
    n = len(STATE_INDEX[vertical])
    # a uniform grid is only chosen for constant dynamics (see prepare)
    out = _linear.propagate_outputs(ms[0] if static.constant else ms, z0, tparams, grid, n)
    d = scales(earth, vertical)[:n]
    out = jnp.moveaxis(out / d, 0, 1)  # (b, T, n) SI
    full = (
        jnp.zeros((*out.shape[:-1], 10), DTYPE).at[..., jnp.array(STATE_INDEX[vertical])].set(out)
    )
    lat_o = env_out["lat"] if not static.constant else env_out["lat"][:1]
    alt_o = env_out["alt"] if not static.constant else env_out["alt"][:1]
    vel_o = env_out["vel"] if not static.constant else env_out["vel"][:1]
    euler_o = env_out["euler"] if not static.constant else env_out["euler"][:1]
    rn_o, re_o = earth.radii(lat_o, alt_o)
    if vertical == "none":  # the held true-frame vertical velocity error, in the psi form
        held = full[..., 0] * vel_o[..., 0] / rn_o + full[..., 1] * vel_o[..., 1] / re_o
        full = full.at[..., 5].set(held)
    dr, dv, psi = full[..., 0:3], full[..., 3:6], full[..., 6:9]
    dth = delta_theta(dr, lat_o, rn_o, re_o)
    phi = psi + dth
    if errors.mounting is not None:  # the vehicle's attitude error: the IMU's minus C mu
        c_mu = mounting_in(errors, dcm(euler_o), batch)
        phi = phi - c_mu.reshape((math.prod(batch), -1, 3))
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


def _core_fields(errors, tparams, env_steps, env_out, earth, tau, static: _Static) -> tuple:
    """:func:`_core`'s :class:`NavErrors` as the tuple of its fields (what a kept program,
    :mod:`inspro._programs`, can return)."""
    nav = _core(errors, tparams, env_steps, env_out, earth, tau, static)
    return tuple(getattr(nav, f.name) for f in dataclasses.fields(nav))


_core_fields_jit = jax.jit(_core_fields, static_argnames="static")


def prepare(errors, t, trajectory_or_latitude, vertical, attitude, earth, baro_time_constant):
    """Boundary checks and the arguments of the pure propagation (errors, time parameters,
    environments, Earth, tau, static choices)."""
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
    for name in ("gyro_bias", "accel_bias", "attitude0", "velocity0", "position0",
                 "gyro_g2_sensitivity", "mounting"):  # fmt: skip
        if getattr(errors, name) is None:
            continue
        shape = np.shape(getattr(errors, name))
        if len(shape) == 0 or shape[-1] != 3:
            raise ValueError(
                f"errors.{name} must have a last axis of length 3 (N, E, D or body x, y, z), got shape {shape}"
            )
    if errors.gyro_g_sensitivity is not None:
        shape = np.shape(errors.gyro_g_sensitivity)
        if shape[-2:] != (3, 3):
            raise ValueError(
                f"errors.gyro_g_sensitivity must end in a 3 x 3 matrix (gyro axis, specific-force axis) [rad/s per m/s^2], got shape {shape}"
            )
    _checks.check_finite_leaves(errors, "errors")
    t_np = _checks.check_time_grid(t)
    if isinstance(trajectory_or_latitude, Motion) and t_np is not None:
        trajectory_or_latitude.sample(np.atleast_1d(t_np)[-1:], earth)  # range check
    att_c = _checks.concrete(attitude)  # given numbers: NumPy (no conversion to compile)
    att = jnp.asarray(attitude, DTYPE) if att_c is None else att_c.astype(np.float64)
    if att.shape != (3,):
        raise ValueError(f"attitude must be (roll, pitch, heading) [rad], got shape {att.shape}")
    earth64 = _linear.as_f64(earth)
    env_steps, env_out, constant = env_arrays(trajectory_or_latitude, t_np, att, earth)
    grid, tparams = _linear.grid_for(t_np, np.shape(t))
    if t_np is None or not constant:  # traced times or time-varying dynamics: per interval
        grid = _linear.Grid(False, grid.n, 0, grid.scalar)
        tparams = (jnp.reshape(jnp.asarray(t, DTYPE), (grid.n,)),)
    static = _Static(vertical, grid, constant, force_inputs_of(errors))
    return (
        _linear.as_f64(errors),
        tparams,
        env_steps,
        env_out,
        earth64,
        np.asarray(baro_time_constant, np.float64),
        static,
    )


def propagate(
    errors: INSErrors,
    t,
    trajectory_or_latitude,
    *,
    vertical: Vertical = "none",
    attitude=(0.0, 0.0, 0.0),
    alignment: Literal["given", "self"] = "given",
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

    Examples:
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
        if isinstance(trajectory_or_latitude, Motion):
            start = trajectory_or_latitude.sample(np.zeros(1), earth)
            lat0, att0 = start["lat"][0], start["euler"][0]
        else:
            lat0, att0 = trajectory_or_latitude, attitude
        errors = align(errors, lat0, attitude=att0, earth=earth)
    args = prepare(errors, t, trajectory_or_latitude, vertical, attitude, earth, baro_time_constant)
    *arrays, static = args
    fields = _programs.call_jitted(  # the CLI keeps it (a repeat command skips tracing it)
        "local-level-propagate", _core_fields, _core_fields_jit, tuple(arrays), static=static
    )
    return NavErrors(*fields)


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

    The north gyro bias is not observable at rest and stays as a drift. The gyro errors at
    rest include the g- and g^2-sensitive terms at f_b = C^T (0, 0, -g). The alignment
    levels the IMU's own axes: with a mounting misalignment mu the vehicle's attitude error
    is the IMU's minus C mu. Returns ``errors`` with ``attitude0`` (the vehicle's) replaced
    (initial position and velocity errors are kept).
    """
    _checks.check_latitude(latitude)
    lat = jnp.asarray(latitude, DTYPE)
    lat_c = _checks.concrete(latitude)
    if lat_c is not None and abs(math.cos(float(lat_c))) < 1e-6:
        raise ValueError("self-alignment (gyrocompassing) is impossible at the poles")
    c = dcm(jnp.asarray(attitude, DTYPE))
    nab = jnp.einsum("ij,...j->...i", c, jnp.asarray(errors.accel_bias, DTYPE))
    g, w = earth.gravity_at(lat), earth.rate
    eps_b = jnp.asarray(errors.gyro_bias, DTYPE)
    f_b = c.T @ jnp.stack([0.0 * g, 0.0 * g, -g])
    if errors.gyro_g_sensitivity is not None:
        eps_b = eps_b + jnp.einsum("...ij,j->...i", jnp.asarray(errors.gyro_g_sensitivity), f_b)
    if errors.gyro_g2_sensitivity is not None:
        eps_b = eps_b + jnp.asarray(errors.gyro_g2_sensitivity, DTYPE) * f_b**2
    eps = jnp.einsum("ij,...j->...i", c, eps_b)
    phi_n = nab[..., 1] / g
    phi_e = -nab[..., 0] / g
    phi_d = eps[..., 1] / (w * jnp.cos(lat)) - jnp.tan(lat) * nab[..., 1] / g
    phi = jnp.stack([phi_n, phi_e, phi_d], -1)
    if errors.mounting is not None:
        phi = phi - jnp.einsum("ij,...j->...i", c, jnp.asarray(errors.mounting, DTYPE))
    return dataclasses.replace(errors, attitude0=phi)


# --- sensitivities --------------------------------------------------------------------------


def _zero_errors():
    z3 = jnp.zeros(3, DTYPE)
    return INSErrors(z3, z3, z3, z3, z3, jnp.zeros((), DTYPE), jnp.zeros((3, 3), DTYPE), z3, z3)


def sensitivity(
    t,
    trajectory_or_latitude,
    *,
    vertical: Vertical = "none",
    attitude=(0.0, 0.0, 0.0),
    baro_time_constant: float = 100.0,
    earth: Earth = WGS84,
    output: Literal["position", "velocity", "attitude"] = "position",
) -> INSErrors:
    """d output(t) / d source for every source, by ``jax.jacfwd`` through :func:`propagate`.

    Returns :class:`INSErrors` whose vector fields have shape ``t.shape + (3, 3)`` (output
    axis N/E/D, then source axis), ``gyro_g_sensitivity`` ``t.shape + (3, 3, 3)`` and
    ``baro_bias`` ``t.shape + (3,)`` (every source, the optional ones included). ``output`` is
    ``"position"``, ``"velocity"`` or ``"attitude"``.
    """
    if output not in ("position", "velocity", "attitude"):
        raise ValueError(f"output={output!r}; expected 'position', 'velocity' or 'attitude'")
    args = prepare(
        _zero_errors(), t, trajectory_or_latitude, vertical, attitude, earth, baro_time_constant
    )
    return _sens_jit(*args[1:-1], static=args[-1], output=output)


def _sens(tparams, env_steps, env_out, earth, tau, static, output):
    return jax.jacfwd(
        lambda e: getattr(_core(e, tparams, env_steps, env_out, earth, tau, static), output)
    )(_zero_errors())


_sens_jit = jax.jit(_sens, static_argnames=("static", "output"))


def stationary_response(
    errors: INSErrors,
    t,
    latitude,
    *,
    heading=0.0,
    vertical: Vertical = "none",
    baro_time_constant: float = 100.0,
    earth: Earth = WGS84,
    uniform: int | None = None,
) -> NavErrors:
    """Errors of a stationary, level vehicle at ``heading`` [rad]: :func:`propagate` as a pure
    function of ``t`` [s], ``latitude`` [rad], ``heading`` and ``earth``, all of which may be
    traced (differentiate through it with ``jax.jacfwd``; a traced ``t`` is propagated one
    interval at a time). Used by the sensitivities below and by the budget's 3D rows.

    ``uniform=n``: ``t`` is ``(t0, dt)`` (may be traced) and the output times are
    t0 + k dt, k < n: one transition and its powers instead of n of them (the budget's dense
    re-check).

    Jit-safe: yes (values are checked only when concrete)."""
    ensure_x64()
    if uniform is not None:
        if not (isinstance(uniform, int) and uniform >= 2):
            raise ValueError(f"uniform={uniform!r} must be an integer >= 2 (the number of times)")
        t0, dt = t
        # 0, 1, ..., n-1 s gives the static uniform grid of n times; (t0, dt) then place it
        errs, _unit, _env, _out, _earth, tau, static = prepare(
            errors, np.arange(uniform, dtype=float), 0.0, vertical, (0.0, 0.0, 0.0), WGS84,
            baro_time_constant,
        )  # fmt: skip
        tparams = (jnp.asarray(t0, DTYPE), jnp.asarray(dt, DTYPE))
    else:
        if np.ndim(t) > 1:
            raise ValueError("t must be a scalar or a 1-d grid")
        # the time grid and static choices (the Earth may be traced: it enters the env below)
        errs, tparams, _env, _out, _earth, tau, static = prepare(
            errors, t, 0.0, vertical, (0.0, 0.0, 0.0), WGS84, baro_time_constant
        )
    zero = jnp.zeros((), DTYPE)
    env = stationary_env(latitude, jnp.stack([zero, zero, jnp.asarray(heading, DTYPE)]))
    g = jnp.asarray(earth.gravity_at(jnp.asarray(latitude, DTYPE)), DTYPE)
    env["force"] = jnp.stack([0.0 * g, 0.0 * g, -g])[None]
    earth64 = jax.tree.map(lambda x: jnp.asarray(x, DTYPE), earth)
    return _core_jit(errs, tparams, env, env, earth64, tau, static=static)


def _stationary_fn(errors, t, vertical, baro_time_constant, earth):
    def position(lat, heading):
        return stationary_response(
            errors, t, lat, heading=heading, vertical=vertical,
            baro_time_constant=baro_time_constant, earth=earth,
        ).position  # fmt: skip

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
