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

import jax
import jax.numpy as jnp
import numpy as np

from .. import _assembly
from .._config import DTYPE
from .._uncertainty import radial_quantile, statistic_name
from ..local_level import Motion
from ..scenario import Scenario
from ..sensors import IMUSpec
from .aiding import Aiding, scenario_and_aiding

__all__ = ["AidedCovariance", "Outage", "aided_covariance"]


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
        return {g: _assembly.horizontal_variance(c) for g, c in self.contributions.items()}

    def budget_table(self, time: float | None = None) -> list[tuple[str, float, float]]:
        """[(group, horizontal sigma contribution [m], share of variance)] at ``time``
        (default: the end of the worst outage, else the last time), largest first."""
        k = self._time_or_worst(time)
        total = float(_assembly.horizontal_variance(self.P[k]))
        rows = []
        for g, c in self.contributions.items():
            var = float(_assembly.horizontal_variance(c[k]))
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
        statistic = statistic_name(statistic)
        k = self._time_or_worst(time)
        names = list(self.contributions)
        h = _assembly.HORIZONTAL
        c = jnp.asarray(np.stack([self.contributions[g][k, h, h] for g in names]))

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
        statistic = statistic_name(statistic)
        y = getattr(self, statistic)
        inside = (self.t >= outage.start) & (self.t <= outage.end) & (y > radius)
        idx = np.flatnonzero(inside)
        return float(self.t[idx[0]] - outage.start) if idx.size else math.inf


# --- the analysis ---------------------------------------------------------------------------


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
    return covariance_of(run if budget else _assembly.merged(run), budget=budget)


def prepare_run(scenario: Scenario, aiding: Aiding) -> _assembly.Prepared:
    """The run of a checked scenario and aiding (:func:`inspro.aided.aiding.scenario_and_aiding`),
    shared by the covariance, the Monte Carlo and the gradients."""
    return _assembly.prepare_run(scenario, aiding.measurements, aiding.filter)


def covariance_of(run: _assembly.Prepared, *, budget: bool = True) -> AidedCovariance:
    """:func:`aided_covariance` of a run already prepared (:func:`prepare_run`; merged into
    one group when ``budget`` is False), so a caller that needs the run too (the Monte Carlo)
    prepares it once."""
    sol = _assembly.solve(run, budget=budget)
    lay, t = run.layout, run.t
    n_bias = lay.biases.stop - lay.biases.start
    bias, bias_f = sol.sigma[:, :n_bias], sol.sigma_filter[:, :n_bias]
    aid_sigma = {name: sol.sigma[:, n_bias + k] for k, name in enumerate(run.aid_names)}
    drms, cep50, r95 = sol.drms, sol.cep50, sol.r95
    outages = []
    for a, b in _assembly.outage_windows(run.measurements, float(t[-1])):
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
        t, sol.outputs, sol.P, sol.P_filter, sol.contributions, bias, bias_f, aid_sigma, drms,
        cep50, r95, sol.drms_filter, tuple(outages), sol.gains,
    )  # fmt: skip
