"""``inspro allan LOG``: from a static IMU log to the noise terms and a spec."""

from __future__ import annotations

import math
import sys

import numpy as np

from .._io import write_csv
from .common import (
    UsageError,
    add_csv_flag,
    csv_path,
    emit,
    fmt_time,
    output_path,
    plot_path,
    text_table,
)

_TERM_LABELS = {
    "quantization": "Q quantization",
    "random_walk": "N random walk",
    "bias_instability": "B bias instability",
    "rate_random_walk": "K rate random walk",
    "rate_ramp": "R rate ramp",
}


def add_parser(sub) -> None:
    p = sub.add_parser(
        "allan",
        help="Allan deviation of a static IMU log, the IEEE 952 noise fit, the spec it gives",
        description=(
            "Read a static IMU log (CSV with a header, or .npy), compute the overlapping Allan "
            "deviation of every axis with chi-square intervals, fit quantization, random walk, "
            "bias instability, rate random walk and rate ramp (with intervals and which terms "
            "the data constrain), and turn the fit into an IMU spec (TOML, Kalibr imu.yaml, "
            "MATLAB gyroparams / accelparams JSON)."
        ),
    )
    p.add_argument(
        "log",
        help="the log: .csv / .txt (header 'gx [deg/s], ...'), .npy, a ROS 1 .bag or ROS 2 bag "
        "directory (sensor_msgs/Imu) or a PX4 .ulg (sensor_combined, or sensor_gyro and "
        "sensor_accel)",
    )
    p.add_argument(
        "--topic",
        default=None,
        help="a bag's Imu topic, when it has several; a ULog's sensor_combined, sensor_gyro "
        "or sensor_accel (NAME:K: the K-th instance)",
    )
    p.add_argument("--rate", default=None, help="sample rate, e.g. 100Hz (or a time column)")
    p.add_argument(
        "--columns",
        default=None,
        help="names of the file's columns in order, e.g. t,gx,gy,gz,ax,ay,az ('-' skips one)",
    )
    p.add_argument(
        "--units",
        default=None,
        help="units of the columns: one per data column (deg/s,deg/s,deg/s,g,g,g) or "
        "gyro=deg/s,accel=m/s^2; an angle or velocity unit reads increments",
    )
    p.add_argument(
        "--per-octave", type=int, default=1, help="averaging times per octave [default 1]"
    )
    p.add_argument(
        "--confidence", type=float, default=0.95, help="confidence of the intervals [0.95]"
    )
    p.add_argument(
        "--deviation",
        default=None,
        choices=("adev", "oadev", "mdev", "tdev", "hdev", "ohdev", "totdev"),
        help="also print this deviation per axis with its intervals (modified, time, "
        "Hadamard, total ...; the fit stays on the overlapping Allan deviation)",
    )
    p.add_argument(
        "--taus",
        default="octave",
        choices=("octave", "decade", "all"),
        help="the averaging times of --deviation: octave (with --per-octave), decade "
        "(1, 2, 5, 10 ... samples) or all [octave]",
    )
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument(
        "--plot", default=None, metavar="FILE", help="write the deviations, fits and spec curves"
    )
    p.add_argument("--imu-out", default=None, metavar="FILE", help="write the spec as IMU TOML")
    p.add_argument(
        "--kalibr-out", default=None, metavar="FILE", help="write the spec as Kalibr imu.yaml"
    )
    p.add_argument(
        "--matlab-out",
        default=None,
        metavar="FILE",
        help="write the spec as MATLAB gyroparams / accelparams JSON",
    )
    add_csv_flag(p)
    p.set_defaults(run=_run_allan)


