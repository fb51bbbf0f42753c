"""The Allan deviation of a log as engineers read it: the estimates with their interval
band, the IEEE 952 fit, each fitted term's straight line where it governs, and the terms
read off the figure (N at tau = 1 s, B at the floor, K at tau = 3 s)."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from .. import units

#: each term: (symbol, slope of its Allan deviation on log-log axes, its label)
_LINES = {
    "quantization": ("Q", -1.0, "slope -1"),
    "random_walk": ("N", -0.5, "slope -1/2"),
    "bias_instability": ("B", 0.0, "slope 0"),
    "rate_random_walk": ("K", 0.5, "slope +1/2"),
    "rate_ramp": ("R", 1.0, "slope +1"),
}
_SHOWN = {
    "random_walk": "N",
    "bias_instability": "B",
    "rate_random_walk": "K",
    "quantization": "Q",
    "rate_ramp": "R",
}


def allan_fit(adev, fits, kinds, spec=None, *, confidence: float = 0.95) -> Figure:
    """Allan deviation of a log, one panel per kind of sensor (gyros in deg/h,
    accelerometers in ug): the estimates (points) and their ``confidence`` interval (band),
    the fitted IEEE 952 model (dashed), each term the data constrain as a straight line
    (dotted: slopes -1 Q, -1/2 N, 0 B, +1/2 K, +1 R) over the taus where it makes a third
    or more of the fitted variance, its read-out (N on its line at tau = 1 s, B's line at the floor, K on
    its line at tau = 3 s: open markers) and, when ``spec`` is given, the theoretical curve
    of the spec made from the fit (thin; :func:`inspro.sensors.allan_deviation`, bias
    instability as Gauss-Markov). Beside each panel: each axis's terms in datasheet units
    with their intervals (``<``: an upper bound only).

    Args:
        adev: an :class:`inspro.allan.AllanDeviation`.
        fits: ``{axis: NoiseFit}``.
        kinds: ``{axis: "gyro" | "accel"}``.
        spec: an :class:`inspro.sensors.IMUSpec` (axes named gx..gz, ax..az), optional.
    """
    from ..allan.fit import TERMS, basis
    from ..allan.spec import RATE_UNITS, term_table
    from ..sensors import allan_deviation

    symbol = {t[0]: t[1] for t in TERMS}  # quantization -> Q, ...
    groups = [k for k in ("gyro", "accel") if k in kinds.values()]
    fig = Figure(figsize=(7.6, 4.6 * len(groups)), layout="constrained")
    panels = np.atleast_1d(fig.subplots(len(groups), 1))
    lo, hi = adev.interval(confidence)
    dense = np.geomspace(adev.tau[0], adev.tau[-1], 240)
    for ax, kind in zip(panels, groups, strict=True):
        scale = units.to(1.0, RATE_UNITS[kind])
        readouts = []
        for n, (i, a) in enumerate((i, a) for i, a in enumerate(adev.axes) if kinds[a] == kind):
            c = f"C{n}"
            d = adev.deviation[i] * scale
            ax.fill_between(adev.tau, lo[i] * scale, hi[i] * scale, color=c, alpha=0.15, lw=0)
            ax.plot(adev.tau, d, "o", ms=3, color=c, label=a)
            if spec is not None and a[-1:] in "xyz" and a[:1] in "ga":
                sensor = spec.gyro if kind == "gyro" else spec.accel
                curve = allan_deviation(sensor, dense, axis="xyz".index(a[-1]))
                ax.plot(dense, curve * scale, color=c, lw=0.6, alpha=0.7)
            if a not in fits:
                continue
            f = fits[a]
            model = f.model(dense)
            ax.plot(dense, model * scale, color=c, ls="--", lw=1.0)
            b = basis(dense) * f.coefficients  # each term's Allan variance
            held = f.constrained(confidence)  # a term the data bound only above: no line
            for k, (name, _s, _a) in enumerate(TERMS):
                part = np.sqrt(b[:, k])
                where = b[:, k] >= model**2 / 3
                if held[name] and np.any(where):
                    ax.plot(dense[where], part[where] * scale, color=c, ls=":", lw=1.2)
            marks = []
            if held["random_walk"] and dense[0] <= 1.0 <= dense[-1]:
                marks.append((1.0, math.sqrt(f.coefficients[1])))  # N / sqrt(1 s)
            if held["bias_instability"]:
                marks.append((f.floor_tau, math.sqrt(f.coefficients[2] * basis([1.0])[0, 2])))
            if held["rate_random_walk"] and dense[0] <= 3.0 <= dense[-1]:
                marks.append((3.0, math.sqrt(f.coefficients[3])))  # K sqrt(3 s / 3)
            for t, v in marks:
                ax.plot([t], [v * scale], marker="D", ms=6, mfc="none", mec=c, mew=1.2)
            table = term_table(f, kind, confidence)
            terms = [
                f"{symbol[name]} "
                + (
                    f"{r['value']:.3g} ({r['low']:.3g}-{r['high']:.3g})"
                    if r["constrained"]
                    else f"< {r['high']:.2g}"
                )
                + f" {r['unit']}"
                for name, r in table.items()
            ]
            readouts.append(f"{a}:\n  " + "\n  ".join(terms))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("averaging time tau [s]")
        ax.set_ylabel(f"Allan deviation [{RATE_UNITS[kind]}]")
        ax.set_title(f"{'gyros' if kind == 'gyro' else 'accelerometers'}", fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        ax.text(1.02, 0.78, "\n".join(readouts), transform=ax.transAxes, fontsize=7,
                va="top", ha="left", family="monospace")  # fmt: skip
    fig.suptitle(
        f"points and band: estimates, {100 * confidence:g} % intervals; dashed: IEEE 952 fit; "
        "dotted: each term where it governs (slopes -1 Q, -1/2 N, 0 B, +1/2 K, +1 R); "
        "diamonds: N at 1 s, B at the floor, K at 3 s"
        + ("; thin: the spec (Gauss-Markov instability)" if spec is not None else ""),
        fontsize=8,
        wrap=True,
    )
    return fig
