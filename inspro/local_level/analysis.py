"""What the 3D model tells: modes, where the single channel holds, growth classes, and
the table behind ``inspro drift --model local-level``."""

from __future__ import annotations

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks, _growth, _linear, schuler
from .._config import DTYPE
from ..earth import WGS84, Earth
from .dynamics import VERTICAL, INSErrors, Vertical, augmented, rates, system_matrix
from .propagation import initial_state, prepare, propagate

#: :func:`system_matrix` compiled: given numbers, one program rather than each operation's own
_system_matrix = jax.jit(system_matrix, static_argnames="vertical")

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
    vertical: Vertical = "none",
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
    r, g, omega, rho = rates(lat, alt, vel, earth)
    force = jnp.cross(2 * omega + rho, vel) - jnp.stack([0.0 * g, 0.0 * g, g])
    f, _ = _system_matrix(
        lat, alt, vel, force, jnp.zeros(3, DTYPE), earth, vertical, baro_time_constant
    )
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
    psi_z0 -> phi_D. Float64 NumPy arrays for given numbers, JAX arrays for traced ones."""

    # given numbers, in NumPy (each operation in JAX would compile a program of its own)
    known = all(_checks.concrete(v) is not None for v in jax.tree.leaves(errors))
    xp = np if known else jnp

    def f(x):
        return xp.asarray(x, DTYPE)

    z = xp.zeros_like(
        f(errors.psi0)
        + f(errors.eps_a)
        + f(errors.eps_g)
        + f(errors.eps_gz)
        + f(errors.v0)
        + f(errors.psi_z0)
    )
    return INSErrors(
        gyro_bias=xp.stack([z, z - f(errors.eps_g), z - f(errors.eps_gz)], -1),
        accel_bias=xp.stack([z + f(errors.eps_a), z, z], -1),
        attitude0=xp.stack([z, z + f(errors.psi0), z + f(errors.psi_z0)], -1),
        velocity0=xp.stack([z + f(errors.v0), z, z], -1),
        position0=xp.stack([z, z, z], -1),
        baro_bias=z,
    )


#: How long the single channel holds [s]: within 10 % of the 3D model for 2 h (measured with
#: :func:`compare_models` at 30-60 deg: the initial tilt's response parts by 10 % first, at
#: 2.0-2.2 h, the gyro drift's at 3.0-3.1 h, every source's by 4.9 h; within 1 % only for
#: the first 0.6-0.8 h; tested in tests/test_local_level.py).
SINGLE_CHANNEL_VALID = 2 * 3600.0


def single_channel_note(duration: float) -> str | None:
    """What to say of a single-channel result over ``duration`` [s] (None within its range)."""
    if not duration > SINGLE_CHANNEL_VALID * (1 + 1e-9):
        return None
    return (
        f"single channel past {SINGLE_CHANNEL_VALID / 3600:g} h: the 3D model (Earth-rate "
        "coupling, Foucault, the 24 h mode) differs by more than 10 % here; "
        "--model local-level gives it"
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


@functools.partial(jax.jit, static_argnames="vertical")
def _growth_system(errors, env, earth, tau, vertical: Vertical):
    """(the augmented matrix (1, N, N), the scaled initial state (1, N)) of a stationary
    environment: one program (op by op each step compiled its own)."""
    m = augmented(env, earth, vertical, tau)
    return m, initial_state(errors, {k: v[0] for k, v in env.items()}, earth, vertical, ())


def growth(
    errors: INSErrors | str, latitude, *, vertical: Vertical = "none", earth: Earth = WGS84
) -> _growth.Growth:
    """Growth class of the horizontal position error caused by ``errors`` (stationary, level,
    heading north), or by one single-channel source (a name of
    :data:`inspro.schuler.SOURCES`, mapped by :func:`to_ins_errors`), derived algebraically
    from the system matrix (see :mod:`inspro._growth`); :func:`inspro.schuler.growth` takes
    the same two forms.

    Examples:
        >>> import numpy as np
        >>> from inspro import local_level, units
        >>> e_east = local_level.INSErrors(gyro_bias=np.array([0.0, 1e-7, 0.0]))
        >>> local_level.growth(e_east, 45 * units.DEG).label      # linear in the single channel
        'bounded'
    """
    if isinstance(errors, str):
        if errors not in schuler.SOURCES:
            raise ValueError(
                f"source={errors!r}; expected one of {', '.join(schuler.SOURCES)} or an INSErrors"
            )
        errors = to_ins_errors(schuler.ChannelErrors(**{errors: 1.0}))
    args = prepare(errors, 1.0, latitude, vertical, (0.0, 0.0, 0.0), earth, 100.0)
    errs, _tp, env, _eo, earth64, tau, _static = args
    m, z0 = (np.asarray(x)[0] for x in _growth_system(errs, env, earth64, tau, vertical))
    results = []
    for axis in (0, 1):
        c = np.zeros(m.shape[0])
        c[axis] = 1.0
        results.append(_growth.classify(m, c, z0))
    return _growth.Growth(
        degree=max(r.degree for r in results), exponential=any(r.exponential for r in results)
    )


def growth_kinds(
    latitude, *, vertical: Vertical = "none", earth: Earth = WGS84
) -> dict[str, _growth.Growth]:
    """:func:`growth` for every single-channel source: ``{source: Growth}`` (the 3D
    counterpart of :func:`inspro.schuler.growth_kinds`).

    Examples:
        >>> from inspro import local_level, units
        >>> local_level.growth_kinds(45 * units.DEG)["eps_g"].label   # linear in 1-D
        'bounded'
    """
    return {s: growth(s, latitude, vertical=vertical, earth=earth) for s in schuler.SOURCES}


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
    vertical: Vertical
    earth: Earth

    # The names both models' tables share (inspro.schuler.DriftTable has them too).
    @property
    def error(self) -> np.ndarray:
        """(sources, marks) the tabulated error of each source alone [m]: the horizontal."""
        return self.horizontal

    @property
    def max_error(self) -> np.ndarray:
        """(sources,) max horizontal error over the grid [m]."""
        return self.max_horizontal

    @property
    def total_error(self) -> np.ndarray:
        """(marks,) the horizontal error with all sources together [m]."""
        return self.total_horizontal

    @property
    def total_max_error(self) -> float:
        """max total horizontal error over the grid [m]."""
        return self.total_max_horizontal


def drift_table(
    errors: schuler.ChannelErrors,
    duration: float,
    latitude,
    *,
    step: float = 10.0,
    marks=None,
    vertical: Vertical = "none",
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
    grid = propagate(e3, t, latitude, vertical=vertical, earth=earth)
    idx = _linear.grid_indices(t, marks)
    if idx is not None:  # the marks are grid points: read them off
        pos = np.asarray(grid.position)[:, idx]
        hor = np.asarray(grid.horizontal)[:, idx]
    else:
        at = propagate(e3, marks, latitude, vertical=vertical, earth=earth)
        pos = np.asarray(at.position)
        hor = np.asarray(at.horizontal)
    gmax = np.max(np.asarray(grid.horizontal), axis=1)
    kinds = tuple(growth(s, latitude, vertical=vertical, earth=earth) for s in names)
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
