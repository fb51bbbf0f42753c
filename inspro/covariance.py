r"""Linear covariance analysis (LinCov) with exact discretisation, and the error budget.

The navigation error states are augmented with the sensor-error states of an
:class:`inspro.sensors.IMUSpec` (random constants, Gauss-Markov and random-walk states), so
the whole system is linear, z' = F z + w with white noise of density Q_c. Over a step dt the
transition and the process noise are exact (Van Loan 1978):

    expm([[-F, Q_c], [0, F^T]] dt) = [[., Phi^-1 Q_d], [0, Phi^T]]
    P_{k+1} = Phi P_k Phi^T + Q_d

Independent sources (turn-on biases, bias instability, random walks, scale factors,
misalignments, initial errors) are propagated separately with the same F: their covariances
add, which is the **error budget** (:attr:`Covariance.contributions`).

On a uniform grid with constant dynamics the recursion is blocked like the state
propagation: with Phi^m and S_m = sum_{i<m} Phi^i Q_d Phi^iT precomputed for m < B, the
output block at the B times of a block is one batched product, and ``lax.scan`` carries the
full covariance from block to block.

Horizontal radial statistics use the 2-D distribution of the correlated north/east error
(not a 1-D k-factor): P(|e| <= r) = 1 / (2 pi s1 s2) int_0^{2 pi} (1 - exp(-r^2 q / 2)) / q
dtheta, q = cos^2(theta) / s1^2 + sin^2(theta) / s2^2 with s1, s2 the principal sigmas;
CEP50 and R95 solve it for 0.5 and 0.95.

References: C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE
Trans. AC-23(3), 1978; P. S. Maybeck, *Stochastic Models, Estimation and Control*, vol. 1,
Academic Press 1979, ch. 4; Titterton & Weston (2004) ch. 12.
"""

from __future__ import annotations

import dataclasses
import math
import statistics

import jax
import numpy as np

from . import _assembly, _checks, _linear, local_level, schuler, units
from . import sources as registry
from ._config import ensure_x64
from ._uncertainty import InitialUncertainty as InitialUncertainty
from ._uncertainty import radial_quantile as radial_quantile
from .earth import WGS84, Earth
from .local_level.augmented import LABELS as _LABELS
from .scenario import Scenario, refuse_front_door
from .sensors import IMUSpec

__all__ = [
    "Covariance",
    "GradeTable",
    "InitialUncertainty",
    "Model",
    "augmented_system",
    "covariance",
    "from_aided",
    "from_system",
    "grade_table",
    "radial_quantile",
    "sweep",
    "trajectory_scenario",
    "trajectory_step",
]

#: The error models the stochastic analyses run on.
Model = registry.Model


@dataclasses.dataclass(frozen=True)
class Covariance:
    """Result of :func:`covariance` (SI).

    Attributes:
        t: (T,) times [s].
        outputs: names of the output states (rows of ``P``).
        P: (T, n, n) total covariance of the output states.
        contributions: ``{group: (T, n, n)}`` per independent source group; they add to P.
        position_sigma: (T, 3) 1-sigma NED position error (single channel: north only, the
            other two zero).
        drms: (T,) sqrt(var N + var E).
        cep50, r95: (T,) horizontal radius containing 50 % / 95 % (2-D correlated normal;
            1-D |x| quantiles for the single channel).
        model: ``"single-channel"`` or ``"local-level"``.
    """

    t: np.ndarray
    outputs: tuple
    P: np.ndarray
    contributions: dict
    position_sigma: np.ndarray
    drms: np.ndarray
    cep50: np.ndarray
    r95: np.ndarray
    model: str

    def budget_table(self, time: float | None = None) -> list[tuple[str, float, float]]:
        """[(group, horizontal sigma contribution [m], share of variance)] at ``time`` [s]
        (default: the last), largest first. ``time`` must be one of the analysis's times
        (a ValueError otherwise, rather than the nearest one)."""
        k = -1 if time is None else int(np.argmin(np.abs(self.t - time)))
        if time is not None and abs(self.t[k] - time) > 1e-9 * max(1.0, abs(time)):
            raise ValueError(
                f"time={time!r} s is not a time of the analysis (it has {len(self.t)} times "
                f"from {self.t[0]:g} to {self.t[-1]:g} s)"
            )
        idx = self.horizontal_index
        total = sum(float(self.P[k, i, i]) for i in idx)
        rows = []
        for g, c in self.contributions.items():
            var = sum(float(c[k, i, i]) for i in idx)
            rows.append((g, math.sqrt(max(var, 0.0)), var / total if total > 0 else 0.0))
        return sorted(rows, key=lambda r: -r[1])

    @property
    def horizontal_index(self) -> tuple[int, ...]:
        """Rows of ``P`` that make the horizontal error: (north,) for the single channel,
        (north, east) for the 3D model."""
        return (0,) if self.model == "single-channel" else (0, 1)


