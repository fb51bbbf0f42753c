"""The single channel's model: its sources and states, F, the exact propagation, the
closed forms and the sensitivities by autodiff (:mod:`inspro.schuler`)."""

from __future__ import annotations

from typing import Literal

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from .. import _checks, _linear
from .. import sources as registry
from .._config import DTYPE, ensure_x64
from .._pytree import pytree_dataclass
from ..earth import WGS84, Earth

#: Names of the error sources, in the order of :class:`ChannelErrors`' fields.
SOURCES = tuple(c.key for c in registry.CHANNEL)

#: Human-readable description and SI unit of each source.
SOURCE_INFO = {c.key: (c.label, c.si_unit) for c in registry.CHANNEL}

#: Engineering unit each source is shown in (tables, CLI, budget reports).
DISPLAY_UNITS = {c.key: c.unit for c in registry.CHANNEL}

#: What a single-channel sensitivity or growth class can be taken of.
Output = Literal["position", "velocity", "tilt", "azimuth"]
OUTPUTS: tuple[Output, ...] = ("position", "velocity", "tilt", "azimuth")


@pytree_dataclass
class ChannelErrors:
    """Error sources of one Schuler channel, SI units (a JAX pytree).

    Each field is a scalar or an array; fields of different shapes broadcast against each
    other, so a batch of bias sets is one ``ChannelErrors`` with array fields (or use
    ``jax.vmap``).

    Attributes:
        psi0: initial platform tilt [rad].
        eps_a: accelerometer bias [m/s^2].
        eps_g: level (east) gyro drift, the platform's drift rate [rad/s].
        eps_gz: vertical (azimuth) gyro drift [rad/s].
        v0: initial velocity error [m/s].
        psi_z0: initial azimuth error [rad].

    Examples:
        >>> from inspro import units
        >>> from inspro.schuler import ChannelErrors
        >>> e = ChannelErrors(eps_g=0.01 * units.DEG_PER_HOUR, eps_a=50 * units.MICRO_G)
        >>> e.psi0
        0.0
    """

    psi0: ArrayLike = 0.0
    eps_a: ArrayLike = 0.0
    eps_g: ArrayLike = 0.0
    eps_gz: ArrayLike = 0.0
    v0: ArrayLike = 0.0
    psi_z0: ArrayLike = 0.0


@pytree_dataclass
class ChannelState:
    """Navigation errors of one channel on a time grid (a JAX pytree).

    Attributes:
        position: position error x [m].
        velocity: velocity error v [m/s].
        tilt: platform tilt psi [rad].
        azimuth: azimuth error psi_z [rad].

    Each field has shape ``batch_shape + t.shape`` (``batch_shape`` that of the error
    sources' broadcast fields).
    """

    position: jax.Array
    velocity: jax.Array
    tilt: jax.Array
    azimuth: jax.Array

    @property
    def horizontal(self) -> jax.Array:
        """|position| [m]: the channel's horizontal error (as ``NavErrors.horizontal``)."""
        return jnp.abs(self.position)


# --- the model ------------------------------------------------------------------------------


def system_matrices(latitude, earth: Earth = WGS84):
    """State-space form x' = A x + B u of the channel, in SI units.

    Args:
        latitude: geodetic latitude [rad].
        earth: Earth constants.

    Returns:
        ``(A, B)``: ``A`` (4, 4) for the state (x [m], v [m/s], psi [rad], psi_z [rad]),
        ``B`` (4, 3) for the constant inputs (eps_a [m/s^2], eps_g [rad/s], eps_gz [rad/s]).
    """
    ensure_x64()
    g, r = earth.gravity, earth.radius
    c = earth.rate * jnp.cos(latitude)
    z = jnp.zeros((), DTYPE)
    one = jnp.ones((), DTYPE)
    a = jnp.array(
        [
            [z, one, z, z],
            [z, z, g * one, z],
            [z, -one / r, z, c],
            [z, z, z, z],
        ]
    )
    b = jnp.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=DTYPE)
    return a, b


