"""Sensitivity of the filtered INS to the filter's tuning: differentiate through the
re-tuned filter's whole Riccati recursion and the true covariance it leaves."""

from __future__ import annotations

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
from .lincov import prepare_run

__all__ = ["tuning_sensitivity"]


def tuning_sensitivity(
    scenario: Scenario | IMUSpec,
    aiding: Aiding | Motion | float | None = None,
    /,
    *,
    time: float,
    statistic: str = "r95",
    **front_door,
) -> dict:
    """d statistic(time) / d ln (the filter's assumed sigma) [m per unit relative change] for
    each knob of the filter's tuning: every aid's assumed noise (``"<aid name>"``), its
    assumed angle and velocity random walks (``"filter ARW"``, ``"filter VRW"``) and bias
    priors (``"filter gyro bias"``, ``"filter accel bias"``). The filter is re-tuned: its
    gains change with the knob, so this differentiates (``jax.jacfwd``) through its whole
    Riccati recursion and the true covariance it leaves. Arguments as
    :func:`aided_covariance` (``(scenario, aiding)`` or its keyword front door);
    ``statistic`` ``"drms"`` or ``"r95"``."""
    statistic = statistic_name(statistic, allowed=("drms", "r95"))
    scenario, aiding = scenario_and_aiding(scenario, aiding, front_door, "tuning_sensitivity")
    run = prepare_run(scenario, aiding)
    k = round(time / run.step)
    if not (0 <= k < len(run.t)) or abs(k * run.step - time) > 1e-9 * max(1.0, time):
        raise ValueError(f"time={time!r} s is not on the grid (0 to {run.t[-1]:g} s)")
    knobs = [mz.name for mz in run.measurements]
    rows = [mz.row_count(scenario.vertical) for mz in run.measurements]
    knobs += ["filter ARW", "filter VRW", "filter gyro bias", "filter accel bias"]
    lay = run.layout
    n_nav = lay.n_nav
    dn = run.d[lay.nav]

    def stat(log_s):
        s2 = jnp.exp(2.0 * log_s)
        a = run.arrays
        row_scale = jnp.concatenate(
            [jnp.full((r,), s2[i], DTYPE) for i, r in enumerate(rows)] or [jnp.zeros(0, DTYPE)]
        )
        j = len(rows)
        bias = jnp.ones(lay.m, DTYPE)  # the aids' own states keep their priors
        bias = bias.at[lay.gyro_bias].set(s2[j + 2]).at[lay.accel_bias].set(s2[j + 3])
        a = a._replace(
            r_f=a.r_f * jnp.sqrt(row_scale[:, None] * row_scale[None, :]),
            arw2_f=a.arw2_f * s2[j], vrw2_f=a.vrw2_f * s2[j + 1],
            p0_f=a.p0_f * jnp.sqrt(bias[:, None] * bias[None, :]),
            qc_f=a.qc_f * jnp.sqrt(bias[:, None] * bias[None, :]),
        )  # fmt: skip
        true, _f, _d, _df, _k = _assembly.run_steps(run.spec, run.xs, a, n_nav)
        h = lay.horizontal
        p = true[k].sum(0)[h, h] / (dn[h, None] * dn[None, h])
        if statistic == "drms":
            return jnp.sqrt(p[0, 0] + p[1, 1])
        return radial_quantile(p, 0.95)

    grad = np.asarray(jax.jit(jax.jacfwd(stat))(jnp.zeros(len(knobs), DTYPE)))
    return dict(zip(knobs, grad.tolist(), strict=True))
