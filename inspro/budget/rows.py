"""The constraint rows of a budget: sensitivities of the position error to each budget
source, as JAX functions of the mission (differentiable in latitude and duration), and the
exact rows of noise terms from a covariance analysis."""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np

from .. import _checks, _programs, local_level, schuler
from .. import sources as registry
from .._config import DTYPE
from .._linear import as_f64
from ..earth import Earth
from .specs import Mission, Requirement, budget_sources


def alignment_map(mission_alignment: str, latitude, earth: Earth):
    """((6, n_budget) matrix, budget source names): model sources = map @ budget sources
    (levelling: psi0 = -eps_a / g; gyrocompassing: psi_z0 = -eps_g / (Omega cos lat))."""
    budget = budget_sources(mission_alignment)
    rows = []
    for s in schuler.SOURCES:
        row = [jnp.asarray(1.0 if b == s else 0.0, DTYPE) for b in budget]
        if s == "psi0" and mission_alignment in ("levelled", "self"):
            row = [
                jnp.asarray(-1.0 / earth.gravity if b == "eps_a" else 0.0, DTYPE) for b in budget
            ]
        if s == "psi_z0" and mission_alignment == "self":
            c = earth.rate * jnp.cos(latitude)
            row = [(-1.0 / c if b == "eps_g" else jnp.asarray(0.0, DTYPE)) for b in budget]
        rows.append(jnp.stack(row))
    return jnp.stack(rows), tuple(budget)


def constraint_times(mission: Mission, requirement: Requirement, duration):
    """The mission's ``points`` uniform constraint times [s], from the requirement's start
    (or duration / points) to ``duration`` [s] (a JAX value: the times move with it)."""
    start = requirement.start(float(mission.duration))
    known = _checks.concrete(duration)  # a number: NumPy (no small programs to compile)
    xp, duration = (jnp, duration) if known is None else (np, known.astype(np.float64))
    first = xp.maximum(start, duration / mission.points)
    return first + (duration - first) * xp.linspace(0.0, 1.0, mission.points)


def sensitivity_rows(mission: Mission, requirement: Requirement, latitude, duration):
    """(T,) constraint times [s] and (T, n_budget) position sensitivities [m per SI unit],
    differentiable in ``latitude`` [rad] and ``duration`` [s]."""
    t = constraint_times(mission, requirement, duration)
    return t, rows_at(mission, t, latitude, statistical=requirement.k is not None)


def rows_at(mission: Mission, t, latitude, *, statistical: bool, uniform: bool = False):
    """(T, n_budget) sensitivities of the mission's model at the times ``t`` [s], one column
    per budget source (:func:`budget_sources`): the single channel's signed position
    sensitivities, or the 3D model's horizontal ones (see :func:`_rows_local_level`).
    ``uniform``: ``t`` is a concrete uniform grid (the 3D rows then take one transition and
    its powers instead of one per interval)."""
    earth = as_f64(mission.earth)  # NumPy float64 (a transfer, not a small program each)
    lat = as_f64(latitude)
    names = budget_sources(mission.alignment)
    if mission.model == "local-level":
        if uniform:
            flat = np.asarray(t, dtype=float)
            span = (  # 0-d NumPy arrays: a NumPy scalar would compile a small conversion
                np.asarray(flat[0]),
                np.asarray((flat[-1] - flat[0]) / (len(flat) - 1)),
            )
            t_arg: object = span
            n_uniform: int | None = len(flat)
        else:
            t_arg, n_uniform = jnp.asarray(t, DTYPE), None
        align = mission.alignment
        return _programs.call(
            "budget-rows",
            functools.partial(_rows_local_level, alignment=align, statistical=statistical,
                              names=names, uniform=n_uniform),
            repr((align, statistical, names, n_uniform)),
            (t_arg, lat, earth),
            lambda: _rows_jit(t_arg, lat, earth, align, statistical, names, uniform=n_uniform),
        )  # fmt: skip
    return _rows_single_jit(jnp.asarray(t, DTYPE), lat, earth, mission.alignment)


def _rows_single_channel(t, latitude, earth, alignment: str):
    # traced times: one exact transition per interval, differentiable in t and latitude
    sens = schuler.sensitivity(t, latitude, earth)
    s_model = jnp.stack([getattr(sens, s) for s in schuler.SOURCES], axis=1)  # (T, 6)
    amap, _ = alignment_map(alignment, latitude, earth)
    return s_model @ amap


_rows_single_jit = jax.jit(_rows_single_channel, static_argnames=("alignment",))


#: 3D meaning of each budget source: the INSErrors field and the axes one spec applies to
#: (body = NED for the level, north-pointing vehicle). A spec is per axis: "eps_g" is the
#: sigma (or bound) of each level gyro, "psi0" of each initial tilt.
SOURCES_3D = {c.key: (c.field_3d, c.axes_3d) for c in registry.CHANNEL}
_FIELD_OFFSET = {"gyro_bias": 0, "accel_bias": 3, "attitude0": 6, "velocity0": 9}


