"""From an IMU log to a spec: Allan deviation, the IEEE 952 noise fit, logs and specs.

- :func:`deviation` (:mod:`.deviation`): overlapping Allan deviation per axis, gaps, EDF and
  chi-square intervals, in bounded memory;
- :func:`deviations` (:mod:`.variances`): the non-overlapping and overlapping Allan,
  modified, time, Hadamard and total deviations, with their EDF and intervals (NBS14-checked);
- :func:`fit` (:mod:`.fit`): quantization, random walk, bias instability, rate random walk
  and rate ramp by generalised least squares (the estimates' correlation included), with
  score-type intervals and which terms the data constrain;
- :func:`read_log` (:mod:`.logs`): CSV / NumPy logs with units, rates or increments, gaps;
- :func:`imu_spec` (:mod:`.spec`): an :class:`inspro.sensors.IMUSpec` from the fits, per axis,
  bias instability as the Gauss-Markov process the analyses use;
- :func:`simulate` (:mod:`.simulate`): synthetic logs with known terms.

Examples:
    >>> from inspro import allan, units
    >>> y = allan.simulate(1 << 16, 100.0, random_walk=0.15 * units.DEG_PER_SQRT_HOUR, seed=1)
    >>> f = allan.fit(allan.deviation(y, 100.0, axes=("gx",)), "gx")
    >>> round(units.to(f.values["random_walk"], "deg/sqrt(h)"), 2)
    0.15
"""

from .deviation import MAX_PER_OCTAVE, AllanDeviation, chi2_interval, deviation, edf, tau_grid
from .fit import GM_PEAK, TERMS, NoiseFit, basis, fit, gauss_markov_avar, model_deviation
from .logs import Log, parse_rate, parse_units, read_log
from .simulate import simulate
from .spec import (
    ACCEL_AXES,
    GYRO_AXES,
    RATE_UNITS,
    TERM_UNITS,
    floor_departure,
    imu_spec,
    kind_of,
    notes,
    term_table,
)
from .variances import KINDS as DEVIATIONS
from .variances import Deviations, deviation_edf, deviations

__all__ = [
    "ACCEL_AXES",
    "DEVIATIONS",
    "GM_PEAK",
    "GYRO_AXES",
    "MAX_PER_OCTAVE",
    "RATE_UNITS",
    "TERMS",
    "TERM_UNITS",
    "AllanDeviation",
    "Deviations",
    "Log",
    "NoiseFit",
    "basis",
    "chi2_interval",
    "deviation",
    "deviation_edf",
    "deviations",
    "edf",
    "fit",
    "floor_departure",
    "gauss_markov_avar",
    "imu_spec",
    "kind_of",
    "model_deviation",
    "notes",
    "parse_rate",
    "parse_units",
    "read_log",
    "simulate",
    "tau_grid",
    "term_table",
]
