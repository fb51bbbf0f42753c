"""What the single channel's errors do: growth classes, the per-source breakdown and the
drift table (:mod:`inspro.schuler`)."""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks, _growth, _linear
from .._config import DTYPE
from ..earth import WGS84, Earth
from .channel import (
    OUTPUTS,
    SOURCES,
    ChannelErrors,
    ChannelState,
    Output,
    propagate,
    scaled_initial_state,
    scaled_matrix,
)

# --- growth classification ------------------------------------------------------------------


def growth(
    source: str | ChannelErrors, latitude, earth: Earth = WGS84, *, output: Output = "position"
) -> _growth.Growth:
    """Growth class of ``output``'s response to one source (a name of :data:`SOURCES`) or to
    a set of errors (:class:`ChannelErrors`, scalar fields), derived from the system matrix;
    :func:`inspro.local_level.growth` takes the same two forms.

    The degree of the secular (polynomial) part of the response is found algebraically
    (see :mod:`inspro._growth`): 0 bounded ("first kind" in the lecture notes), 1 linear
    ("second kind"), 2 quadratic ("third kind").

    Examples:
        >>> from inspro import schuler, units
        >>> print("; ".join(str(schuler.growth(s, 45 * units.DEG)) for s in ("psi0", "eps_g", "eps_gz")))
        bounded (first kind); linear (second kind); quadratic (third kind)
    """
    if isinstance(source, ChannelErrors):
        _checks.check_finite_leaves(source, "errors")
        errors, unit_excitation = source, False
    elif source in SOURCES:
        errors = ChannelErrors(**{s: (1.0 if s == source else 0.0) for s in SOURCES})
        unit_excitation = True
    else:
        raise ValueError(
            f"source={source!r}; expected one of {', '.join(SOURCES)} or a ChannelErrors"
        )
    if output not in OUTPUTS:
        raise ValueError(f"output={output!r}; expected one of {', '.join(OUTPUTS)}")
    _checks.check_latitude(latitude)
    m = _scaled_matrix_np(latitude, earth)
    if unit_excitation:  # unit excitation in scaled coordinates
        z0 = np.zeros(7)
        z0[_STATE_INDEX[str(source)]] = 1.0
    else:
        z0 = np.asarray(scaled_initial_state(_linear.as_f64(errors), _linear.as_f64(earth), ()))[0]
    return _growth.classify(m, np.eye(7)[OUTPUTS.index(output)], z0)


#: Where each source enters the scaled augmented state (x, v, psi, psi_z, a, gg, gz).
_STATE_INDEX = {"v0": 1, "psi0": 2, "psi_z0": 3, "eps_a": 4, "eps_g": 5, "eps_gz": 6}


def _scaled_matrix_np(latitude, earth: Earth) -> np.ndarray:
    """:func:`scaled_matrix` as a NumPy array, built on the host (no device dispatch)."""
    with jax.default_device(jax.devices("cpu")[0]), jax.ensure_compile_time_eval():
        return np.asarray(scaled_matrix(jnp.asarray(latitude, DTYPE), _linear.as_f64(earth)))


def growth_kinds(
    latitude, earth: Earth = WGS84, *, output: Output = "position"
) -> dict[str, _growth.Growth]:
    """:func:`growth` for every source: ``{source: Growth}`` (one system matrix for all)."""
    if output not in OUTPUTS:
        raise ValueError(f"output={output!r}; expected one of {', '.join(OUTPUTS)}")
    _checks.check_latitude(latitude)
    m, c = _scaled_matrix_np(latitude, earth), np.eye(7)[OUTPUTS.index(output)]
    return {s: _growth.classify(m, c, np.eye(7)[_STATE_INDEX[s]]) for s in SOURCES}


# --- per-source breakdown -------------------------------------------------------------------


def _split(errors: ChannelErrors, total: bool = False) -> tuple[list[str], ChannelErrors]:
    """One batch row per non-zero source (scalar errors only), then (``total``) all of them."""
    values = {s: float(np.asarray(getattr(errors, s))) for s in SOURCES}
    active = [s for s in SOURCES if values[s] != 0.0]
    cols = active + ([None] if total else [])
    rows = {s: np.array([values[s] if a in (s, None) else 0.0 for a in cols]) for s in SOURCES}
    return active, ChannelErrors(**rows)


def contributions(
    errors: ChannelErrors, t, latitude, earth: Earth = WGS84
) -> dict[str, ChannelState]:
    """Response to each non-zero source alone (one batched propagation): ``{source: state}``.

    ``errors`` must have scalar fields. By linearity the states add up to the response to
    all sources together.
    """
    for s in SOURCES:
        if np.ndim(getattr(errors, s)) != 0:
            raise ValueError(
                f"contributions needs scalar error sources; errors.{s} has shape {np.shape(getattr(errors, s))}"
            )
    _checks.check_finite_leaves(errors, "errors")
    active, rows = _split(errors)
    if not active:
        return {}
    states = propagate(rows, t, latitude, earth)
    return {s: jax.tree.map(lambda f, i=i: f[i], states) for i, s in enumerate(active)}


