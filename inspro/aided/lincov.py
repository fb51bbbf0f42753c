r"""Linear covariance analysis of a Kalman-filtered INS (truth model vs filter design).

The truth is the 3D error model augmented with every error source of an
:class:`inspro.sensors.IMUSpec` (:mod:`inspro.local_level.augmented`); the filter carries
the navigation errors and one bias per sensor axis (:class:`~inspro.aided.FilterDesign`),
with gains from its own Riccati recursion. With those gains fixed, the true estimation
error e = T x - x^ obeys a linear recursion (``inspro._linear.filtered``), so its covariance
follows exactly through every propagation (exact discretisation at the midpoint of each
IMU step) and update, and each independent source group (initial errors, each noise, each
aid's measurement noise) is run as its own batch member: the contributions add to the
total exactly, the error budget of the filtered system.

References: P. S. Maybeck, *Stochastic Models, Estimation and Control*, vol. 1, Academic
Press 1979, ch. 6 (performance analysis of suboptimal filters); A. Gelb (ed.), *Applied
Optimal Estimation*, MIT Press 1974, ch. 7 (error budgets); D. K. Geller, "Linear covariance
techniques for orbital rendezvous analysis and autonomous onboard mission planning",
J. Guidance, Control & Dynamics 29(6), 2006.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .. import _checks, _linear, local_level
from .._config import DTYPE, ensure_x64
from .._uncertainty import radial_quantile
from ..earth import Earth
from ..local_level import Legs, Motion
from ..local_level.augmented import AugmentedModel, GroupNoise, SensorState
from ..local_level.dynamics import STATE_INDEX
from ..local_level.motion import step_environment
from ..scenario import Scenario
from ..sensors import IMUSpec
from .aiding import Aiding, scenario_and_aiding
from .design import FilterDesign

__all__ = ["AidedCovariance", "Outage", "aided_covariance"]


class _Spec(NamedTuple):
    """The static part of a run (a jit static argument): structure, not numbers."""

    vertical: str
    sensors: tuple[SensorState, ...]
    correlation_time: tuple[float, ...]
    measurements: tuple[tuple[type, tuple], ...]
    aid_counts: tuple[int, ...]
    aid_decay: tuple[float, ...]
    n_truth_groups: int
    noisy: tuple[int, ...]
    constant: bool
    squarings: int
    order: int


class RunArrays(NamedTuple):
    """The numbers of a run (a pytree of JAX arrays, traced: new values, same program).
    Scaled coordinates: a state x is stored as d * x (``d``, ``d_f`` the truth's and the
    filter's scales); the truth has one batch member per source group."""

    earth: Earth
    tau: jax.Array  # the baro loop's time constant [s]
    dt: jax.Array  # the step [s]
    d: jax.Array  # (n,) the truth's state scales
    d_f: jax.Array  # (m,) the filter's
    p0: jax.Array  # (groups, n, n) each group's initial covariance (scaled)
    qc: jax.Array  # (noise groups, n, n) continuous process noise of the sensor states
    arw2: jax.Array  # (noise groups, 3) angle random walk^2 [rad^2/s] of each group
    vrw2: jax.Array  # (noise groups, 3) velocity random walk^2 [m^2/s^3]
    r: jax.Array  # (groups, rows, rows) each group's measurement noise
    p0_f: jax.Array  # (m, m) the filter's prior (scaled)
    qc_f: jax.Array  # (m, m) its bias states' process noise
    arw2_f: jax.Array  # (3,) its assumed angle random walk^2
    vrw2_f: jax.Array  # (3,) its assumed velocity random walk^2
    decay_f: jax.Array  # (m - n_nav,) 1/tau of its bias and aid states [1/s]
    r_f: jax.Array  # (rows, rows) its assumed measurement noise
    tmap: jax.Array  # (m, n): filter state i estimates (T x)_i


class _Prepared(NamedTuple):
    spec: _Spec
    xs: tuple
    arrays: RunArrays
    t: np.ndarray
    names: tuple
    groups: list
    measurements: tuple
    d: np.ndarray
    d_f: np.ndarray
    n_nav: int
    step: float
    aid_names: tuple


@dataclasses.dataclass(frozen=True)
class Outage:
    """One outage of the aiding and the filtered INS's error through it (SI).

    Attributes:
        start: when the outage begins [s].
        end: when it ends [s].
        drms: horizontal DRMS at its end [m].
        cep50: horizontal CEP50 at its end [m].
        r95: horizontal R95 at its end [m].
        max_r95: the largest R95 within it [m].
        bias_sigma: (6,) true 1-sigma estimation error of the gyro [rad/s] and
            accelerometer [m/s^2] biases (x, y, z) when it began.
    """

    start: float
    end: float
    drms: float
    cep50: float
    r95: float
    max_r95: float
    bias_sigma: np.ndarray


@dataclasses.dataclass(frozen=True)
class AidedCovariance:
    """Result of :func:`aided_covariance` (SI).

    Attributes:
        t: (T,) times [s] (every IMU step).
        outputs: the navigation states' names (rows of ``P``).
        P: (T, n, n) true covariance of the estimation error of the navigation states
            (after each step's update).
        P_filter: (T, n, n) the filter's own covariance of them.
        contributions: ``{group: (T, n, n)}`` per independent source group; they add to P.
        bias_sigma, bias_sigma_filter: (T, 6) true / filter 1-sigma of the bias states'
            estimation error (gyro x y z [rad/s], accel x y z [m/s^2]).
        aid_sigma: ``{state: (T,)}`` true 1-sigma estimation error of the aids' own states
            (odometer scale factor, baro bias [m], GNSS lever arm x y z [m]).
        drms, cep50, r95: (T,) horizontal error statistics (2-D correlated normal) [m];
        drms_filter: (T,) the filter's own DRMS [m].
        outages: the :class:`Outage` statistics, one per outage of the aids.
        gains: (T - 1, m, r) the filter's gains per step (scaled coordinates).
    """

    t: np.ndarray
    outputs: tuple
    P: np.ndarray
    P_filter: np.ndarray
    contributions: dict
    bias_sigma: np.ndarray
    bias_sigma_filter: np.ndarray
    aid_sigma: dict
    drms: np.ndarray
    cep50: np.ndarray
    r95: np.ndarray
    drms_filter: np.ndarray
    outages: tuple
    gains: np.ndarray | None = dataclasses.field(repr=False, default=None)

    @property
    def consistency(self) -> np.ndarray:
        """(T,) true DRMS / the filter's own DRMS: > 1 where the filter is overconfident."""
        return self.drms / np.maximum(self.drms_filter, 1e-300)

    def overconfidence(self, tol: float = 1e-6) -> tuple[float, float | None]:
        """The largest :attr:`consistency` after the first time, and the first time [s] it is
        reached (to 1e-9 relative), or None for the time where it does not exceed 1 by more
        than ``tol``: a ratio of 1 to round-off is a consistent filter, and the time of its
        maximum would be the argmax of round-off."""
        ratio = self.consistency[1:]
        worst = float(np.max(ratio))
        if worst <= 1.0 + tol:
            return worst, None
        j = int(np.flatnonzero(ratio >= worst * (1.0 - 1e-9))[0])
        return worst, float(self.t[1 + j])

    def index(self, time: float) -> int:
        """The grid index of ``time`` [s] (a time of the grid, to 1e-9 s)."""
        k = int(np.argmin(np.abs(self.t - time)))
        if abs(self.t[k] - time) > 1e-9 * max(1.0, abs(time)):
            raise ValueError(
                f"time={time!r} s is not on the grid (0 to {self.t[-1]:g} s every "
                f"{self.t[1] - self.t[0]:g} s)"
            )
        return k

    @property
    def horizontal_variance(self) -> dict:
        """``{group: (T,)}`` each source group's horizontal error variance [m^2] (N + E);
        they add to the total's."""
        return {g: c[:, 0, 0] + c[:, 1, 1] for g, c in self.contributions.items()}

    def budget_table(self, time: float | None = None) -> list[tuple[str, float, float]]:
        """[(group, horizontal sigma contribution [m], share of variance)] at ``time``
        (default: the end of the worst outage, else the last time), largest first."""
        k = self._time_or_worst(time)
        total = float(self.P[k, 0, 0] + self.P[k, 1, 1])
        rows = []
        for g, c in self.contributions.items():
            var = float(c[k, 0, 0] + c[k, 1, 1])
            rows.append((g, math.sqrt(max(var, 0.0)), var / total if total > 0 else 0.0))
        return sorted(rows, key=lambda r: -r[1])

    def _time_or_worst(self, time):
        if time is None:
            time = max(self.outages, key=lambda o: o.r95).end if self.outages else self.t[-1]
        return self.index(time)

    def spec_sensitivity(self, time: float | None = None, statistic: str = "r95") -> dict:
        """d statistic / d ln sigma of each source group [m per unit relative change] at
        ``time`` (default: the end of the worst outage), the filter's gains fixed.

        With the gains fixed the true covariance is linear in every source's variance,
        P = sum_g s_g^2 C_g (s_g the group's sigma relative to the analysed one), so the
        statistic is a function of the s_g whose gradient at s = 1 ``jax.grad`` takes through
        the 2-D radial quantile: exact, no re-run. Multiply by a relative change (0.1 for a
        10 % better spec) for the statistic's change."""
        if statistic not in ("drms", "cep50", "r95"):
            raise ValueError(f"statistic={statistic!r}; expected 'drms', 'cep50' or 'r95'")
        k = self._time_or_worst(time)
        names = list(self.contributions)
        c = jnp.asarray(np.stack([self.contributions[g][k, :2, :2] for g in names]))

        def stat(scales):
            p = jnp.einsum("g,gij->ij", scales**2, c)
            if statistic == "drms":
                return jnp.sqrt(p[0, 0] + p[1, 1])
            return radial_quantile(p, 0.5 if statistic == "cep50" else 0.95)

        grad = np.asarray(jax.grad(stat)(jnp.ones(len(names), DTYPE)))
        return dict(zip(names, grad.tolist(), strict=True))

    def time_to_exceed(self, radius: float, outage: Outage, statistic: str = "r95") -> float:
        """First time [s] after the outage began at which ``statistic`` (``"drms"``,
        ``"cep50"`` or ``"r95"``) exceeds ``radius`` [m]; inf if it stays below."""
        if statistic not in ("drms", "cep50", "r95"):
            raise ValueError(f"statistic={statistic!r}; expected 'drms', 'cep50' or 'r95'")
        y = getattr(self, statistic)
        inside = (self.t >= outage.start) & (self.t <= outage.end) & (y > radius)
        idx = np.flatnonzero(inside)
        return float(self.t[idx[0]] - outage.start) if idx.size else math.inf


# --- the model of one step ------------------------------------------------------------------


def _truth_model(spec: _Spec) -> AugmentedModel:
    return _truth_model_of(spec.vertical, spec.sensors, spec.correlation_time)


def _truth_model_of(vertical: str, sensors: tuple, correlation_time: tuple) -> AugmentedModel:
    """The truth model's structure (what :func:`inspro.local_level.augmented_matrix` reads)
    from hashable parts: the static of a compiled program."""
    nav = STATE_INDEX[vertical]
    return AugmentedModel(
        vertical,  # type: ignore[arg-type]
        nav,
        (),
        sensors,
        np.asarray(correlation_time, dtype=float),
        {},
        np.ones(len(nav) + len(sensors)),
    )


def _nav_noise(g_gyro, g_acc, arw2, vrw2):
    """G diag(N^2) G^T on the navigation block, batched over groups (G, n_nav, n_nav)."""
    return jnp.einsum("ia,ga,ja->gij", g_gyro, arw2, g_gyro) + jnp.einsum(
        "ia,ga,ja->gij", g_acc, vrw2, g_acc
    )


def step_matrices(spec: _Spec, x, a):
    """The :class:`inspro._linear.FilteredSteps` of one step from its environment ``x`` and
    the run's arrays ``a`` (scaled coordinates)."""
    model = _truth_model(spec)
    n_nav, n_core = model.n_nav, model.n
    n_aid = len(spec.aid_decay)
    n = n_core + n_aid
    env, end, omega, mask = x
    f_core, gm = local_level.augmented_matrix(model, env, a.earth, a.tau, omega)
    aid = np.arange(n_core, n)
    f = jnp.zeros((n, n), DTYPE).at[:n_core, :n_core].set(f_core)
    f = f.at[aid, aid].set(-jnp.asarray(spec.aid_decay, DTYPE))
    d, df = a.d, a.d_f
    fs = d[:, None] * f / d[None, :]
    g_gyro, g_acc = gm[:, 0:3], gm[:, 3:6]
    # process noise only for the groups that have some (random constants have none)
    idx = np.asarray(spec.noisy, dtype=int)
    nav_q = _nav_noise(g_gyro, g_acc, a.arw2[idx], a.vrw2[idx])
    qc = a.qc[idx].at[:, :n_nav, :n_nav].add(nav_q)
    qcs = d[None, :, None] * qc * d[None, None, :]
    phi, qd = _linear.discretize_series(fs, qcs, a.dt, spec.squarings, spec.order)
    m = n_nav + 6 + n_aid
    ff = jnp.zeros((m, m), DTYPE).at[:n_nav, :n_nav].set(f[:n_nav, :n_nav])
    ff = ff.at[:n_nav, n_nav : n_nav + 3].set(g_gyro).at[:n_nav, n_nav + 3 : n_nav + 6].set(g_acc)
    ff = ff.at[jnp.arange(n_nav, m), jnp.arange(n_nav, m)].set(-a.decay_f)
    qf = a.qc_f.at[:n_nav, :n_nav].add(_nav_noise(g_gyro, g_acc, a.arw2_f[None], a.vrw2_f[None])[0])
    ffs = df[:, None] * ff / df[None, :]
    phi_f, qd_f = _linear.discretize_series(
        ffs, (df[:, None] * qf * df[None, :])[None], a.dt, spec.squarings, spec.order
    )
    nav_cols = jnp.array(STATE_INDEX[spec.vertical])
    blocks, col = [], 0
    for (cls, geometry), count in zip(spec.measurements, spec.aid_counts, strict=True):
        mz = cls(**dict(geometry))
        h_nav = mz.rows(end, a.earth, spec.vertical)[:, nav_cols]
        h_aid = jnp.zeros((h_nav.shape[0], n_aid), DTYPE)
        if count:
            h_aid = h_aid.at[:, col : col + count].set(mz.state_rows(end, a.earth, spec.vertical))
        col += count
        blocks.append((h_nav, h_aid))
    r = sum(b[0].shape[0] for b in blocks)
    h_nav = jnp.concatenate([b[0] for b in blocks]) if blocks else jnp.zeros((0, n_nav), DTYPE)
    h_aid = jnp.concatenate([b[1] for b in blocks]) if blocks else jnp.zeros((0, n_aid), DTYPE)
    h = jnp.zeros((r, n), DTYPE).at[:, :n_nav].set(h_nav).at[:, n_core:].set(h_aid)
    h_f = jnp.zeros((r, m), DTYPE).at[:, :n_nav].set(h_nav).at[:, n_nav + 6 :].set(h_aid)
    h, h_f = h / d[None, :], h_f / df[None, :]
    return _linear.FilteredSteps(phi, qd, phi_f, qd_f[0], h, h_f, a.r, a.r_f, mask)


def run_steps(spec: _Spec, xs, a, n_keep: int, remat: bool = False):
    """Scan the steps; returns :func:`inspro._linear.report`'s outputs stacked, and the gains.
    ``remat``: recompute each step's matrices in a reverse-mode derivative instead of keeping
    them (memory of the carry per step, not of the series' terms)."""
    maybe = jax.checkpoint if remat else (lambda f: f)
    carry = _linear.initial(a.p0, a.p0_f, a.tmap)
    first = _linear.report(carry, n_keep)

    if spec.constant:  # the same step every time: build it once
        fixed = step_matrices(spec, (xs[0], xs[1], xs[2], xs[3][0]), a)

        @maybe
        def body(c, mask):
            c, k = _linear.advance(c, fixed._replace(mask=mask), a.tmap, spec.noisy)
            return c, (_linear.report(c, n_keep), k)

        _, (outs, ks) = lax.scan(body, carry, xs[3])
    else:

        @maybe
        def body(c, x):
            c, k = _linear.advance(c, step_matrices(spec, x, a), a.tmap, spec.noisy)
            return c, (_linear.report(c, n_keep), k)

        _, (outs, ks) = lax.scan(body, carry, xs)
    stacked = tuple(jnp.concatenate([f[None], o], axis=0) for f, o in zip(first, outs, strict=True))
    return (*stacked, ks)


_run_jit = jax.jit(run_steps, static_argnames=("spec", "n_keep", "remat"))


# --- inputs ---------------------------------------------------------------------------------


def _environment(trajectory_or_latitude, t, attitude, earth: Earth):
    """(constant, env at the step midpoints, env at the step ends with the body rate
    ``"rate"`` [rad/s, body axes] the lever arms need, each step's mean omega_nb [rad/s,
    NED]: its rotation over the step / dt, so a bank entered between samples counts whole
    whatever the sample rate; :func:`inspro.local_level.motion.step_environment`)."""
    keys = ("lat", "alt", "vel", "force", "euler")
    if isinstance(trajectory_or_latitude, Legs) and not trajectory_or_latitude.constant:
        return (False, *step_environment(trajectory_or_latitude, t, earth))
    if isinstance(trajectory_or_latitude, Motion) and not trajectory_or_latitude.constant:
        traj = trajectory_or_latitude
        mids = 0.5 * (t[1:] + t[:-1])
        env = traj.sample(mids, earth)
        at = traj.sample(t, earth)
        end = {k: v[1:] for k, v in at.items()}
        h = min(0.05, 0.25 * float(t[1] - t[0]))
        omega = local_level.mean_turn_rate(jnp.asarray(at["euler"], DTYPE), jnp.asarray(t, DTYPE))
        end["rate"] = traj.body_rate(t[1:], earth, h)
        return (
            False,
            {k: jnp.asarray(env[k], DTYPE) for k in keys},
            {k: jnp.asarray(end[k], DTYPE) for k in (*keys, "rate")},
            jnp.asarray(omega, DTYPE),
        )
    if isinstance(trajectory_or_latitude, Motion):
        s = trajectory_or_latitude.sample(np.array([0.0]), earth)
        env = {k: jnp.asarray(s[k][0], DTYPE) for k in keys}
    else:
        _checks.check_latitude(trajectory_or_latitude)
        g = float(earth.gravity_at(float(trajectory_or_latitude)))
        env = {
            "lat": jnp.asarray(float(trajectory_or_latitude), DTYPE),
            "alt": jnp.zeros((), DTYPE),
            "vel": jnp.zeros(3, DTYPE),
            "force": jnp.asarray([0.0, 0.0, -g], DTYPE),
            "euler": jnp.asarray(attitude, DTYPE),
        }
    end = {**env, "rate": jnp.asarray(local_level.body_rate(env, earth), DTYPE)}
    return True, env, end, jnp.zeros(3, DTYPE)


def _schedule(measurements, t, vertical):
    """(K, r) masks: a row is measured at t_k when the aid is available and t_k reaches its
    next sample time (every 1/rate)."""
    cols = []
    for mz in measurements:
        n_prev = np.floor(t[:-1] * mz.rate + 1e-9)
        n_here = np.floor(t[1:] * mz.rate + 1e-9)
        on = (n_here > n_prev) & mz.available(t[1:])
        cols += [on] * mz.row_count(vertical)
    if not cols:
        return np.zeros((len(t) - 1, 0))
    return np.stack(cols, axis=1).astype(float)


def _outage_windows(measurements, t_end):
    spans = sorted({w for mz in measurements for w in mz.outages})
    return [(a, min(b, t_end)) for a, b in spans if a < t_end]


def aided_covariance(
    scenario: Scenario | IMUSpec,
    aiding: Aiding | Motion | float | None = None,
    /,
    *,
    budget: bool = True,
    **front_door,
) -> AidedCovariance:
    """True and filter covariance of a Kalman-filtered INS, and each source's contribution.

    Called as ``aided_covariance(scenario, aiding)`` (an :class:`inspro.Scenario` and an
    :class:`Aiding`) or through its keyword front door ``aided_covariance(imu, motion,
    measurements=..., duration=..., step=..., filter=..., initial=..., vertical=...,
    attitude=..., baro_time_constant=..., earth=...)``, which builds the two (the fields
    are documented there: every field of the true IMU spec is a truth state or noise; the
    dynamics are discretised exactly at each step's midpoint; ``vertical`` ``"none"``
    (altitude aided) or ``"free"``).

    Args:
        scenario: the :class:`inspro.Scenario` (or, at the front door, the true IMU).
        aiding: the :class:`Aiding` (default: none; at the front door, the motion).
        budget: run every source group separately (the error budget; default) or all
            together in one (``contributions`` then has the single entry ``"total"``).

    Returns:
        :class:`AidedCovariance`.

    Examples:
        >>> from inspro import aided, sensors, units
        >>> imu = sensors.IMUSpec.from_datasheet(gyro_bias="1 deg/h", accel_bias="1 mg",
        ...                                      arw="0.1 deg/sqrt(h)")
        >>> gnss = aided.GNSSPosition(sigma=2.0, rate=1.0, outages=[(600.0, 660.0)])
        >>> c = aided.aided_covariance(imu, 45 * units.DEG, measurements=[gnss], duration=660.0,
        ...                            initial=aided.InitialUncertainty(attitude=1e-3))
        >>> o = c.outages[0]
        >>> bool(o.r95 > 2 * c.r95[c.index(600.0)])   # the drift through 60 s without GNSS
        True
    """
    run = prepare_run(*scenario_and_aiding(scenario, aiding, front_door, "aided_covariance"))
    return covariance_of(run if budget else merged(run), budget=budget)


def covariance_of(run: _Prepared, *, budget: bool = True) -> AidedCovariance:
    """:func:`aided_covariance` of a run already prepared (:func:`prepare_run`; merged into
    one group when ``budget`` is False), so a caller that needs the run too (the Monte Carlo)
    prepares it once."""
    spec, xs, arrays, t = run.spec, run.xs, run.arrays, run.t
    groups, measurements, d, d_f, n_nav = run.groups, run.measurements, run.d, run.d_f, run.n_nav
    true, filt_p, diag, diag_f, ks = _run_jit(spec, xs, arrays, n_keep=n_nav)
    dn = d[:n_nav]
    unscale = 1.0 / (dn[:, None] * dn[None, :])
    true = np.asarray(true) * unscale
    contributions = {name: true[:, g] for g, name in enumerate(groups)}
    if budget:
        for j, mz in enumerate(measurements):
            contributions[mz.name] = true[:, len(groups) + j]
    total = true.sum(axis=1)
    p_f = np.asarray(filt_p) * unscale
    sig = np.sqrt(np.maximum(np.asarray(diag)[:, n_nav:], 0.0)) / d_f[n_nav:]
    sig_f = np.sqrt(np.maximum(np.asarray(diag_f)[:, n_nav:], 0.0)) / d_f[n_nav:]
    bias, bias_f = sig[:, :6], sig_f[:, :6]
    aid_sigma = {name: sig[:, 6 + k] for k, name in enumerate(run.aid_names)}
    cov2 = total[:, :2, :2]
    drms = np.sqrt(np.maximum(total[:, 0, 0] + total[:, 1, 1], 0.0))
    cep50 = np.asarray(radial_quantile(cov2, 0.5))
    r95 = np.asarray(radial_quantile(cov2, 0.95))
    drms_f = np.sqrt(np.maximum(p_f[:, 0, 0] + p_f[:, 1, 1], 0.0))
    outages = []
    for a, b in _outage_windows(measurements, float(t[-1])):
        ka, kb = round(a / run.step), round(b / run.step)
        outages.append(
            Outage(
                a,
                b,
                float(drms[kb]),
                float(cep50[kb]),
                float(r95[kb]),
                float(np.max(r95[ka : kb + 1])),
                bias[ka],
            )
        )
    return AidedCovariance(
        t, run.names, total, p_f, contributions, bias, bias_f, aid_sigma, drms, cep50, r95,
        drms_f, tuple(outages), np.asarray(ks),
    )  # fmt: skip


def prepare_run(scenario: Scenario, aiding: Aiding) -> _Prepared:
    """The arrays of a run (shared by the covariance, the Monte Carlo and the gradients),
    from a checked scenario and aiding (:func:`inspro.aided.aiding.scenario_and_aiding`)."""
    ensure_x64()
    imu, earth, vertical, step = scenario.imu, scenario.earth, scenario.vertical, scenario.step
    filt, measurements = aiding.filter, aiding.measurements
    t = scenario.times
    init = scenario.initial
    truth = local_level.augmented_model(imu, init, vertical, earth)
    f_imu = filt.imu or imu
    f_init = filt.initial or init
    aid = [st for mz in measurements for st in mz.aid_states(earth)]
    n_nav, n_core = truth.n_nav, truth.n
    n_aid = len(aid)
    n = n_core + n_aid
    m = n_nav + 6 + n_aid
    # --- groups: the truth's, then one per aid's measurement noise
    sig_true = [mz.sigmas(vertical) for mz in measurements]
    assumed = filt.measurement_sigma or {}
    sig_filt = [
        np.broadcast_to(
            np.asarray(assumed.get(mz.name, mz.sigma), float), (mz.row_count(vertical),)
        )
        for mz in measurements
    ]
    r_rows = sum(len(s) for s in sig_true)
    groups = [(name, _padded(grp, n)) for name, grp in truth.groups.items()]
    for label in dict.fromkeys(st.label for st in aid):  # the aids' own error states
        p0_a, qc_a = np.zeros((n, n)), np.zeros((n, n))
        for k, st in enumerate(aid):
            if st.label == label:
                j = n_core + k
                p0_a[j, j] = st.sigma**2
                if math.isfinite(st.tau):
                    qc_a[j, j] = _linear.gauss_markov_psd(st.sigma, st.tau)
        groups.append((label, GroupNoise(p0_a, qc_a, np.zeros(3), np.zeros(3))))
    n_groups = len(groups) + len(measurements)
    if n_groups == 0:
        raise ValueError("nothing to analyse: the IMU spec, initial errors and aids are all zero")
    d = np.concatenate([truth.scale, [st.scale for st in aid]])
    e64 = jax.tree.map(lambda x: jnp.asarray(x, DTYPE), earth)
    p0 = np.zeros((n_groups, n, n))
    qc = np.zeros((n_groups - len(measurements), n, n))
    arw2 = np.zeros((n_groups - len(measurements), 3))
    vrw2 = np.zeros_like(arw2)
    for g, (_name, grp) in enumerate(groups):
        p0[g] = d[:, None] * grp.p0 * d[None, :]
        qc[g], arw2[g], vrw2[g] = grp.qc, grp.arw2, grp.vrw2
    r = np.zeros((n_groups, r_rows, r_rows))
    row = 0
    for j, s in enumerate(sig_true):
        sl = slice(row, row + len(s))
        r[len(groups) + j, sl, sl] = np.diag(s**2)
        row += len(s)
    r_f = np.diag(np.concatenate(sig_filt) ** 2) if measurements else np.zeros((0, 0))
    # --- the filter
    b_p0, b_decay, b_q = FilterDesign.bias_model(f_imu)
    aid_decay = np.array([1 / st.tau if math.isfinite(st.tau) else 0.0 for st in aid])
    b_p0 = np.concatenate([b_p0, [st.sigma**2 for st in aid]])
    b_q = np.concatenate(
        [
            b_q,
            [
                _linear.gauss_markov_psd(st.sigma, st.tau) if dk else 0.0
                for st, dk in zip(aid, aid_decay, strict=True)
            ],
        ]
    )
    b_decay = np.concatenate([b_decay, aid_decay])
    w0, gr = float(earth.schuler_frequency), float(earth.gravity)
    d_f = np.concatenate([d[:n_nav], [1 / w0] * 3, [1 / gr] * 3, [st.scale for st in aid]])
    nav_init = local_level.augmented_model(IMUSpec(), f_init, vertical, earth).groups
    p0_f = np.zeros((m, m))
    for grp in nav_init.values():
        p0_f[:n_nav, :n_nav] += grp.p0[:n_nav, :n_nav]
    p0_f[n_nav:, n_nav:] = np.diag(b_p0)
    qc_f = np.zeros((m, m))
    qc_f[n_nav:, n_nav:] = np.diag(b_q)
    p0_f = d_f[:, None] * p0_f * d_f[None, :]
    # --- T: filter state i estimates (T x)_i
    tmap = np.zeros((m, n))
    tmap[:n_nav, :n_nav] = np.eye(n_nav)
    for j, s in enumerate(truth.sensors):
        if s.process in ("bias", "instability", "rate_random_walk"):
            i = n_nav + (0 if s.triad == "gyro" else 3) + s.axis
            tmap[i, n_nav + j] = d_f[i] / d[n_nav + j]
    for k in range(n_aid):  # the filter carries the aids' states as they are
        tmap[n_nav + 6 + k, n_core + k] = 1.0
    # --- the environment and the exact-discretisation plan
    constant, env, end, omega = _environment(scenario.motion, t, scenario.attitude, earth)
    masks = _schedule(measurements, t, vertical)
    arrays = RunArrays(
        earth=e64, tau=jnp.asarray(scenario.baro_time_constant, DTYPE),
        dt=jnp.asarray(step, DTYPE), d=jnp.asarray(d), d_f=jnp.asarray(d_f),
        p0=jnp.asarray(p0), qc=jnp.asarray(qc), arw2=jnp.asarray(arw2),
        vrw2=jnp.asarray(vrw2), r=jnp.asarray(r), p0_f=jnp.asarray(p0_f),
        qc_f=jnp.asarray(qc_f), arw2_f=jnp.asarray(f_imu.gyro.axes("random_walk") ** 2),
        vrw2_f=jnp.asarray(f_imu.accel.axes("random_walk") ** 2),
        decay_f=jnp.asarray(b_decay), r_f=jnp.asarray(r_f), tmap=jnp.asarray(tmap),
    )  # fmt: skip
    structure = (vertical, truth.sensors, tuple(float(x) for x in truth.correlation_time))
    norm = _plan_norm(structure, truth.n, env, omega, constant, arrays, b_decay)
    squarings, order = _linear.series_plan(norm, step)
    spec = _Spec(
        *structure,
        tuple((type(mz), mz.geometry()) for mz in measurements),
        tuple(len(mz.aid_states(earth)) for mz in measurements),
        tuple(float(x) for x in aid_decay),
        len(groups),
        tuple(
            g
            for g, (_n, grp) in enumerate(groups)
            if np.any(grp.qc) or np.any(grp.arw2) or np.any(grp.vrw2)
        ),
        constant,
        squarings,
        order,
    )
    xs = (env, end, omega, jnp.asarray(masks, DTYPE))
    return _Prepared(
        spec, xs, arrays, t, truth.names, [name for name, _ in groups], measurements, d, d_f,
        n_nav, step, _aid_names(aid),
    )  # fmt: skip


def _aid_names(aid) -> tuple[str, ...]:
    """Labels of the aids' states, with x / y / z where a label has three."""
    counts = {lb: sum(st.label == lb for st in aid) for lb in {st.label for st in aid}}
    seen: dict[str, int] = {}
    out = []
    for st in aid:
        k = seen.get(st.label, 0)
        seen[st.label] = k + 1
        out.append(f"{st.label} {'xyz'[k]}" if counts[st.label] == 3 else st.label)
    return tuple(out)


def _padded(grp: GroupNoise, n: int) -> GroupNoise:
    """A truth group widened to n states (the aids' states after the IMU's)."""
    k = grp.p0.shape[0]
    p0, qc = np.zeros((n, n)), np.zeros((n, n))
    p0[:k, :k], qc[:k, :k] = grp.p0, grp.qc
    return GroupNoise(p0, qc, grp.arw2, grp.vrw2)


def merged(run: _Prepared) -> _Prepared:
    """The same run with every source in one group (the total only)."""
    a = run.arrays
    n = a.p0.shape[1]

    def one(x, shape):
        return x.sum(0, keepdims=True) if x.shape[0] else jnp.zeros(shape, DTYPE)

    a = a._replace(
        p0=a.p0.sum(0, keepdims=True), r=a.r.sum(0, keepdims=True), qc=one(a.qc, (1, n, n)),
        arw2=one(a.arw2, (1, 3)), vrw2=one(a.vrw2, (1, 3)),
    )  # fmt: skip
    noisy = (0,) if run.spec.noisy else ()
    return run._replace(
        spec=run.spec._replace(n_truth_groups=1, noisy=noisy), arrays=a, groups=["total"]
    )


def _step_norms(structure, env, omega, earth, tau, d):
    """||F||_1 in scaled coordinates at each step (a leading step axis on ``env``, ``omega``);
    ``structure`` = (vertical, sensors, correlation times), static; ``d`` the truth core's
    state scales (without the aids' states, so that every aiding shares the program)."""
    truth = _truth_model_of(*structure)

    def norm_at(e, w):
        f, _ = local_level.augmented_matrix(truth, e, earth, tau, w)
        return jnp.max(jnp.sum(jnp.abs(d[:, None] * f / d[None, :]), axis=0))

    return jax.vmap(norm_at)(env, omega)


# one compiled program per truth structure: the numbers are arguments, so a new run of the
# same structure (another grade, duration, step or motion) reuses it
_step_norms_jit = jax.jit(_step_norms, static_argnames=("structure",))


def _plan_norm(structure, n_core, env, omega, constant, arrays, b_decay) -> float:
    """||F||_1 in scaled coordinates, the largest over the steps (truth and filter);
    ``structure`` as :func:`_step_norms` takes it, ``n_core`` the truth's states before
    the aids'."""
    if constant:
        env, omega = jax.tree.map(lambda x: x[None], (env, omega))
    d = arrays.d[:n_core]
    norms = _step_norms_jit(structure, env, omega, arrays.earth, arrays.tau, d)
    nf = float(jnp.max(norms))
    return max(nf, float(np.max(b_decay)) if b_decay.size else 0.0) * 1.5