def _rows_local_level(
    t, latitude, earth, alignment: str, statistical: bool, names: tuple, uniform=None
):
    """(T, n_budget) horizontal sensitivities of the 3D model, one column per budget source.

    Each axis j of a source has the horizontal sensitivity h_j = |d (N, E) / d e_j|: the
    response to a unit error, the model being linear (one batched exact propagation of the
    12 unit errors, alignment included: levelling sets the tilts from the accelerometers,
    gyrocompassing the heading from the east gyro, :func:`local_level.align`).
    The axes share one spec, so a source's row is sqrt(sum_j h_j^2) (statistical: the DRMS of
    independent axes) or sum_j h_j (worst case: the triangle inequality)."""
    # the error is linear in the sources: propagate the 12 unit errors as one batch
    eye = jnp.eye(12, dtype=DTYPE)
    e = local_level.INSErrors(
        eye[:, 0:3], eye[:, 3:6], eye[:, 6:9], eye[:, 9:12], jnp.zeros((12, 3), DTYPE),
        jnp.zeros((12,), DTYPE),
    )  # fmt: skip
    if alignment in ("levelled", "self"):
        a = jnp.asarray(local_level.align(e, latitude, earth=earth).attitude0)
        if alignment == "levelled":  # levelling only: the heading error stays given
            a = a.at[:, 2].set(eye[:, 8])
        e = dataclasses.replace(e, attitude0=a)
    pos = local_level.stationary_response(e, t, latitude, earth=earth, uniform=uniform).position
    jac = jnp.moveaxis(pos[..., :2], 0, -1)  # (T, 2, 12)
    h2 = jac[:, 0] ** 2 + jac[:, 1] ** 2
    cols = []
    for name in names:
        field, axes = SOURCES_3D[name]
        sel = h2[:, [_FIELD_OFFSET[field] + a for a in axes]]
        if statistical:
            cols.append(jnp.sqrt(jnp.sum(sel, axis=1) + 1e-300))
        else:
            cols.append(jnp.sum(jnp.sqrt(sel + 1e-300), axis=1))
    return jnp.stack(cols, axis=1)


_rows_jit = jax.jit(
    _rows_local_level, static_argnames=("alignment", "statistical", "names", "uniform")
)

# --- noise terms from the covariance analysis -------------------------------------------------

#: Covariance source groups with a single spec each, and the SensorSpec field that scales them.
NOISE_GROUPS = {
    registry.of_field(t, f).label: (t, f)
    for f in ("random_walk", "rate_random_walk", "instability", "bias")
    for t in ("gyro", "accel")
}


def covariance_sensitivities(cov, imu) -> dict:
    """Rows for :meth:`Allocator.from_sensitivities` from a covariance analysis, so the
    statistical rule budgets noise terms too: each group's horizontal variance is
    proportional to its spec squared (the models are linear in the noise amplitudes), so
    S_g(t) = sqrt(var_g(t)) / spec_g is exact. Gauss-Markov rows hold for the analysed
    correlation time. Groups whose spec is zero, or that mix axes with different specs, are
    left out.

    Args:
        cov: an :class:`inspro.covariance.Covariance` of the mission (3D horizontal, or the
            single channel's north error).
        imu: the :class:`inspro.sensors.IMUSpec` it was computed with.

    Returns:
        ``{group: (T,) array}`` in metres per unit of the group's spec (SI).
    """
    idx = cov.horizontal_index
    out = {}
    for group, (triad, field) in NOISE_GROUPS.items():
        if group not in cov.contributions:
            continue
        spec = getattr(imu, triad).axes(field)
        if not np.all(spec == spec[0]) or spec[0] <= 0:
            continue
        var = sum(np.asarray(cov.contributions[group])[:, i, i] for i in idx)
        out[group] = np.sqrt(np.maximum(var, 0.0)) / spec[0]
    return out


def combine_tied(columns: dict, ties: dict, statistical: bool) -> dict:
    """Rows with each tied part in place of its sources: ``ties`` maps a part to the sources
    its one spec s applies to (independent errors of that sigma or bound), so the part's row
    is sqrt(sum S_m^2) (statistical: the variances k^2 S_m^2 s^2 add) or sum |S_m| (worst
    case: each error at +-s). NumPy or JAX rows; the tied sources leave the dict."""
    tied = {m for members in ties.values() for m in members}
    out = {name: row for name, row in columns.items() if name not in tied}
    for part, members in ties.items():
        if statistical:
            out[part] = sum(columns[m] ** 2 for m in members) ** 0.5
        else:
            out[part] = sum(abs(columns[m]) for m in members)
    return out


def noise_rows(mission: Mission, noise: dict, times) -> dict:
    """Exact rows of noise terms at ``times`` [s] from the covariance analysis of the
    mission's model (stationary, level, heading north): ``noise`` maps names of
    :data:`~.specs.NOISE_SOURCES` to their :class:`~.specs.SourceBudget`; each term is
    analysed at its reference (or fixed) spec, its row is sigma(t) / spec (exact: the
    variance is proportional to the spec squared). ``{name: (T,)}`` [m per SI unit]."""
    from .. import covariance, sensors
    from .specs import NOISE_SOURCES

    fields: dict[str, dict] = {"gyro": {}, "accel": {}}
    for name, sb in noise.items():
        triad, field, _dim, _group = NOISE_SOURCES[name]
        fields[triad][field] = sb.fixed if sb.fixed is not None else sb.reference
        if field == "instability":
            fields[triad]["correlation_time"] = sb.correlation_time or 3600.0
    imu = sensors.IMUSpec(
        gyro=sensors.SensorSpec(**fields["gyro"]), accel=sensors.SensorSpec(**fields["accel"])
    )
    cov = covariance.covariance(
        imu, np.asarray(times, dtype=float), mission.latitude, model=mission.model,
        initial=covariance.InitialUncertainty(), earth=mission.earth,
    )  # fmt: skip
    rows = covariance_sensitivities(cov, imu)
    return {name: rows[NOISE_SOURCES[name][3]] for name in noise}
