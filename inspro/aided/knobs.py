"""The knobs of a filter tuning: their names, checks and start values, the tuned
:class:`FilterDesign`, and the run's filter arrays as a traced function of the knobs
(:func:`filter_arrays`, what :func:`inspro.aided.tune_filter` differentiates)."""

from __future__ import annotations

import dataclasses
import difflib
import math

import jax.numpy as jnp
import numpy as np

from .. import _assembly, _linear
from .. import sources as registry
from .._config import DTYPE
from .._uncertainty import InitialUncertainty
from ..sensors import IMUSpec
from .aiding import Aiding
from .design import FilterDesign

__all__ = [
    "FIELDS", "KNOBS", "PRIORS", "as_gauss_markov", "filter_arrays", "imu_knob", "knob_plan",
    "tuned_filter",
]  # fmt: skip

#: The IMU knobs of a tuning: name -> (triad, SensorSpec field, SI unit). Aids are knobs by
#: their measurement names (the unit of their sigma).
KNOBS = {
    s.knob: (s.triad, s.field, s.si_unit) for s in registry.IMU + registry.PARAMETERS if s.knob
}


#: The filter's initial-uncertainty knobs: name -> (InitialUncertainty field, axes, SI unit).
PRIORS = {p.key: (p.field, p.axes, p.si_unit) for p in registry.PRIORS}

_AXES = {"_x": 0, "_y": 1, "_z": 2}


def imu_knob(name: str) -> tuple[str, str, int | None, str] | None:
    """(triad, SensorSpec field, axis or None for all three, SI unit) of an IMU knob name:
    a name of :data:`KNOBS`, or one with ``_x``, ``_y`` or ``_z`` for one axis
    (``"arw_z"``); None for anything else (an aid's name)."""
    if name in KNOBS:
        return (*KNOBS[name][:2], None, KNOBS[name][2])
    base, axis = name[:-2], _AXES.get(name[-2:])
    if axis is not None and base in KNOBS:
        return (*KNOBS[base][:2], axis, KNOBS[base][2])
    return None


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(np.asarray(x, dtype=float)))))