# --- system assembly ------------------------------------------------------------------------


def _merge(blocks) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{name: (P0, Qc)} from (name, P0, Qc) blocks: blocks of one name are summed (the
    budget groups sources by name, e.g. the three gyros' turn-on biases)."""
    groups: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for name, p0, qc in blocks:
        if name in groups:
            groups[name] = (groups[name][0] + p0, groups[name][1] + qc)
        else:
            groups[name] = (p0, qc)
    return groups


def augmented_system(
    imu: IMUSpec,
    latitude,
    *,
    model: Model = "local-level",
    initial: InitialUncertainty | None = None,
    attitude=(0.0, 0.0, 0.0),
    vertical: local_level.Vertical = "none",
    baro_time_constant: float = 100.0,
    earth: Earth = WGS84,
) -> _linear.LinearSystem:
    """The navigation error states of ``model`` (stationary at ``latitude`` [rad] and
    ``attitude`` [rad]) augmented with the sensor-error states of ``imu``, and the
    independent source groups (P0, Q_c) of the budget: what :func:`covariance` and
    :func:`inspro.montecarlo.monte_carlo` propagate (SI; see ``inspro._linear.LinearSystem``)."""
    init = initial or InitialUncertainty()
    if model == "single-channel":
        f, groups, scale, n_nav, outputs = _single_channel_system(imu, init, float(latitude), earth)
    else:
        f, groups, scale, n_nav, outputs = _local_level_system(
            imu, init, float(latitude), attitude, vertical, baro_time_constant, earth
        )
    return _linear.LinearSystem(f, groups, scale, n_nav, outputs)


def _single_channel_system(imu: IMUSpec, init: InitialUncertainty, latitude, earth: Earth):
    """(F, groups) in SI for the single channel + sensor states; groups: {name: (P0, Qc)}."""
    a, b = (np.asarray(m) for m in schuler.system_matrices(latitude, earth))
    # body axes with the vehicle level and heading north: accel x -> north channel,
    # gyro y (east) -> level gyro, gyro z (down) -> azimuth gyro
    inputs = [("accel", 0, 0), ("gyro", 1, 1), ("gyro", 2, 2)]  # (triad, axis, column of B)
    blocks: list[tuple[str, np.ndarray, np.ndarray]] = []
    n_nav = 4
    states = []  # (process, triad, axis, column)
    for proc in ("bias", "instability", "rate_random_walk"):
        for triad, axis, col in inputs:
            sigma = getattr(imu, triad).axes(proc)[axis]
            if sigma > 0:
                states.append((proc, triad, axis, col))
    n = n_nav + len(states)
    f = np.zeros((n, n))
    f[:n_nav, :n_nav] = a
    for i, (proc, triad, axis, col) in enumerate(states):
        j = n_nav + i
        f[:n_nav, j] = b[:, col]
        if proc == "instability":
            f[j, j] = -1.0 / getattr(imu, triad).axes("correlation_time")[axis]
    for i, (proc, triad, axis, _col) in enumerate(states):
        j = n_nav + i
        spec = getattr(imu, triad)
        sigma = spec.axes(proc)[axis]
        p0, qc = np.zeros((n, n)), np.zeros((n, n))
        if proc == "bias":
            p0[j, j] = sigma**2
        elif proc == "instability":
            p0[j, j] = sigma**2
            qc[j, j] = _linear.gauss_markov_psd(sigma, spec.axes("correlation_time")[axis])
        else:
            qc[j, j] = sigma**2
        name = f"{triad} {_LABELS[proc]}"
        blocks.append((name, p0, qc))
    for triad, axis, col in inputs:
        nrw = getattr(imu, triad).axes("random_walk")[axis]
        if nrw > 0:
            qc = np.zeros((n, n))
            bcol = b[:, col]
            qc[:n_nav, :n_nav] = np.outer(bcol, bcol) * nrw**2
            blocks.append((f"{triad} {_LABELS['random_walk']}", np.zeros((n, n)), qc))
    for name, idx, sig in (
        ("initial attitude", 2, init.axes("attitude")[1]),
        ("initial attitude", 3, init.axes("attitude")[2]),
        ("initial velocity", 1, init.axes("velocity")[0]),
    ):
        if sig > 0:
            p0 = np.zeros((n, n))
            p0[idx, idx] = sig**2
            blocks.append((name, p0, np.zeros((n, n))))
    groups = _merge(blocks)
    scale = np.concatenate(
        [
            [1 / earth.radius, 1 / (earth.radius * earth.schuler_frequency), 1.0, 1.0],
            [1 / earth.gravity if s[1] == "accel" else 1 / earth.schuler_frequency for s in states],
        ]
    )
    return f, groups, scale, n_nav, ("position", "velocity", "tilt", "azimuth")


def _local_level_system(
    imu: IMUSpec, init: InitialUncertainty, latitude, attitude, vertical, tau, earth: Earth
):
    """The 3D model augmented with the IMU's sensor states, stationary (SI, NumPy)."""
    model = local_level.augmented_model(imu, init, vertical, earth)
    env = {  # float64 NumPy: the jitted build's inputs, no small eager programs
        "lat": np.asarray(latitude, dtype=np.float64),
        "alt": np.zeros(()),
        "vel": np.zeros(3),
        "force": np.array([0.0, 0.0, -float(earth.gravity_at(latitude))]),
        "euler": np.asarray(attitude, dtype=np.float64),
    }
    e64 = _linear.as_f64(earth)

    def build(env, e64, tau):  # one compiled call, not a hundred small eager ones
        f, gm = local_level.augmented_matrix(model, env, e64, tau)
        return f, local_level.group_noise(model, gm)

    # NumPy out: indexing a JAX array per group would compile a slice per shape
    f, (p0s, qcs) = jax.tree.map(np.asarray, jax.jit(build)(env, e64, np.asarray(tau, dtype=float)))
    groups = {g: (p0s[k], qcs[k]) for k, g in enumerate(model.groups)}
    return f, groups, model.scale, model.n_nav, model.names


# --- radial statistics ----------------------------------------------------------------------


def _ppf_abs_normal(p: float) -> float:
    """k with P(|x| <= k sigma) = p (1-D)."""
    return statistics.NormalDist().inv_cdf(0.5 + 0.5 * p)


# --- public entry point ---------------------------------------------------------------------


def covariance(
    imu: IMUSpec | Scenario,
    t=None,
    latitude=None,
    *,
    model: Model = "local-level",
    initial: InitialUncertainty | None = None,
    attitude=(0.0, 0.0, 0.0),
    vertical: local_level.Vertical = "none",
    baro_time_constant: float = 100.0,
    earth: Earth = WGS84,
) -> Covariance:
    """Covariance of the navigation errors, and each independent source's contribution.

    Called as ``covariance(scenario)`` (an :class:`inspro.Scenario`: its IMU, motion,
    initial errors, vertical channel and Earth; ``t`` default its time grid) or as
    ``covariance(imu, t, latitude, ...)``.

    Args:
        imu: the stochastic sensor model (:class:`inspro.sensors.IMUSpec`), or a Scenario.
        t: output times [s] (strictly increasing; exact at any step).
        latitude: [rad] (stationary vehicle), or a :class:`inspro.local_level.Trajectory`
            (3D model; ``t`` then a uniform grid from 0: the step is the discretisation
            step, exact at each step's midpoint, as in :func:`inspro.aided.aided_covariance`
            without aids).
        model: ``"single-channel"`` (north channel, level, heading north: accel x, gyro y as
            the level gyro, gyro z as the azimuth gyro) or ``"local-level"`` (3D).
        initial: initial 1-sigma errors.
        attitude: (roll, pitch, heading) [rad] of the stationary vehicle (3D).
        vertical: vertical channel of the 3D model.

    Returns:
        :class:`Covariance`.

    Examples:
        >>> import numpy as np
        >>> from inspro import covariance, sensors, units
        >>> imu = sensors.IMUSpec.from_datasheet(gyro_bias="0.01 deg/h", accel_bias="50 ug")
        >>> c = covariance.covariance(imu, np.arange(0, 4 * 3600 + 1, 60.0), 45 * units.DEG)
        >>> c.P.shape, round(float(c.drms[-1]) / units.NMI, 2)
        ((241, 7, 7), 3.43)
    """
    ensure_x64()
    if isinstance(imu, Scenario):
        refuse_front_door(
            "covariance", latitude=latitude, initial=initial, attitude=attitude,
            vertical=vertical, baro_time_constant=baro_time_constant, earth=earth,
        )  # fmt: skip
        s = imu
        imu, latitude, initial, attitude = s.imu, s.motion, s.initial, s.attitude
        vertical, baro_time_constant, earth = s.vertical, s.baro_time_constant, s.earth
        t = s.times if t is None else t
    elif t is None or latitude is None:
        raise ValueError("covariance(imu, t, latitude): the output times t and the latitude [rad] "
                         "(or a Trajectory) are needed, or give a Scenario")  # fmt: skip
    if not isinstance(imu, IMUSpec):
        raise ValueError(f"imu must be an inspro.sensors.IMUSpec, got {type(imu).__name__}")
    if model not in registry.MODELS:
        raise ValueError(f"model={model!r}; expected one of {', '.join(registry.MODELS)}")
    if vertical not in local_level.VERTICAL:
        raise ValueError(
            f"vertical={vertical!r}; expected one of {', '.join(local_level.VERTICAL)}"
        )
    _checks.check_earth(earth)
    t_np = _checks.check_time_grid(t)
    if t_np is None:
        raise ValueError("t must be concrete (covariance is not traced over the time grid)")
    if isinstance(latitude, local_level.Motion):
        return _on_trajectory(imu, t_np, latitude, model, initial, vertical, earth)
    _checks.check_latitude(latitude)
    system = augmented_system(
        imu, latitude, model=model, initial=initial, attitude=attitude, vertical=vertical,
        baro_time_constant=baro_time_constant, earth=earth,
    )  # fmt: skip
    if not system.groups:
        raise ValueError("the IMU spec and initial uncertainty are all zero: nothing to propagate")
    return from_system(system, t_np, model=model)


def trajectory_step(t, model: str) -> float:
    """The step [s] of a time grid used with a Trajectory (uniform, from 0), checked."""
    if model != "local-level":
        raise ValueError(
            "a Trajectory needs model='local-level' (the single channel is stationary)"
        )
    flat = np.atleast_1d(np.asarray(t, dtype=float))
    step = float(flat[1] - flat[0]) if flat.size > 1 else 0.0
    if flat.size < 2 or flat[0] != 0 or np.max(np.abs(np.diff(flat) - step)) > 1e-9 * step:
        raise ValueError("with a Trajectory, t must be a uniform grid starting at 0 s")
    return step


def from_aided(run) -> Covariance:
    """The :class:`Covariance` of an aided analysis (an ``inspro.aided.AidedCovariance``) or
    of a free-inertial run on a moving vehicle (the assembled run's solution)."""
    total, outputs = run.P, run.outputs
    idx = [outputs.index(n) for n in ("position_N", "position_E")]
    down = (
        total[:, outputs.index("position_D"), outputs.index("position_D")]
        if "position_D" in outputs
        else np.zeros(len(run.t))
    )
    pos_var = np.stack([total[:, idx[0], idx[0]], total[:, idx[1], idx[1]], down], -1)
    return Covariance(
        run.t, outputs, total, run.contributions, np.sqrt(np.maximum(pos_var, 0.0)),
        run.drms, run.cep50, run.r95, "local-level",
    )  # fmt: skip


def trajectory_scenario(imu, t, trajectory, model, initial, vertical, earth) -> Scenario:
    """The :class:`inspro.Scenario` of the free-inertial front door on a trajectory: ``t`` a
    uniform grid from 0 (its step the discretisation step, :func:`trajectory_step`)."""
    return Scenario(
        imu, trajectory, duration=float(np.atleast_1d(t)[-1]), step=trajectory_step(t, model),
        initial=initial or InitialUncertainty(), vertical=vertical, earth=earth,
    )  # fmt: skip


def _on_trajectory(imu, t, trajectory, model, initial, vertical, earth) -> Covariance:
    """The free-inertial covariance on a trajectory: the assembled run without aids."""
    scenario = trajectory_scenario(imu, t, trajectory, model, initial, vertical, earth)
    return from_aided(_assembly.solve(_assembly.prepare_run(scenario)))


def from_system(system: _linear.LinearSystem, t, *, model: Model = "local-level") -> Covariance:
    """:func:`covariance` of a system already built by :func:`augmented_system` (so a caller
    that also needs the system, like the Monte Carlo, builds it once). ``t`` [s] concrete."""
    t_np = _checks.check_time_grid(t)
    if t_np is None:
        raise ValueError("t must be concrete (covariance is not traced over the time grid)")
    contributions = _linear.source_covariances(system, t_np)
    outputs = system.outputs
    total = np.sum(list(contributions.values()), axis=0)  # (T, n, n) SI
    tt = np.atleast_1d(t_np)
    if model == "single-channel":
        var_n = np.maximum(total[:, 0, 0], 0.0)  # round-off can leave -1e-30 at t = 0
        pos_sigma = np.stack([np.sqrt(var_n), np.zeros_like(var_n), np.zeros_like(var_n)], -1)
        drms = np.sqrt(var_n)
        cep50 = _ppf_abs_normal(0.5) * drms
        r95 = _ppf_abs_normal(0.95) * drms
    else:
        idx = [outputs.index(n) for n in ("position_N", "position_E")]
        pos_var = np.stack(
            [total[:, i, i] for i in idx]
            + [
                total[:, outputs.index("position_D"), outputs.index("position_D")]
                if "position_D" in outputs
                else np.zeros(len(tt))
            ],
            -1,
        )
        pos_sigma = np.sqrt(np.maximum(pos_var, 0.0))
        drms = np.sqrt(np.maximum(pos_var[:, 0] + pos_var[:, 1], 0.0))
        cov2 = total[:, idx][:, :, idx]
        cep50 = np.asarray(radial_quantile(cov2, 0.5))
        r95 = np.asarray(radial_quantile(cov2, 0.95))
    return Covariance(tt, outputs, total, contributions, pos_sigma, drms, cep50, r95, model)


# --- every catalog grade, like for like ---------------------------------------------------


@dataclasses.dataclass(frozen=True)
class GradeTable:
    """R95 of every catalog grade at a few times, and when it reaches a radius (SI).

    Attributes:
        grades: the grade names, in catalog order.
        times: (K,) the times of ``r95`` [s].
        r95: (G, K) horizontal R95 [m] of each grade at ``times``.
        radius: [m]; time_to_radius: (G,) first time R95 reaches it [s] (inf: not within
            ``horizon``), interpolated linearly on a geometric grid of ``points`` times from
            1 s (1000 over 24 h: 1.1 % steps; second order in the step where R95 grows
            smoothly, a fraction of a step where the 24 h mode bends it).
        horizon: the longest time looked at [s]; model: the error model.

    An R95 beyond 1 % of the Earth radius (64 km) has left the linear error model's regime
    (``linear`` False there): :meth:`text` says so instead of printing it as an answer.
    """

    grades: tuple
    times: np.ndarray
    r95: np.ndarray
    radius: float
    time_to_radius: np.ndarray
    horizon: float
    model: str

    @property
    def linear(self) -> np.ndarray:
        """(G, K) whether each R95 is within the linear model's regime."""
        return self.r95 <= _checks.POSITION_LIMIT * float(WGS84.radius)

    def text(self, length_unit: str = "m") -> str:
        """The table as aligned text, lengths in ``length_unit`` (``"m"``, ``"km"``, ``"nmi"``)."""
        scale = {"m": 1.0, "km": 1e3, "nmi": units.NMI}[length_unit]
        heads = ["grade", *(f"R95 at {units.show_time(t)} [{length_unit}]" for t in self.times)]
        heads.append(f"time to R95 = {self.radius / scale:.4g} {length_unit}")
        rows = []
        for i, g in enumerate(self.grades):
            reach = self.time_to_radius[i]
            cells = [
                f"{v / scale:.4g}" if ok else "nonlinear*"
                for v, ok in zip(self.r95[i], self.linear[i], strict=True)
            ]
            when = (
                units.show_time(reach)
                if math.isfinite(reach)
                else f"> {units.show_time(self.horizon)}"
            )
            rows.append([g, *cells, when])
        from ._table import aligned

        out = aligned(heads, rows)
        if not self.linear.all():
            out.append(
                f"* beyond {100 * _checks.POSITION_LIMIT:g} % of the Earth radius "
                f"({_checks.POSITION_LIMIT * float(WGS84.radius) / 1000:.0f} km): the linear "
                "error model no longer holds there (treat it as indicative)"
            )
        return "\n".join(out)


def grade_table(
    latitude,
    *,
    times=(60.0, 600.0, 3600.0),
    radius: float = units.NMI,
    horizon: float = 24 * 3600.0,
    points: int = 1000,
    model: Model = "local-level",
    catalog=None,
    earth: Earth = WGS84,
) -> GradeTable:
    """Free-inertial R95 of every catalog grade, like for like: each grade's turn-on biases
    and random walks (:func:`inspro.sensors.from_grade`) and nothing else, from zero initial
    error, at ``times`` [s], and the first time R95 reaches ``radius`` [m] within
    ``horizon`` [s].

    Examples:
        >>> from inspro import covariance, units
        >>> g = covariance.grade_table(45 * units.DEG, times=(60.0,), horizon=3600.0)
        >>> g.grades[0], bool(g.time_to_radius[0] < g.time_to_radius[-1])
        ('consumer', True)
    """
    from . import catalog as catalog_module
    from .sensors import from_grade

    _checks.check_latitude(latitude)
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size == 0 or np.any(times <= 0):
        raise ValueError(f"times={times.tolist()!r} must be positive times [s]")
    if not (math.isfinite(radius) and radius > 0):
        raise ValueError(f"radius={radius!r} m must be positive")
    if not (math.isfinite(horizon) and horizon >= times.max()):
        raise ValueError(f"horizon={horizon!r} s must cover the times (up to {times.max()!r} s)")
    cat = catalog or catalog_module.load()
    if not (isinstance(points, int) and points >= 10):
        raise ValueError(f"points={points!r} must be an integer >= 10")
    grid = np.unique(np.concatenate([np.geomspace(1.0, horizon, points), times]))
    at = np.searchsorted(grid, times)
    r95, reach = [], []
    for g in cat.grades:
        cov = covariance(from_grade(g, cat), grid, latitude, model=model, earth=earth)
        r95.append(cov.r95[at])
        over = np.flatnonzero(cov.r95 >= radius)
        if over.size == 0:
            reach.append(math.inf)
        elif over[0] == 0:
            reach.append(float(grid[0]))
        else:
            k = over[0]
            f = (radius - cov.r95[k - 1]) / (cov.r95[k] - cov.r95[k - 1])
            reach.append(float(grid[k - 1] + f * (grid[k] - grid[k - 1])))
    return GradeTable(
        tuple(cat.grades), times, np.array(r95), float(radius), np.array(reach), float(horizon),
        model,
    )  # fmt: skip


def sweep(
    imu: IMUSpec,
    *,
    latitude=(45 * units.DEG,),
    duration=(3600.0,),
    model=("local-level",),
    initial: InitialUncertainty | None = None,
    earth: Earth = WGS84,
):
    """Horizontal DRMS, CEP50 and R95 at the end of each combination of latitude [rad],
    duration [s] and model, with the dominant source and its share of the variance: the
    what-if table of one IMU (an :class:`inspro.budget.Sweep`-like table, ``text()``,
    ``array()``). Each case is :func:`covariance` on 121 uniform times (exact at any step),
    so one model compiles once. Past 1 % of the Earth radius ``linear`` is False.

    Examples:
        >>> from inspro import covariance, sensors, units
        >>> s = covariance.sweep(sensors.from_grade("navigation"), latitude=[0.0, 1.0],
        ...                      duration=[3600.0])
        >>> len(s), bool(s.columns["R95 [m]"][0] > s.columns["DRMS [m]"][0])
        (2, True)
    """
    import itertools

    from ._table import Table, column

    def listed(v) -> list:
        return [v] if isinstance(v, (int, float, str)) else list(v)

    lats = [float(x) for x in listed(latitude)]
    durs = [float(x) for x in listed(duration)]
    models = [str(x) for x in listed(model)]
    for name, vals in (("latitude", lats), ("duration", durs), ("model", models)):
        if not vals:
            raise ValueError(f"{name}=[]: give at least one value")
    for lat in lats:
        _checks.check_latitude(lat)
    bad = [d for d in durs if not (math.isfinite(d) and d > 0)]
    if bad:
        raise ValueError(f"duration={bad[0]!r} s must be positive")
    known = registry.MODELS
    unknown = [m for m in models if m not in known]
    if unknown:
        raise ValueError(f"model={unknown[0]!r}; expected one of {', '.join(known)}")
    rows = []
    for mdl, lat, dur in itertools.product(models, lats, durs):
        cov = covariance(imu, np.linspace(0.0, dur, 121), lat, model=mdl,  # type: ignore[arg-type]
                         initial=initial, earth=earth)  # fmt: skip
        top = cov.budget_table()[0] if cov.contributions else ("-", 0.0, 0.0)
        rows.append({
            "model": mdl,
            "latitude [deg]": math.degrees(lat),
            "duration [h]": dur / 3600.0,
            "DRMS [m]": float(cov.drms[-1]),
            "CEP50 [m]": float(cov.cep50[-1]),
            "R95 [m]": float(cov.r95[-1]),
            "dominant": top[0],
            "share [%]": 100.0 * top[2],
            "linear": bool(cov.r95[-1] <= _checks.POSITION_LIMIT * float(WGS84.radius)),
        })  # fmt: skip
    keys = list(rows[0])
    return Table({k: column([r[k] for r in rows]) for k in keys}, ("",) * len(rows))