def scaled_matrix(latitude, earth: Earth):
    """Augmented 7x7 matrix in scaled coordinates (all entries O(w0) or O(Omega))."""
    w = earth.schuler_frequency
    c = earth.rate * jnp.cos(latitude)
    m = jnp.zeros((7, 7), DTYPE)
    m = m.at[0, 1].set(w)  # xs' = w vs
    m = m.at[1, 2].set(w)  # vs' = w psi + w a
    m = m.at[1, 4].set(w)
    m = m.at[2, 1].set(-w)  # psi' = -w vs + c psi_z + w gg
    m = m.at[2, 3].set(c)
    m = m.at[2, 5].set(w)
    m = m.at[3, 6].set(w)  # psi_z' = w gz
    return m


def scaled_initial_state(errors: ChannelErrors, earth: Earth, batch: tuple[int, ...]):
    """(prod(batch), 7) scaled initial augmented states."""
    w = earth.schuler_frequency
    r = earth.radius
    cols = [
        jnp.zeros(batch, DTYPE),
        errors.v0 / (r * w),
        errors.psi0,
        errors.psi_z0,
        errors.eps_a / earth.gravity,
        errors.eps_g / w,
        errors.eps_gz / w,
    ]
    cols = [jnp.broadcast_to(jnp.asarray(col, DTYPE), batch).reshape(-1) for col in cols]
    return jnp.stack(cols, axis=-1)


def _unscale(out, earth: Earth, batch: tuple[int, ...], t_shape: tuple[int, ...]):
    """(n, b, 4) scaled outputs -> ChannelState with fields of shape batch + t_shape."""
    w = earth.schuler_frequency
    r = earth.radius
    out = jnp.moveaxis(out, 0, 1)  # (b, n, 4)
    shape = batch + t_shape
    return ChannelState(
        position=(r * out[..., 0]).reshape(shape),
        velocity=(r * w * out[..., 1]).reshape(shape),
        tilt=out[..., 2].reshape(shape),
        azimuth=out[..., 3].reshape(shape),
    )


def _propagate_core(
    errors: ChannelErrors, tparams: tuple, latitude, earth: Earth, grid: _linear.Grid
):
    batch = jnp.broadcast_shapes(*(jnp.shape(leaf) for leaf in jax.tree.leaves(errors)))
    z0 = scaled_initial_state(errors, earth, batch)
    m = scaled_matrix(latitude, earth)
    out = _linear.propagate_outputs(m, z0, tparams, grid, 4)
    return _unscale(out, earth, batch, () if grid.scalar else (grid.n,))


_propagate_jit = jax.jit(_propagate_core, static_argnames="grid")
_as_f64 = _linear.as_f64


def _prepare(errors, t, latitude, earth):
    """Boundary checks and normalisation shared by the public functions."""
    ensure_x64()
    if not isinstance(errors, ChannelErrors):
        raise ValueError(
            f"errors must be an inspro.schuler.ChannelErrors, got {type(errors).__name__}"
        )
    _checks.check_earth(earth)
    _checks.check_finite_leaves(errors, "errors")
    _checks.check_latitude(latitude)
    t_np = _checks.check_time_grid(t)
    grid, tparams = _linear.grid_for(t_np, np.shape(t))
    if t_np is None:  # traced times: keep them traced (e.g. d/d duration)
        tparams = (jnp.reshape(jnp.asarray(t, DTYPE), (grid.n,)),)
    return _as_f64(errors), grid, tparams, _as_f64(latitude), _as_f64(earth)


def propagate(errors: ChannelErrors, t, latitude, earth: Earth = WGS84) -> ChannelState:
    """Propagate the channel errors by exact zero-order-hold transitions (jit, ``lax.scan``).

    The augmented system z = (x, v, psi, psi_z, eps_a, eps_g, eps_gz), z' = M z, is advanced
    over each interval by exp(M dt): exact for any step, so a 600 s grid gives the same
    numbers as a 1 s grid at the common times. A uniform grid uses precomputed powers of the
    one-step transition in blocks (a ``lax.scan`` over blocks); a non-uniform grid one
    transition per interval.

    Args:
        errors: the error sources (SI); array fields broadcast to a batch.
        t: output times [s], a scalar or a strictly increasing 1-d grid with ``t[0] >= 0``
            (non-uniform allowed). The errors start at t = 0.
        latitude: [rad], in [-pi/2, pi/2].
        earth: Earth constants.

    Returns:
        :class:`ChannelState`, each field of shape ``batch_shape + t.shape``.

    Raises:
        ValueError: bad type, non-finite source, latitude out of range, bad time grid.
            Values are checked only when concrete; under a caller's ``jit``/``vmap``/``grad``
            only shapes are (tracers have no values to check).

    Jit-safe: yes (pure JAX; differentiable in the errors, ``latitude``, ``earth`` and, for a
    traced ``t``, the times).

    Examples:
        >>> import numpy as np
        >>> from inspro import units, schuler
        >>> t = np.arange(0.0, 4 * units.HOUR + 1, 60.0)
        >>> s = schuler.propagate(schuler.ChannelErrors(eps_g=0.01 * units.DEG_PER_HOUR),
        ...                       t, 45 * units.DEG)
        >>> round(float(s.position[-1]) / units.NMI, 2)  # R eps (t - sin(w0 t)/w0): ~0.6 nmi/h
        2.52
    """
    errors, grid, tparams, lat, earth = _prepare(errors, t, latitude, earth)
    return _propagate_jit(errors, tparams, lat, earth, grid=grid)


