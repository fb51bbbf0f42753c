r"""A statistic of the filtered INS as a JAX function of the motion, so that its gradient
with respect to the legs of a :class:`inspro.local_level.Legs` exists.

The aided covariance (:mod:`inspro.aided.lincov`) is a smooth function of the environment
of each step (latitude, velocity, attitude, specific force, rates), and a
:class:`~inspro.local_level.Legs` motion gives that environment in closed form in JAX
(:func:`inspro.local_level.motion.step_environment`). :func:`motion_statistic` fixes what is
structure (the time grid, the aids' schedule, the filter, the series' plan chosen at the
motion it is given) and returns the map from a motion with the same number of legs to the
horizontal DRMS, CEP50 or R95 at one time: ``jax.grad`` (reverse mode, each step's matrices
recomputed rather than stored) or ``jax.jacfwd`` of it differentiate the statistic with
respect to every leg's duration, end speed, turn and climb and the start.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from .. import _assembly
from .._config import DTYPE
from .._uncertainty import radial_quantile, statistic_name
from ..local_level import Legs
from ..local_level.motion import step_environment
from ..scenario import Scenario
from ..sensors import IMUSpec
from . import lincov
from .aiding import Aiding, scenario_and_aiding

__all__ = [
    "STATES",
    "STATES_SHOWN",
    "MotionStatistic",
    "motion_statistic",
    "objective_name",
    "objective_series",
]

#: The state sigmas an objective may be instead of a horizontal statistic, and their SI
#: units: the true 1-sigma error of the heading and of the filter's bias estimates.
STATES = {
    "heading": "rad",
    **{f"gyro {a} bias": "rad/s" for a in "xyz"},
    **{f"accel {a} bias": "m/s^2" for a in "xyz"},
}
#: The unit each state's sigma is shown in (what engineers read it in).
STATES_SHOWN = {s: {"rad": "deg", "rad/s": "deg/h", "m/s^2": "ug"}[u] for s, u in STATES.items()}
#: The filter's bias states among them, in the filter's order (gyro x y z, accel x y z).
_BIASES = tuple(s for s in STATES if s != "heading")


def objective_name(name, argument: str = "statistic") -> str:
    """The one spelling of an objective: a horizontal statistic (``"drms"``, ``"cep50"``,
    ``"r95"``, as :func:`inspro._uncertainty.statistic_name` accepts them) or a state of
    :data:`STATES` (``"heading"``, ``"gyro z bias"``; ``_`` or ``-`` for spaces, any case);
    a ValueError naming ``argument`` otherwise."""
    if isinstance(name, str):
        state = " ".join(name.strip().lower().replace("_", " ").replace("-", " ").split())
        if state in STATES:
            return state
    try:
        return statistic_name(name, argument)
    except ValueError:
        eq = "=" if argument.isidentifier() else " = "
        raise ValueError(
            f"{argument}{eq}{name!r}; expected R95, DRMS, CEP50 (horizontal position) or a "
            f"state: {', '.join(STATES)}"
        ) from None


def objective_series(covariance, statistic: str) -> np.ndarray:
    """(T,) the objective ``statistic`` (:func:`objective_name`) through a run, from its
    :class:`inspro.aided.AidedCovariance`: the horizontal statistic [m] or the state's true
    1-sigma (:data:`STATES` units)."""
    statistic = objective_name(statistic)
    if statistic not in STATES:
        return np.asarray(getattr(covariance, statistic))
    if statistic == "heading":
        j = covariance.outputs.index("psi_D")
        return np.sqrt(np.maximum(np.asarray(covariance.P[:, j, j]), 0.0))
    return np.asarray(covariance.bias_sigma[:, _BIASES.index(statistic)])


def motion_statistic(
    scenario: Scenario | IMUSpec,
    aiding: Aiding | Legs | None = None,
    /,
    *,
    statistic: str = "r95",
    time: float | None = None,
    over: str = "end",
    **front_door,
) -> MotionStatistic:
    """The function motion -> ``statistic`` [m] of the true horizontal error at ``time`` [s]
    (default: the end) of ``(scenario, aiding)``, or the true 1-sigma of a state
    (``statistic`` one of :data:`STATES`: the heading [rad], a gyro [rad/s] or accelerometer
    [m/s^2] bias estimate; :func:`objective_name`), whose motion is a :class:`Legs` (or the
    keyword front door of :func:`inspro.aided.aided_covariance`); jit-compiled, differentiable (``jax.grad`` gives a :class:`Legs` of derivatives;
    :meth:`MotionStatistic.value_and_grad` both at once).

    ``over``: ``"end"`` the statistic at ``time``; ``"rms"`` its RMS over the outage that
    ends at ``time`` (the steps after its start); ``"worst"`` its largest value at the end
    of every outage up to ``time`` (default for both: the last outage's end); ``"aided"``
    its RMS over the steps up to ``time`` (default: the end) that no outage holds (the
    accuracy while aided).

    The motion it is given fixes the number of legs, the time grid (``duration``, default
    the legs' total, and ``step``) and the exact discretisation's plan (with a margin for
    nearby motions); a motion shorter than the grid continues its last leg. The run stops
    at ``time``: the filter is causal, so the steps after it cannot change the statistic.

    Examples:
        ``jax.grad(r95)(drive)`` gives the whole gradient (a :class:`Legs`), and
        ``r95.value_and_grad(drive)`` the value beside it; one derivative by forward mode
        (the program :func:`inspro.aided.design_motion`'s example runs):

        >>> from inspro import aided, sensors
        >>> from inspro.local_level import Legs
        >>> imu = sensors.IMUSpec.from_datasheet(gyro_bias="1 deg/h", accel_bias="0.3 mg")
        >>> gnss = aided.GNSSPosition(sigma=1.0, rate=1.0, outages=[(60.0, 90.0)])
        >>> drive = Legs.build(0.7, [(30.0, 10.0, 0.0), (30.0, None, 0.0), (30.0, None, 0.0)])
        >>> r95 = aided.motion_statistic(imu, drive, measurements=[gnss],
        ...                              initial=aided.InitialUncertainty(attitude=(1e-3, 1e-3, 0.1)))
        >>> value, d = r95.value_and_partials(drive, [("turn", 1)])  # R95 [m], d R95 / d turn [m/rad]
        >>> d.shape
        (1,)
    """
    scenario, aiding = scenario_and_aiding(scenario, aiding, front_door, "motion_statistic")
    motion = scenario.motion
    if not isinstance(motion, Legs):
        raise ValueError(
            f"motion must be an inspro.local_level.Legs (a closed-form path), got "
            f"{type(motion).__name__}: a sampled Trajectory cannot be differentiated"
        )
    statistic = objective_name(statistic)
    if over not in _OVER:
        raise ValueError(f"over={over!r}; expected one of {', '.join(_OVER)}")
    spans = list(aiding.outages)
    if over in ("rms", "worst") and time is None:
        if not spans:
            raise ValueError(f"over={over!r} needs an outage: the aids have none")
        time = spans[-1][1]
    if time is not None:  # the run stops there: later steps cannot change the statistic
        scenario = scenario.replace(duration=on_grid(time, scenario.step, scenario.end))
    run = _assembly.merged(lincov.prepare_run(scenario, aiding))
    spec = run.spec._replace(constant=False)  # the motion varies, even from rest
    ks, reduce = statistic_indices(run.t, spans, over, run.step)
    state, unscale = _objective_scale(run, statistic)
    fixed = (jnp.asarray(run.t, DTYPE), scenario.earth, run.xs[3], run.arrays, unscale)
    return MotionStatistic(
        spec, run.n_nav, ks, reduce, statistic, state, fixed, motion.duration.shape[0]
    )


def _objective_scale(run, statistic: str):
    """(where the objective's variance is: None for the horizontal position, ("nav", j) for
    the navigation state j, ("filter", j) for the filter's state j; what undoes its
    scaling)."""
    lay = run.layout
    dn = run.d[lay.nav]
    if statistic not in STATES:
        dh = dn[lay.horizontal]
        return None, jnp.asarray(1.0 / (dh[:, None] * dh[None, :]), DTYPE)
    if statistic == "heading":
        j = lay.nav_index.index(_assembly.ATTITUDE.start + 2)
        return ("nav", j), jnp.asarray(1.0 / dn[j] ** 2, DTYPE)
    j = lay.biases.start + _BIASES.index(statistic)
    return ("filter", j), jnp.asarray(1.0 / run.d_f[j] ** 2, DTYPE)


class MotionStatistic:
    """motion -> the statistic [m] (:func:`motion_statistic`); one compiled program per
    structure, shared by every statistic of the same shapes."""

    def __init__(self, spec, n_nav, ks, reduce, statistic, state, fixed: tuple, n_legs: int):
        self._static = dict(
            spec=spec, n_nav=n_nav, ks=ks, reduce=reduce, statistic=statistic, state=state
        )
        self._fixed, self._n_legs = fixed, n_legs

    def _check(self, m) -> None:
        if not isinstance(m, Legs) or m.duration.shape != (self._n_legs,):
            got = m.duration.shape if isinstance(m, Legs) else type(m).__name__
            raise ValueError(f"motion must be a Legs of {self._n_legs} legs (as given), got {got}")

    def __call__(self, m: Legs) -> jax.Array:
        self._check(m)
        return _value_jit(m, *self._fixed, **self._static)

    def value_and_grad(self, m: Legs) -> tuple[jax.Array, Legs]:
        """(the statistic [m], its gradient: a :class:`Legs` of d statistic / d field)."""
        self._check(m)
        return _value_and_grad_jit(m, *self._fixed, **self._static)

    def value_and_partials(self, m: Legs, fields) -> tuple[jax.Array, np.ndarray]:
        """(the statistic, (k,) its derivatives with respect to ``fields``, ``[(field,
        leg), ...]``): forward mode for one field (one tangent beside the run: ~2.9x a run,
        against ~5x for the reverse pass), reverse mode for more."""
        self._check(m)
        fields = tuple(fields)
        if len(fields) != 1:
            v, g = self.value_and_grad(m)
            return v, np.array([float(getattr(g, f)[leg]) for f, leg in fields])
        (field, leg), zero = fields[0], jax.tree.map(jnp.zeros_like, m)
        tangent = dataclasses.replace(zero, **{field: getattr(zero, field).at[leg].set(1.0)})
        v, d = _value_and_derivative_jit(m, tangent, *self._fixed, **self._static)
        return v, np.array([float(d)])


def _value(m, t, earth, masks, arrays, unscale, *, spec, n_nav, ks, reduce, statistic, state):
    env, end, omega = step_environment(m, t, earth)
    true, _filt, diag, _diag_f, _k = _assembly.run_steps(
        spec, (env, end, omega, masks), arrays, n_nav, remat=True
    )
    if state is None:
        return reduced_statistic(true, ks, unscale, statistic, reduce)
    kind, j = state
    var = true[jnp.asarray(ks)].sum(axis=1)[:, j, j] if kind == "nav" else diag[jnp.asarray(ks), j]
    return _reduce(jnp.sqrt(var * unscale), reduce)


def reduced_statistic(true, ks, unscale, statistic: str, reduce: str):
    """The horizontal ``statistic`` [m] (``"drms"``, ``"cep50"``, ``"r95"``) of a run's true
    covariance ``true`` (T, groups, k, k; scaled, ``unscale`` (2, 2) undoes it) at the grid
    indices ``ks``, combined by ``reduce``: ``"rms"`` or ``"max"`` (one value, or the
    worst). JAX, differentiable: the objective of the design and of the tuning."""
    h = _assembly.HORIZONTAL
    p = true[jnp.asarray(ks)].sum(axis=1)[:, h, h] * unscale
    if statistic == "drms":
        values = jnp.sqrt(_assembly.horizontal_variance(p))
    else:
        values = radial_quantile(p, 0.5 if statistic == "cep50" else 0.95)
    return _reduce(values, reduce)


def _reduce(values, reduce: str):
    if reduce == "rms":
        return jnp.sqrt(jnp.mean(values**2))
    return jnp.max(values)


def statistic_indices(t: np.ndarray, spans: list, over: str, step: float) -> tuple[tuple, str]:
    """The grid indices a statistic ``over`` (``"end"``, ``"rms"``, ``"worst"``,
    ``"aided"``: every step after the first that no outage holds, a < t <= b) is taken at on
    the grid ``t`` [s] with the outages ``spans``, and how they combine."""
    last = len(t) - 1
    if over == "end":
        return (last,), "max"
    if over == "aided":
        out = np.zeros(len(t), bool)
        for a, b in spans:
            out |= (t > a + 1e-9) & (t <= b + 1e-9)
        ks = tuple(int(k) for k in np.flatnonzero(~out) if k >= 1)
        if not ks:
            raise ValueError(f"over='aided': no aided step by {t[-1]:g} s")
        return ks, "rms"
    ends = [round(b / step) for _a, b in spans if round(b / step) <= last]
    if over == "worst":
        if not ends:
            raise ValueError(f"over='worst': no outage ends by {t[-1]:g} s")
        return tuple(ends), "max"
    here = [(a, b) for a, b in spans if round(b / step) == last]
    if not here:
        raise ValueError(
            f"over='rms': no outage ends at {t[-1]:g} s (outages: "
            f"{', '.join(f'{a:g}-{b:g} s' for a, b in spans) or 'none'})"
        )
    first = round(here[0][0] / step) + 1  # the steps after the outage began
    return tuple(range(first, last + 1)), "rms"


_OVER = ("end", "rms", "worst", "aided")
_STATIC = ("spec", "n_nav", "ks", "reduce", "statistic", "state")
_value_jit = jax.jit(_value, static_argnames=_STATIC)
_value_and_grad_jit = jax.jit(jax.value_and_grad(_value), static_argnames=_STATIC)


def _value_and_derivative(m, tangent, *fixed, **static):
    return jax.jvp(lambda m: _value(m, *fixed, **static), (m,), (tangent,))


_value_and_derivative_jit = jax.jit(_value_and_derivative, static_argnames=_STATIC)


def on_grid(time, step: float, horizon: float) -> float:
    """``time`` [s] as a whole number of ``step`` s within the horizon [s], or a ValueError."""
    n = round(time / step) if isinstance(time, int | float) and math.isfinite(time) else -1
    if n < 1 or abs(n * step - time) > 1e-9 * max(1.0, abs(time)) or time > horizon * (1 + 1e-12):
        raise ValueError(
            f"time={time!r} s is not on the grid ({step:g} to {horizon:g} s every {step:g} s)"
        )
    return n * step