def _run_allan(args) -> int:
    from .. import allan, formats, sensors
    from ..allan import logs, spec

    plot, csv = plot_path(args), csv_path(args)
    imu_out = output_path(args, "--imu-out", (".toml",))
    kalibr_out = output_path(args, "--kalibr-out", (".yaml", ".yml"))
    matlab_out = output_path(args, "--matlab-out", (".json",))
    if not 0 < args.confidence < 1:
        raise UsageError(f"--confidence: {args.confidence!r}; expected a probability in (0, 1)")
    if not 1 <= args.per_octave <= allan.MAX_PER_OCTAVE:
        raise UsageError(
            f"--per-octave: {args.per_octave!r}; expected an integer from 1 to "
            f"{allan.MAX_PER_OCTAVE} (more repeat their neighbours, a pass over the log each)"
        )
    try:
        rate = logs.parse_rate(args.rate) if args.rate else None
    except ValueError as err:
        raise UsageError(f"--rate: {err}") from None
    columns = [c.strip() for c in args.columns.split(",")] if args.columns else None
    try:
        unit_map = logs.parse_units(args.units, columns) if columns else None
    except ValueError as err:
        raise UsageError(f"--units: {err}") from None
    if args.units and not columns:
        unit_map = _units_for_header(args)
    try:
        log = logs.read_log(
            args.log, rate_hz=rate, columns=columns, units=unit_map, topic=args.topic
        )
    except ValueError as err:
        raise UsageError(str(err)) from None
    from ..progress import TqdmProgress

    adev = allan.deviation(
        log.data,
        log.rate_hz,
        axes=log.axes,
        per_octave=args.per_octave,
        progress=TqdmProgress(delay=2.0),
    )
    kinds = {a: log.kind(a) for a in log.axes}
    fits = {}
    for a in log.axes:
        try:
            fits[a] = allan.fit(adev, a)
        except ValueError as err:
            raise UsageError(str(err)) from None
    unsettled = [a for a, f in fits.items() if not f.converged]
    if unsettled:  # the last iterate is not an answer: nothing printed or written as one
        f = fits[unsettled[0]]
        print(
            f"inspro allan: the noise fit of {', '.join(unsettled)} did not converge "
            f"({f.iterations} reweighting iterations, correlated and independent weights; "
            f"{_long_spans(f)}): "
            "no terms or spec are offered; fit fewer terms or a tau range (the API's "
            "allan.fit terms=, tau_range=)",
            file=sys.stderr,
        )
        return 1
    imu = _spec_or_none(spec, fits)
    wanted = [f for f, p in (("--imu-out", imu_out), ("--kalibr-out", kalibr_out),
                             ("--matlab-out", matlab_out)) if p is not None]  # fmt: skip
    if imu is None and wanted:
        raise UsageError(
            f"{wanted[0]}: a spec needs all three axes of a triad, named gx, gy, gz (gyros) or "
            f"ax, ay, az (accelerometers); this log has {', '.join(log.axes)} (name them with "
            "--columns)"
        )
    notes = spec.notes(fits, args.confidence) + [
        f"{a}: the correlated reweighting did not settle ({_long_spans(f)}, whose estimates "
        "are strongly correlated): fitted with independent weights, the intervals with the "
        "correlation"
        for a, f in fits.items()
        if f.weighting != "correlated"
    ]
    if imu is not None:
        _write_specs(args, formats, imu, log, imu_out, kalibr_out, matlab_out, notes)
    adev = adev.with_alpha(np.stack([fits[a].dominant_alpha(adev.tau) for a in adev.axes]))
    if plot is not None:
        from .. import plots
        from .._io import save_figure

        save_figure(plots.allan_fit(adev, fits, kinds, imu, confidence=args.confidence), plot)
    if csv is not None:
        write_csv(csv, _csv_columns(adev, fits, kinds, args.confidence))
    tables = {a: spec.term_table(f, kinds[a], args.confidence) for a, f in fits.items()}
    extra = None
    if args.deviation is not None:
        try:
            extra = allan.deviations(
                log.data, log.rate_hz, args.deviation, axes=log.axes,
                per_octave=args.per_octave, taus=args.taus,
            )  # fmt: skip
        except ValueError as err:
            raise UsageError(f"--deviation {args.deviation}: {err}") from None

    def make_json():
        lo, hi = adev.interval(args.confidence)
        return {
            "log": {
                "path": log.path,
                "rate_hz": log.rate_hz,
                "samples": adev.samples,
                "duration_s": log.duration,
                "axes": list(log.axes),
                "units": list(log.units),
                "gaps": list(adev.gaps),
            },
            "confidence": args.confidence,
            "tau_s": adev.tau.tolist(),
            "axes": {
                a: {
                    "kind": kinds[a],
                    "deviation": _json_list(adev.deviation[i]),
                    "low": _json_list(lo[i]),
                    "high": _json_list(hi[i]),
                    "unit": "rad/s" if kinds[a] == "gyro" else "m/s^2",
                    "terms": tables[a],
                    "chi2": fits[a].chi2,
                    "dof": fits[a].dof,
                    "weighting": fits[a].weighting,
                    "iterations": fits[a].iterations,
                    "floor_tau_s": fits[a].floor_tau,
                }
                for i, a in enumerate(log.axes)
            },
            "imu": sensors.datasheet(imu) if imu is not None else None,
            "deviation": None if extra is None else _deviation_json(extra, kinds, args.confidence),
            "notes": notes,
            "written": [str(p) for p in (imu_out, kalibr_out, matlab_out) if p is not None],
        }

    def make_text():
        gaps = max(adev.gaps)
        lines = [
            f"log: {log.path}: {adev.samples:,} samples at {log.rate_hz:g} Hz "
            f"({fmt_time(log.duration)}), axes {', '.join(log.axes)}"
            + (f", up to {gaps:,} missing samples per axis (gaps)" if gaps else ""),
            f"noise terms (IEEE 952 fit, {100 * args.confidence:g} % intervals; "
            "'<' where the data give only an upper bound):",
        ]
        for kind in ("gyro", "accel"):
            group = [a for a in log.axes if kinds[a] == kind]
            if not group:
                continue
            rows = []
            for name, label in _TERM_LABELS.items():
                unit = tables[group[0]][name]["unit"]
                row = [f"{label} [{unit}]"]
                for a in group:
                    t = tables[a][name]
                    row.append(
                        f"{t['value']:.3g} ({t['low']:.3g}-{t['high']:.3g})"
                        if t["constrained"]
                        else f"< {t['high']:.2g}"
                    )
                rows.append(row)
            rows.append(["floor at tau", *(fmt_time(fits[a].floor_tau) for a in group)])
            lines += ["", *text_table([f"{kind} term", *group], rows, 1)]
        if extra is not None:
            lines += ["", *_deviation_text(extra, kinds, args.confidence)]
        if imu is not None:
            lines += ["", "spec (bias instability as Gauss-Markov sigma, T):"]
            lines += [f"  {line}" for line in sensors.describe(imu).splitlines()]
        lines += [f"note: {n}" for n in notes]
        for p in (imu_out, kalibr_out, matlab_out):
            if p is not None:
                lines.append(f"written: {p}")
        return "\n".join(lines)

    emit(args, plot, make_json, make_text, csv)
    return 0