def knob_plan(knobs, aiding: Aiding, f_imu: IMUSpec, f_init, start) -> tuple:
    """(names, units, lower, upper, start values, given values) of the knobs, checked."""
    if not isinstance(knobs, dict) or not knobs:
        raise ValueError(
            f"knobs={knobs!r}; expected {{name: (lower, upper)}} of {', '.join(KNOBS)} or an "
            f"aid's name ({', '.join(aiding.names) or 'no aids'})"
        )
    sigma = {mz.name: mz.sigma for mz in aiding.measurements}
    sigma.update(aiding.filter.measurement_sigma or {})
    start = dict(start or {})
    names, units, lo, hi, x0, x_given = [], [], [], [], [], []
    taken: dict[tuple[str, str], str] = {}
    for name, bounds in knobs.items():
        if (spec := imu_knob(name)) is not None:
            triad, field, axis, unit = spec
            other = taken.setdefault((triad, field), name)
            if other != name and (axis is None or imu_knob(other)[2] is None):  # type: ignore[index]
                raise ValueError(
                    f"knobs: {other!r} and {name!r} both set the {triad} {field}: give the "
                    "three axes as one knob or each axis once"
                )
            values = getattr(f_imu, triad).axes(field)
            given = _rms(values) if axis is None else float(values[axis])
        elif name in PRIORS:
            field, axes, unit = PRIORS[name]
            given = _rms(f_init.axes(field)[list(axes)])
        elif name in sigma:
            unit, given = "SI (the aid's sigma)", _rms(sigma[name])
        else:
            near = difflib.get_close_matches(name, [*KNOBS, *PRIORS, *sigma], n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise ValueError(
                f"knobs: {name!r} is not a knob{hint}; expected one of {', '.join(KNOBS)}, "
                f"{', '.join(PRIORS)} or an aid's name ({', '.join(sigma) or 'no aids'})"
            )
        try:
            a, b = (float(v) for v in bounds)
        except (TypeError, ValueError):
            raise ValueError(f"knobs[{name!r}]={bounds!r}; expected (lower, upper)") from None
        if not (0 < a < b < math.inf):
            raise ValueError(f"knobs[{name!r}]=({a!r}, {b!r}); expected 0 < lower < upper")
        value = float(start.pop(name, given))
        if value <= 0:  # nothing assumed (e.g. no instability): start in the middle
            value = math.sqrt(a * b)
        names.append(name)
        units.append(unit)
        lo.append(a)
        hi.append(b)
        x0.append(min(max(value, a), b))
        x_given.append(given)
    if start:
        raise ValueError(f"start names {sorted(start)}, which are not knobs")
    return (
        tuple(names), tuple(units), np.array(lo), np.array(hi), np.array(x0), np.array(x_given)
    )  # fmt: skip


def tuned_filter(filt: FilterDesign, f_imu: IMUSpec, f_init, names, values) -> FilterDesign:
    """The filter design with the knobs at ``values`` (the assumed IMU spec, initial
    uncertainty and sigmas)."""
    triads: dict[str, dict[str, np.ndarray]] = {"gyro": {}, "accel": {}}
    sig = dict(filt.measurement_sigma or {})
    init = {f: f_init.axes(f) for f in ("attitude", "velocity", "position")}
    priors = False
    for name, v in zip(names, values, strict=True):
        if name in PRIORS:
            field, axes, _unit = PRIORS[name]
            init[field][list(axes)] = float(v)
            priors = True
            continue
        if (spec := imu_knob(name)) is not None:
            triad, field, axis, _unit = spec
            now = triads[triad].get(field, getattr(f_imu, triad).axes(field))
            triads[triad][field] = (
                np.full(3, float(v))
                if axis is None
                else np.where(np.arange(3) == axis, float(v), now)
            )
        else:
            sig[name] = float(v)
    imu = IMUSpec(
        gyro=dataclasses.replace(f_imu.gyro, **triads["gyro"]),
        accel=dataclasses.replace(f_imu.accel, **triads["accel"]),
    )
    initial = InitialUncertainty(**init) if priors else filt.initial
    return FilterDesign(imu=imu, initial=initial, measurement_sigma=sig or None)


#: the spec fields of one triad the filter's bias states and noise are built from
FIELDS = ("bias", "instability", "rate_random_walk", "random_walk", "correlation_time")


def filter_arrays(a: _assembly.RunArrays, plan: tuple, base: dict, log_x) -> _assembly.RunArrays:
    """The run's filter arrays with the knobs at exp(log_x), as
    :func:`inspro._assembly.bias_model` builds them from the tuned spec. ``plan`` is structure
    (the knobs' names, each aid's (name, rows), the layout); ``base`` the numbers the knobs leave
    (each triad's fields, (3,) each, and each aid's assumed row variances), traced."""
    names, rows, lay = plan
    x = jnp.exp(log_x)
    value = {name: x[i] for i, name in enumerate(names)}

    def field(triad, name):
        out = base[triad][name]
        for knob, v in value.items():
            spec = imu_knob(knob)
            if spec is not None and spec[:2] == (triad, name):
                out = jnp.full((3,), v, DTYPE) if spec[2] is None else out.at[spec[2]].set(v)
        return out

    p0, q, decay = [], [], []
    for triad in ("gyro", "accel"):
        b, s, k = (
            field(triad, "bias"),
            field(triad, "instability"),
            field(triad, "rate_random_walk"),
        )
        tau = field(triad, "correlation_time")
        p0.append(b**2 + s**2)
        q.append(_linear.gauss_markov_psd(s, tau) + k**2)
        decay.append(1.0 / tau)
    i = jnp.arange(lay.biases.start, lay.biases.stop)
    # a Gauss-Markov bias state (as the start's model made it) decays at 1 / tau; a random
    # constant does not (tau then only sets its process noise 2 instability^2 / tau)
    gm = base["gauss_markov"]
    decay_f = a.decay_f.at[i - lay.n_nav].set(jnp.where(gm, jnp.concatenate(decay), 0.0))
    df = a.d_f[lay.biases]
    r2 = [
        jnp.full((n,), value[name] ** 2, DTYPE) if name in value else base["aids"][j]
        for j, (name, n) in enumerate(rows)
    ]
    p0_f = a.p0_f
    for name, (unit_p0, start2) in base["priors"].items():  # P0 is linear in each variance
        p0_f = p0_f.at[lay.nav, lay.nav].add((value[name] ** 2 - start2) * unit_p0)
    return a._replace(
        p0_f=p0_f.at[i, i].set(df**2 * jnp.concatenate(p0)),
        qc_f=a.qc_f.at[i, i].set(jnp.concatenate(q)),
        arw2_f=field("gyro", "random_walk") ** 2,
        vrw2_f=field("accel", "random_walk") ** 2,
        r_f=jnp.diag(jnp.concatenate(r2)) if rows else a.r_f,
        decay_f=decay_f,
    )


def as_gauss_markov(spec):
    """A SensorSpec whose bias states are Gauss-Markov: bias 0, instability
    sqrt(bias^2 + instability^2) per axis (the same prior variance)."""
    b, s = spec.axes("bias"), spec.axes("instability")
    folded = np.sqrt(b**2 + s**2)
    if not np.all(folded > 0):
        raise ValueError(
            "gauss_markov: the filter assumes no turn-on bias or instability on an axis: "
            "nothing to model as a Gauss-Markov bias"
        )
    return dataclasses.replace(spec, bias=np.zeros(3), instability=folded)