@dataclasses.dataclass(frozen=True)
class DriftTable:
    """Position error per source at chosen marks: what ``inspro drift`` prints.

    Attributes:
        sources: names of the non-zero sources (rows).
        values: each source's value [SI].
        growth: each source's :class:`~inspro._growth.Growth`.
        marks: times of the columns [s].
        position: (len(sources), len(marks)) position error [m] of each source alone.
        max_abs: (len(sources),) max |position error| over the whole grid [m].
        total: (len(marks),) position error with all sources together [m].
        total_max_abs: max |total| over the grid [m].
        rss: (len(marks),) root-sum-square of the per-source errors [m].
        latitude: [rad]. duration: [s]. step: [s].
        earth: the Earth constants used.
    """

    sources: tuple[str, ...]
    values: tuple[float, ...]
    growth: tuple[_growth.Growth, ...]
    marks: np.ndarray
    position: np.ndarray
    max_abs: np.ndarray
    total: np.ndarray
    total_max_abs: float
    rss: np.ndarray
    latitude: float
    duration: float
    step: float
    earth: Earth

    # The names both models' tables share (inspro.local_level.DriftTable has them too).
    @property
    def error(self) -> np.ndarray:
        """(sources, marks) the tabulated error of each source alone [m]: the position."""
        return self.position

    @property
    def max_error(self) -> np.ndarray:
        """(sources,) max |error| over the grid [m]."""
        return self.max_abs

    @property
    def total_error(self) -> np.ndarray:
        """(marks,) the error with all sources together [m]."""
        return self.total

    @property
    def total_max_error(self) -> float:
        """max |total error| over the grid [m]."""
        return self.total_max_abs


_HOURS = (1.0, 2, 4, 6, 8, 12, 24, 48, 72)
_MARK_CANDIDATES = np.array([10, 20, 30, 60, 120, 300, 600, 900, 1800] + [3600 * h for h in _HOURS])


def default_marks(duration: float, count: int = 6) -> np.ndarray:
    """Round times [s] up to ``duration`` for a table: the last ``count - 1`` of 10, 20, 30 s,
    1, 2, 5, 10, 15, 30 min, 1, 2, 4, 6, 8, 12, 24, 48, 72 h that fit, and ``duration``."""
    marks = _MARK_CANDIDATES[_MARK_CANDIDATES < duration][-(count - 1) :]
    return np.append(marks, duration)


def time_grid(duration: float, step: float) -> np.ndarray:
    """0, step, 2 step, ... and ``duration`` itself [s]."""
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration={duration!r} s must be a finite positive number")
    if not (math.isfinite(step) and 0 < step <= duration):
        raise ValueError(
            f"step={step!r} s must be positive and at most the duration ({duration!r} s)"
        )
    n = math.floor(duration / step * (1 + 1e-12))
    t = step * np.arange(n + 1)
    if duration - t[-1] > 1e-9 * step:
        t = np.append(t, duration)
    return t


def drift_table(
    errors: ChannelErrors,
    duration: float,
    latitude,
    *,
    step: float = 10.0,
    marks=None,
    earth: Earth = WGS84,
) -> DriftTable:
    """Per-source and total position error at ``marks`` (default :func:`default_marks`).

    Args:
        errors: scalar error sources (SI).
        duration: mission length [s].
        latitude: [rad].
        step: grid step [s] for the maxima (the values at the marks are exact whatever it is).
        marks: column times [s], increasing, within (0, duration].
        earth: Earth constants.
    """
    t = time_grid(duration, step)
    marks = default_marks(duration) if marks is None else np.asarray(marks, dtype=float)
    _checks.check_time_grid(marks, "marks")
    if marks[-1] > duration:
        raise ValueError(f"marks end at {marks[-1]!r} s, after the duration {duration!r} s")
    _checks.check_finite_leaves(errors, "errors")
    sources, batch = _split(errors, total=True)  # each source alone, then all together
    grid_pos = np.asarray(propagate(batch, t, latitude, earth).position)
    idx = _linear.grid_indices(t, marks)
    if idx is not None:  # the marks are grid points: read them off
        mark_pos = grid_pos[:, idx]
    else:
        mark_pos = np.asarray(propagate(batch, marks, latitude, earth).position)
    pos, total = mark_pos[:-1], mark_pos[-1]
    kinds = growth_kinds(latitude, earth)
    return DriftTable(
        sources=tuple(sources),
        values=tuple(float(np.asarray(getattr(errors, s))) for s in sources),
        growth=tuple(kinds[s] for s in sources),
        marks=marks,
        position=pos,
        max_abs=np.max(np.abs(grid_pos[:-1]), axis=1) if sources else np.zeros(0),
        total=total,
        total_max_abs=float(np.max(np.abs(grid_pos[-1]))),
        rss=np.sqrt(np.sum(pos**2, axis=0)),
        latitude=float(latitude),
        duration=float(duration),
        step=float(step),
        earth=earth,
    )