def _json_list(values) -> list:
    """Floats, None where there is no estimate (a tau that lay across a gap on this axis)."""
    return [float(v) if v == v else None for v in values]


def _units_for_header(args) -> dict[str, str]:
    """--units given without --columns: name=unit items only (positional needs the names)."""
    from ..allan import logs

    items = [s for s in args.units.split(",") if s.strip()]
    if not all("=" in s for s in items):
        raise UsageError("--units: positional units need --columns; write name=unit instead")
    names = [s.split("=", 1)[0].strip() for s in items]
    header = [*names, *(n for n in ("gx", "gy", "gz", "ax", "ay", "az") if n not in names)]
    try:
        return logs.parse_units(args.units, header)
    except ValueError as err:
        raise UsageError(f"--units: {err}") from None


def _spec_or_none(spec, fits):
    named = [a for a in fits if a in spec.GYRO_AXES + spec.ACCEL_AXES]
    if len(named) != len(fits):
        return None  # axes not named gx..az: no IMU spec, the fits only
    for triad in (spec.GYRO_AXES, spec.ACCEL_AXES):
        if 0 < len(set(triad) & set(fits)) < 3:
            return None  # a triad in part (one gyro): its fits, no spec unless asked
    try:
        return spec.imu_spec(fits)
    except ValueError as err:
        raise UsageError(str(err)) from None