# --- closed forms ---------------------------------------------------------------------------


def _one_minus_cos(x):
    return 2.0 * jnp.sin(0.5 * x) ** 2


def _x_minus_sin(x):
    """x - sin(x) without cancellation for small x."""
    small = jnp.abs(x) < 1e-2
    xs = jnp.where(small, x, 0.0)
    series = xs**3 / 6 - xs**5 / 120 + xs**7 / 5040
    return jnp.where(small, series, x - jnp.sin(x))


def _half_x2_minus_one_minus_cos(x):
    """x^2/2 - (1 - cos x) without cancellation for small x."""
    small = jnp.abs(x) < 1e-2
    xs = jnp.where(small, x, 0.0)
    series = xs**4 / 24 - xs**6 / 720 + xs**8 / 40320
    return jnp.where(small, series, 0.5 * x**2 - _one_minus_cos(x))


def closed_form(errors: ChannelErrors, t, latitude, earth: Earth = WGS84) -> ChannelState:
    """The lecture notes' closed-form responses, summed over the sources (superposition).

    Arguments and result as :func:`propagate`. Per source (w0 = sqrt(g/R), c = Omega cos lat):

    | source | position [m] | velocity [m/s] | tilt [rad] | azimuth |
    |---|---|---|---|---|
    | psi0 | R psi0 (1 - cos w0t) | R w0 psi0 sin w0t | psi0 cos w0t | 0 |
    | eps_a | eps_a (1 - cos w0t) / w0^2 | eps_a sin(w0t) / w0 | -eps_a/g (1 - cos w0t) | 0 |
    | eps_g | R eps_g (t - sin(w0t)/w0) | R eps_g (1 - cos w0t) | eps_g sin(w0t) / w0 | 0 |
    | eps_gz | R c eps_gz (t^2/2 - (1-cos)/w0^2) | R c eps_gz (t - s/w0) | c eps_gz (1-cos)/w0^2 | eps_gz t |
    | v0 | v0 sin(w0t) / w0 | v0 cos w0t | -v0 sin(w0t) / (R w0) | 0 |
    | psi_z0 | R c psi_z0 (t - sin(w0t)/w0) | R c psi_z0 (1-cos) | c psi_z0 sin(w0t) / w0 | psi_z0 |
    """
    errors, _grid, _tp, lat, earth = _prepare(errors, t, latitude, earth)
    return _closed_form_jit(errors, jnp.asarray(t, DTYPE), lat, earth)


def _closed_form_core(errors: ChannelErrors, t, lat, earth: Earth) -> ChannelState:
    g, r = earth.gravity, earth.radius
    w = earth.schuler_frequency
    c = earth.rate * jnp.cos(lat)
    e = jax.tree.map(lambda leaf: jnp.reshape(leaf, jnp.shape(leaf) + (1,) * t.ndim), errors)
    x = w * t
    s, co = jnp.sin(x), jnp.cos(x)
    omc = _one_minus_cos(x)
    xms = _x_minus_sin(x) / w  # t - sin(w t)/w
    quad = _half_x2_minus_one_minus_cos(x) / w**2  # t^2/2 - (1 - cos w t)/w^2
    position = (
        r * e.psi0 * omc
        + e.eps_a * omc / w**2
        + r * e.eps_g * xms
        + r * c * e.eps_gz * quad
        + e.v0 * s / w
        + r * c * e.psi_z0 * xms
    )
    velocity = (
        r * w * e.psi0 * s
        + e.eps_a * s / w
        + r * e.eps_g * omc
        + r * c * e.eps_gz * xms
        + e.v0 * co
        + r * c * e.psi_z0 * omc
    )
    tilt = (
        e.psi0 * co
        - e.eps_a / g * omc
        + e.eps_g * s / w
        + c * e.eps_gz * omc / w**2
        - e.v0 * s / (r * w)
        + c * e.psi_z0 * s / w
    )
    azimuth = e.eps_gz * t + e.psi_z0 * jnp.ones_like(t)
    batch = jnp.broadcast_shapes(*(jnp.shape(leaf) for leaf in jax.tree.leaves(errors)))
    shape = batch + t.shape
    return ChannelState(*(jnp.broadcast_to(f, shape) for f in (position, velocity, tilt, azimuth)))


