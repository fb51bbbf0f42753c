"""The 12-source 3D budget case shared by the benchmark (not a test helper)."""

import numpy as np

from inspro import budget, local_level, units

AXES = "xyz"
NED = "NED"


def sources_3d(duration: float, latitude: float, points: int):
    """(times, {name: hypot(S_N, S_E)}) for 12 sources: gyro and accel biases per body axis,
    initial attitude and velocity errors per NED axis."""
    t = np.linspace(duration / points, duration, points)
    sens = local_level.sensitivity(t, latitude)
    out = {}
    for field, prefix, labels in (
        ("gyro_bias", "gyro_", AXES),
        ("accel_bias", "accel_", AXES),
        ("attitude0", "att0_", NED),
        ("velocity0", "vel0_", NED),
    ):
        s = np.asarray(getattr(sens, field))  # (T, 3 outputs, 3 sources)
        for j, lab in enumerate(labels):
            out[prefix + lab] = np.hypot(s[:, 0, j], s[:, 1, j])
    return t, out


def budgets_3d():
    deg_h, ug = units.DEG_PER_HOUR, units.MICRO_G
    src = {}
    for a in AXES:
        src["gyro_" + a] = budget.SourceBudget(
            0.01 * deg_h, 25e3, lower=1e-4 * deg_h, upper=100 * deg_h
        )
        src["accel_" + a] = budget.SourceBudget(50 * ug, 8e3, lower=1 * ug, upper=1e4 * ug)
    for a in NED:
        src["att0_" + a] = budget.SourceBudget(
            10 * units.ARCSEC, 3e3, lower=0.5 * units.ARCSEC, upper=1e4 * units.ARCSEC
        )
        src["vel0_" + a] = budget.SourceBudget(0.05, 1e3, lower=1e-3, upper=10.0)
    return src