def _long_spans(f) -> str:
    """'the rate random walk governs 7.2 octaves (28 s to 4,096 s)': the long-tau terms of a
    fit and the octaves they govern."""
    parts = [
        f"the {name.replace('_', ' ')} governs {math.log2(hi / lo):.1f} octaves "
        f"({lo:,.3g} s to {hi:,.0f} s)"
        for name, (lo, hi) in f.spans().items()
        if name in ("rate_random_walk", "rate_ramp")
    ]
    return "; ".join(parts) or "a random walk or ramp governs many octaves"


def _write_specs(args, formats, imu, log, imu_out, kalibr_out, matlab_out, notes) -> None:
    if imu_out is not None:
        formats.write_imu_toml(imu, imu_out, comment=f"fitted by inspro allan from {log.path}")
    if kalibr_out is not None:
        notes += formats.write_kalibr(imu, kalibr_out, rate_hz=log.rate_hz)
    if matlab_out is not None:
        notes += formats.write_matlab(imu, matlab_out)


def _csv_columns(adev, fits, kinds, confidence) -> dict:
    from .. import units
    from ..allan.spec import RATE_UNITS

    lo, hi = adev.interval(confidence)
    cols: dict = {"tau [s]": adev.tau}
    for i, a in enumerate(adev.axes):
        u = RATE_UNITS[kinds[a]]
        cols[f"{a} [{u}]"] = units.to(1.0, u) * adev.deviation[i]
        cols[f"{a} low [{u}]"] = units.to(1.0, u) * lo[i]
        cols[f"{a} high [{u}]"] = units.to(1.0, u) * hi[i]
        cols[f"{a} fit [{u}]"] = units.to(1.0, u) * fits[a].model(adev.tau)
    return cols


def _deviation_unit(kind: str, sensor: str) -> str:
    """The unit a deviation of ``kind`` is shown in for a gyro or an accelerometer axis (the
    time deviation is of the integrated signal: angle, velocity)."""
    from ..allan.spec import RATE_UNITS

    if kind == "tdev":
        return "arcsec" if sensor == "gyro" else "mm/s"
    return RATE_UNITS[sensor]


def _deviation_json(d, kinds, confidence) -> dict:
    lo, hi = d.interval(confidence)
    si = {"gyro": ("rad" if d.kind == "tdev" else "rad/s"),
          "accel": ("m/s" if d.kind == "tdev" else "m/s^2")}  # fmt: skip
    return {
        "kind": d.kind,
        "tau_s": d.tau.tolist(),
        "axes": {
            a: {
                "value": d.deviation[i].tolist(),
                "low": lo[i].tolist(),
                "high": hi[i].tolist(),
                "edf": d.edf[i].tolist(),
                "unit": si[kinds[a]],
            }
            for i, a in enumerate(d.axes)
        },
    }


def _deviation_text(d, kinds, confidence) -> list[str]:
    from .. import units
    from ..allan import DEVIATIONS

    lo, hi = d.interval(confidence)
    lines = [f"{DEVIATIONS[d.kind][2]} ({d.kind}), {100 * confidence:g} % intervals:"]
    for sensor in ("gyro", "accel"):
        group = [i for i, a in enumerate(d.axes) if kinds[a] == sensor]
        if not group:
            continue
        u = _deviation_unit(d.kind, sensor)
        k = units.to(1.0, u)
        rows = [
            [fmt_time(float(t)), *(f"{k * d.deviation[i, j]:.3g} ({k * lo[i, j]:.3g}-"
                                   f"{k * hi[i, j]:.3g})" for i in group)]
            for j, t in enumerate(d.tau)
        ]  # fmt: skip
        lines += text_table([f"tau ({u})", *(d.axes[i] for i in group)], rows, 1)
    return lines