#: one compiled program per shape (op by op, a closed form is ~60 small programs to compile)
_closed_form_jit = jax.jit(_closed_form_core)


# --- sensitivities (autodiff) ---------------------------------------------------------------


def _zero_errors() -> ChannelErrors:
    return ChannelErrors(*(jnp.zeros((), DTYPE) for _ in SOURCES))


def _sensitivity_core(tparams, latitude, earth, grid: _linear.Grid, output: Output):
    def out(errors):
        return getattr(_propagate_core(errors, tparams, latitude, earth, grid), output)

    return jax.jacfwd(out)(_zero_errors())


_sensitivity_jit = jax.jit(_sensitivity_core, static_argnames=("grid", "output"))


def sensitivity(t, latitude, earth: Earth = WGS84, *, output: Output = "position") -> ChannelErrors:
    """d output(t) / d source for every source, by forward-mode autodiff through :func:`propagate`.

    The model is linear, so these are also the unit responses: ``output(t) = sum over
    sources of sensitivity.source * errors.source``.

    Args:
        t: output times [s] (as in :func:`propagate`).
        latitude: [rad].
        earth: Earth constants.
        output: ``"position"`` (default), ``"velocity"``, ``"tilt"`` or ``"azimuth"``.

    Returns:
        :class:`ChannelErrors` whose fields are arrays of ``t``'s shape, in output unit per
        source unit (e.g. position: m/rad for psi0, s^2 for eps_a, m s/rad for eps_g).

    Examples:
        >>> from inspro import units, schuler
        >>> s = schuler.sensitivity(1 * units.HOUR, 45 * units.DEG)
        >>> round(float(s.eps_g) * 0.01 * units.DEG_PER_HOUR / units.NMI, 3)   # nmi after 1 h
        0.732
    """
    if output not in OUTPUTS:
        raise ValueError(f"output={output!r}; expected one of {', '.join(OUTPUTS)}")
    _errors, grid, tparams, lat, earth = _prepare(_zero_errors(), t, latitude, earth)
    return _sensitivity_jit(tparams, lat, earth, grid=grid, output=output)


def latitude_sensitivity(errors: ChannelErrors, t, latitude, earth: Earth = WGS84):
    """d position(t) / d latitude [m/rad], by autodiff (only the Earth-rate terms depend on it).

    Arguments as :func:`propagate`; returns an array of shape ``batch_shape + t.shape``.
    """
    errors, grid, tparams, lat, earth = _prepare(errors, t, latitude, earth)
    return jax.jacfwd(lambda la: _propagate_jit(errors, tparams, la, earth, grid=grid).position)(
        lat
    )


def duration_sensitivity(errors: ChannelErrors, duration, latitude, earth: Earth = WGS84):
    """d position(T) / d T [m/s] at mission duration T [s], by autodiff through the propagator.

    Physically this is the velocity error at T (x' = v); computing it by differentiating the
    exact transition exp(M T) checks the propagator's time dependence. ``duration`` must be a
    scalar.
    """
    if np.ndim(duration) != 0:
        raise ValueError(f"duration must be a scalar [s], got shape {np.shape(duration)}")
    errors, grid, _tp, lat, earth = _prepare(errors, duration, latitude, earth)

    def position(tt):
        return _propagate_jit(errors, (jnp.reshape(tt, (1,)),), lat, earth, grid=grid).position

    return jax.jacfwd(position)(jnp.asarray(duration, DTYPE))
