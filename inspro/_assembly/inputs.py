"""A run's inputs (private): the motion's environment at every step, the aids' measurement
schedule and outage windows, the filter's bias model, the memory a run keeps."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from .. import _checks, _linear, local_level
from .._config import DTYPE
from ..earth import Earth
from ..local_level import Legs, Motion
from ..local_level.motion import step_environment
from ..scenario import Scenario
from ..sensors import IMUSpec
from .layout import Layout


def environment(trajectory_or_latitude, t, attitude, earth: Earth):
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


def schedule(measurements, t, vertical):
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


def outage_windows(measurements, t_end):
    spans = sorted({w for mz in measurements for w in mz.outages})
    return [(a, min(b, t_end)) for a, b in spans if a < t_end]


def bias_model(imu: IMUSpec):
    """The filter's bias states (gyro x y z, accel x y z) from its assumed IMU: (P0, decay
    1/tau [1/s], q) per state (:class:`inspro.aided.FilterDesign` states the rule)."""
    p0, decay, q = [], [], []
    for triad in ("gyro", "accel"):
        spec = getattr(imu, triad)
        b, s, tau = spec.axes("bias"), spec.axes("instability"), spec.axes("correlation_time")
        k = spec.axes("rate_random_walk")
        for a in range(3):
            p0.append(b[a] ** 2 + s[a] ** 2)
            gm = s[a] > 0 and b[a] == 0
            decay.append(1.0 / tau[a] if gm else 0.0)
            q.append((_linear.gauss_markov_psd(s[a], tau[a]) if s[a] > 0 else 0.0) + k[a] ** 2)
    return np.array(p0), np.array(decay), np.array(q)


def run_bytes(steps: int, groups: int, n_nav: int, m: int) -> float:
    """An upper estimate of the memory [bytes] a run of ``steps`` keeps: at every step each
    source group's navigation covariance (the budget), the filter's, their copies in the
    result, the step's inputs. Measured: 6.6 kB a step for 8 groups of 7 navigation states
    (a 2 h and an 8 h run of one mission); this gives 13 kB."""
    return (steps + 1) * 8.0 * (2.5 * (groups + 1) * n_nav**2 + 2.0 * m**2 + 200.0)


def check_memory(scenario: Scenario, groups: int, lay: Layout) -> None:
    """Refuse, before anything is allocated, a run of ``groups`` source groups that would
    not fit in memory."""
    need = run_bytes(scenario.steps, groups, lay.n_nav, lay.m)
    have = _checks.available_memory()
    if need > have:
        raise ValueError(
            f"duration {scenario.duration:g} s at step {scenario.step:g} s is {scenario.steps:,} "
            f"steps: the run would keep about {need / 1e9:.3g} GB ({groups} source groups at "
            f"every step); about {have / 1e9:.3g} GB is available: take a longer step or a "
            "shorter mission"
        )
