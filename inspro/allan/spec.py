"""From fitted noise terms to the :class:`inspro.sensors.IMUSpec` the analyses use.

Per axis: random walk N -> ``random_walk``; bias instability B -> a Gauss-Markov
``instability`` sigma and ``correlation_time`` T (the closest curve, :mod:`inspro.allan.fit`);
rate random walk K -> ``rate_random_walk``. What a static log cannot give is left at zero and
said so: the turn-on bias (one log is one turn-on), scale factor and misalignment (they need
rotations or a rate table). Quantization and rate ramp have no place in the spec: they are
reported with the fit, and a ramp the data constrain is named in :func:`notes`.
"""

from __future__ import annotations

import numpy as np

from ..sensors import IMUSpec, SensorSpec
from .fit import TERMS, NoiseFit

_SYMBOL = {name: symbol for name, symbol, _alpha in TERMS}  # quantization: "Q", ...

__all__ = [
    "ACCEL_AXES",
    "GYRO_AXES",
    "RATE_UNITS",
    "TERM_UNITS",
    "floor_departure",
    "imu_spec",
    "kind_of",
    "notes",
    "term_table",
]

GYRO_AXES = ("gx", "gy", "gz")
ACCEL_AXES = ("ax", "ay", "az")


def _triad(fits: dict[str, NoiseFit], names: tuple[str, ...]) -> SensorSpec:
    present = [n for n in names if n in fits]
    if not present:
        return SensorSpec()
    if len(present) != 3:
        missing = ", ".join(n for n in names if n not in fits)
        raise ValueError(
            f"the fits cover {', '.join(present)} but not {missing}: a triad needs all three "
            "axes (or give the missing ones the values of another axis yourself)"
        )
    n, s, t, k = (np.zeros(3) for _ in range(4))
    for i, name in enumerate(names):
        f = fits[name]
        v = f.values
        n[i], k[i] = v["random_walk"], v["rate_random_walk"]
        s[i], t[i] = f.gauss_markov()
        if s[i] == 0:
            t[i] = SensorSpec.correlation_time  # no instability: the field's default
    return SensorSpec(random_walk=n, instability=s, correlation_time=t, rate_random_walk=k)


def imu_spec(fits: dict[str, NoiseFit]) -> IMUSpec:
    """The IMU spec of fits keyed by axis (``gx, gy, gz`` and / or ``ax, ay, az``): per-axis
    values of the fitted model (the curve drawn), whether or not the data pin a term down
    (the fit's intervals say which do; a term fitted to zero stays zero)."""
    unknown = [a for a in fits if a not in GYRO_AXES + ACCEL_AXES]
    if unknown:
        raise ValueError(
            f"axes {', '.join(unknown)}: an IMU spec takes gx, gy, gz, ax, ay, az "
            "(name the log's columns so)"
        )
    return IMUSpec(gyro=_triad(fits, GYRO_AXES), accel=_triad(fits, ACCEL_AXES))


def floor_departure(fit: NoiseFit) -> float:
    """The largest ratio (>= 1, either way) between the spec's curve (N, Gauss-Markov, K) and
    the fitted N + B + K model over the taus where B makes a quarter or more of the fitted
    variance; 1 where the fit has no bias instability."""
    from ..sensors import allan_deviation
    from .fit import basis

    c = fit.coefficients
    if c[2] <= 0:
        return 1.0
    tau = fit.floor_taus()
    if not len(tau):
        return 1.0
    v = fit.values
    sigma, tc = fit.gauss_markov()
    sensor = SensorSpec(
        random_walk=v["random_walk"],
        rate_random_walk=v["rate_random_walk"],
        instability=sigma,
        correlation_time=tc,
    )
    ratio = allan_deviation(sensor, tau) / np.sqrt(basis(tau)[:, 1:4] @ c[1:4])
    return float(np.exp(np.max(np.abs(np.log(ratio)))))


def notes(fits: dict[str, NoiseFit], confidence: float = 0.95) -> list[str]:
    """What the spec leaves out, in words (one line each)."""
    out = [
        "turn-on bias, scale factor and misalignment are not in a static log: set them "
        "from the datasheet"
    ]
    ramps = [a for a, f in fits.items() if f.constrained(confidence)["rate_ramp"]]
    if ramps:
        out.append(
            f"rate ramp on {', '.join(ramps)}: a trend (temperature?) the spec does not carry"
        )
    for a, f in fits.items():
        gap = floor_departure(f)
        if gap > 1.25:
            out.append(
                f"{a}: the spec's Gauss-Markov curve departs from the fitted floor by up to "
                f"x{gap:.2f} (one Gauss-Markov bump cannot follow a floor this wide)"
            )
        if f.dof > 0 and f.chi2 / f.dof > 4:
            spans = ", ".join(
                f"{_SYMBOL[name]} {lo:.3g}-{hi:.3g} s" for name, (lo, hi) in f.spans().items()
            )
            out.append(
                f"{a}: the five-term model fits poorly (chi2/dof = {f.chi2 / f.dof:.1f}; the "
                f"terms govern {spans}): look at the plot for a bump (a periodic error, a "
                "temperature cycle) or terms it cannot separate there"
            )
    return out


#: The unit each fitted term is shown in, per kind of sensor.
TERM_UNITS = {
    "gyro": {
        "quantization": "arcsec",
        "random_walk": "deg/sqrt(h)",
        "bias_instability": "deg/h",
        "rate_random_walk": "deg/h/sqrt(h)",
        "rate_ramp": "deg/h^2",
    },
    "accel": {
        "quantization": "mm/s",
        "random_walk": "m/s/sqrt(h)",
        "bias_instability": "ug",
        "rate_random_walk": "ug/sqrt(h)",
        "rate_ramp": "ug/h",
    },
}
#: The unit of the Allan deviation itself (a rate), per kind.
RATE_UNITS = {"gyro": "deg/h", "accel": "ug"}


def kind_of(axis: str) -> str:
    """``"gyro"`` for gx, gy, gz (and names starting with g), ``"accel"`` otherwise."""
    return "gyro" if axis.startswith("g") else "accel"


def term_table(fit: NoiseFit, kind: str, confidence: float = 0.95) -> dict[str, dict]:
    """Each term of ``fit`` in datasheet units: ``{name: {"value", "low", "high", "unit",
    "constrained"}}`` (low / high: the interval at ``confidence``)."""
    from ..units import to

    iv, ok = fit.interval(confidence), fit.constrained(confidence)
    out = {}
    for name, value in fit.values.items():
        unit = TERM_UNITS[kind][name]
        out[name] = {
            "value": to(value, unit),
            "low": to(iv[name][0], unit),
            "high": to(iv[name][1], unit),
            "unit": unit,
            "constrained": ok[name],
        }
    return out
