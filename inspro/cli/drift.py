"""``inspro drift``: free-inertial position error per source, single-channel or 3D."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .. import sources as registry
from .. import units
from .._io import write_csv
from ..earth import WGS84, Earth
from .common import (
    LENGTH_UNITS,
    UsageError,
    add_csv_flag,
    add_earth_flag,
    check_memory,
    csv_path,
    earth_choice,
    emit,
    ensure_finite,
    field_attr,
    fmt_time,
    mission_grid,
    parse_flag,
    parse_marks,
    plot_path,
    text_table,
    warn_if_nonlinear,
)

# Source flags of `inspro drift`: (flag, field, expected dimension, default, help).
_SOURCE_FLAGS = (
    ("--tilt", "psi0", "angle", "10 arcsec", "initial platform tilt psi0"),
    ("--accel-bias", "eps_a", "acceleration", "50 ug", "accelerometer bias eps_a"),
    ("--gyro-drift", "eps_g", "angular rate", "0.01 deg/h", "level (east) gyro drift eps_g"),
    (
        "--azimuth-drift",
        "eps_gz",
        "angular rate",
        "0.01 deg/h",
        "vertical (azimuth) gyro drift eps_gz",
    ),
    ("--velocity-error", "v0", "velocity", "0 m/s", "initial velocity error v0"),
    ("--azimuth-error", "psi_z0", "angle", "0 arcmin", "initial azimuth error psi_z0"),
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "drift",
        help="position error of each error source over a mission (single-channel or 3D model)",
        description=(
            "Free-inertial position error of a local-level platform, per error source and in "
            "total, from the single-channel Schuler model or (--model local-level) the 3D "
            "psi-angle model, both propagated exactly. Values take engineering units, e.g. "
            "--gyro-drift '0.01 deg/h'."
        ),
    )
    for flag, _field, expected, default, text in _SOURCE_FLAGS:
        p.add_argument(
            flag, default=None, metavar="VALUE", help=f"{text} [{expected}; default {default!r}]"
        )
    p.add_argument(
        "--only-given",
        action="store_true",
        help="analyse only the sources given on the command line (the others zero) instead of "
        "filling them with the navigation-grade defaults",
    )
    p.add_argument(
        "--latitude",
        default="45 deg",
        metavar="ANGLE",
        help="latitude [default '45 deg'; a bare number is degrees]",
    )
    p.add_argument(
        "--duration",
        default="4 h",
        metavar="TIME",
        help="mission duration [default '4 h'; a bare number is hours]",
    )
    p.add_argument(
        "--step",
        default="10 s",
        metavar="TIME",
        help="grid step for the maxima and the plot [default '10 s'; a bare number is seconds]",
    )
    p.add_argument(
        "--marks",
        default=None,
        metavar="TIMES",
        help="comma-separated table columns, e.g. '30 min,1 h,2 h' [default: round times up to the duration]",
    )
    p.add_argument(
        "--unit",
        default="nmi",
        choices=sorted(LENGTH_UNITS),
        help="length unit of the table [default nmi]",
    )
    p.add_argument(
        "--earth-radius",
        default=f"{WGS84.radius} m",
        metavar="LENGTH",
        help="Earth radius R [default WGS84 a]",
    )
    p.add_argument(
        "--gravity",
        default=f"{WGS84.gravity} m/s^2",
        metavar="ACCEL",
        help="gravity g [default 9.80665 m/s^2]",
    )
    p.add_argument(
        "--earth-rate",
        default=f"{WGS84.rate} rad/s",
        metavar="RATE",
        help="Earth rate Omega [default 7.292115e-5 rad/s]",
    )
    p.add_argument(
        "--model",
        default="single-channel",
        choices=registry.MODELS,
        help="single-channel Schuler model (the lecture notes) or the full 3D local-level "
        "model (north/east/down); the flags map onto 3D as psi0 -> tilt about east, eps_a -> "
        "north accelerometer, eps_g -> -east gyro, eps_gz -> -down gyro (level, heading north)",
    )
    p.add_argument(
        "--vertical",
        default="none",
        choices=("none", "free", "baro"),
        help="vertical channel of the local-level model [default none]",
    )
    p.add_argument(
        "--json", action="store_true", help="print machine-readable JSON instead of the table"
    )
    p.add_argument(
        "--plot",
        default=None,
        metavar="FILE",
        help="write tilt / velocity / position vs time (.png, .pdf or .svg)",
    )
    add_csv_flag(p)
    add_earth_flag(p)
    p.set_defaults(run=_run_drift)


def _drift_inputs(args):
    from .. import schuler

    values, defaulted = {}, []
    for flag, field, expected, default, _h in _SOURCE_FLAGS:
        if getattr(args, field_attr(flag)) is not None:
            values[field] = parse_flag(args, flag, expected)
        elif not args.only_given:
            values[field] = units.parse(default, expected)
            if values[field] != 0.0:
                defaulted.append(flag)
    latitude, duration, step = mission_grid(args, max_steps=5e6)
    check_memory(
        "drift-3d" if args.model == "local-level" else "drift",
        duration / step,
        "--duration / --step",
        "use a coarser --step (the values at the marks are exact at any step)",
    )
    marks, labels = parse_marks(args, duration, schuler.default_marks(duration))
    try:
        earth = Earth(
            radius=parse_flag(args, "--earth-radius", "length"),
            gravity=parse_flag(args, "--gravity", "acceleration"),
            rate=parse_flag(args, "--earth-rate", "angular rate"),
        )
    except ValueError as err:
        raise UsageError(str(err)) from None
    if args.earth != "sphere":
        custom = [  # the sphere the flags set, against the one they set by default
            flag
            for flag, field in (("--earth-radius", "radius"), ("--gravity", "gravity"),
                                ("--earth-rate", "rate"))
            if getattr(earth, field) != getattr(WGS84, field)
        ]  # fmt: skip
        if custom:
            raise UsageError(
                f"--earth {args.earth}: {custom[0]} sets a sphere; give one or the other"
            )
        earth = earth_choice(args, args.model)
    plot = plot_path(args)
    csv_path(args)  # checked before any work is done
    inputs = DriftInputs(defaulted, labels, np.asarray(marks))
    return schuler.ChannelErrors(**values), latitude, duration, step, inputs, earth, plot


class DriftInputs(NamedTuple):
    """What the command line chose beyond the sources: the flags filled with defaults, the
    marks' labels as typed and the marks [s]."""

    defaulted: list[str]
    labels: list[str]
    marks: np.ndarray


def _defaults_line(inputs: DriftInputs) -> list[str]:
    if not inputs.defaulted:
        return []
    given = {flag: default for flag, _f, _e, default, _h in _SOURCE_FLAGS}
    listed = ", ".join(f"{flag} {given[flag]}" for flag in inputs.defaulted)
    return [
        f"defaults (navigation grade) for the sources not given: {listed}; --only-given "
        "analyses only the given ones"
    ]


def _validity_line(duration: float) -> list[str]:
    from ..local_level import single_channel_note

    note = single_channel_note(duration)
    return [] if note is None else [f"note: {note}"]


def _fmt_source_value(field: str, value: float) -> str:
    from ..schuler import DISPLAY_UNITS

    return f"{units.to(value, DISPLAY_UNITS[field]):.4g} {DISPLAY_UNITS[field]}"


def _drift_text(table, length_unit: str, inputs: DriftInputs) -> str:
    from .. import schuler

    scale = LENGTH_UNITS[length_unit]
    lines = [
        f"inspro drift: single-channel Schuler model, latitude {math.degrees(table.latitude):.4g} deg, "
        f"{fmt_time(table.duration)}",
        f"Earth R = {float(table.earth.radius):.10g} m, g = {float(table.earth.gravity):.8g} m/s^2, "
        f"Omega = {float(table.earth.rate):.8g} rad/s; Schuler period "
        f"{float(table.earth.schuler_period) / 60:.2f} min",
        f"position error [{length_unit}] of each source alone; maxima over a {table.step:g} s grid",
        *_defaults_line(inputs),
        *_validity_line(table.duration),
        "",
    ]
    heads = ["source", "value", "growth", *inputs.labels, "max |x|"]
    rows = []
    for i, s in enumerate(table.sources):
        desc = schuler.SOURCE_INFO[s][0]
        rows.append(
            [f"{s} ({desc})", _fmt_source_value(s, table.values[i]), str(table.growth[i])]
            + [f"{v / scale:.4g}" for v in table.position[i]]
            + [f"{table.max_abs[i] / scale:.4g}"]
        )
    rows.append(
        ["total (all together)", "", ""]
        + [f"{v / scale:.4g}" for v in table.total]
        + [f"{table.total_max_abs / scale:.4g}"]
    )
    rows.append(["RSS of the sources", "", ""] + [f"{v / scale:.4g}" for v in table.rss] + [""])
    lines += text_table(heads, rows, 3)
    if not table.sources:
        lines.append("(every source is zero)")
    return "\n".join(lines)


def _drift_header(table) -> dict:
    """JSON keys shared by both drift models."""
    return {
        "latitude_deg": math.degrees(table.latitude),
        "duration_s": table.duration,
        "step_s": table.step,
        "earth": {
            "radius_m": float(table.earth.radius),
            "gravity_m_s2": float(table.earth.gravity),
            "rate_rad_s": float(table.earth.rate),
            "shape": table.earth.shape,
            "flattening": float(table.earth.flattening),
        },
    }


def _drift_source(table, i: int, s: str) -> dict:
    from .. import schuler

    return {
        "name": s,
        "description": schuler.SOURCE_INFO[s][0],
        "value_si": table.values[i],
        "unit_si": schuler.SOURCE_INFO[s][1],
        "growth": table.growth[i].label,
        "secular_degree": table.growth[i].degree,
    }


def _drift_json(table, inputs: DriftInputs) -> dict:
    from ..local_level import single_channel_note

    return {
        "model": "single-channel",
        "validity_note": single_channel_note(table.duration),
        **_drift_header(table),
        "schuler_period_s": float(table.earth.schuler_period),
        "marks_s": [float(m) for m in table.marks],
        "mark_labels": inputs.labels,
        "defaults_used": inputs.defaulted,
        "sources": [
            {
                **_drift_source(table, i, s),
                "kind": table.growth[i].kind,
                "position_m": [float(v) for v in table.position[i]],
                "max_abs_position_m": float(table.max_abs[i]),
            }
            for i, s in enumerate(table.sources)
        ],
        "total": {
            "position_m": [float(v) for v in table.total],
            "max_abs_position_m": table.total_max_abs,
        },
        "rss_position_m": [float(v) for v in table.rss],
    }


def _run_drift(args) -> int:
    errors, latitude, duration, step, inputs, earth, plot = _drift_inputs(args)
    from .. import schuler

    if args.model == "local-level":
        return _run_drift_3d(args, errors, latitude, duration, step, inputs, earth, plot)
    if args.vertical != "none":
        raise UsageError("--vertical: applies to --model local-level only")

    marks = inputs.marks
    table = schuler.drift_table(errors, duration, latitude, step=step, marks=marks, earth=earth)
    ensure_finite(_drift_json(table, inputs))
    warn_if_nonlinear("drift", table.total_max_abs, max(abs(errors.psi0), abs(errors.psi_z0)))
    csv = csv_path(args)
    if plot is not None or csv is not None:
        t = schuler.time_grid(duration, step)
        states = schuler.contributions(errors, t, latitude, earth)
        states["total"] = schuler.propagate(errors, t, latitude, earth)
    if csv is not None:
        cols = {"time_s": t}
        for s, st in states.items():
            for field in ("position", "velocity", "tilt"):
                unit = {"position": "m", "velocity": "m_s", "tilt": "rad"}[field]
                cols[f"{s} {field}_{unit}"] = np.asarray(getattr(st, field))
        write_csv(csv, cols)
    if plot is not None:
        from .. import plots
        from .._io import save_figure

        fig = plots.channel_responses(
            t,
            states,
            earth=earth,
            length_unit=args.unit,
            title=f"Single-channel Schuler errors, latitude {math.degrees(latitude):.3g} deg",
        )
        save_figure(fig, plot, dpi=120)
    emit(
        args,
        plot,
        lambda: _drift_json(table, inputs),
        lambda: _drift_text(table, args.unit, inputs),
        csv=csv,
    )
    return 0


def _run_drift_3d(args, errors, latitude, duration, step, inputs, earth, plot) -> int:
    from .. import local_level, schuler

    table = local_level.drift_table(
        errors, duration, latitude, step=step, marks=inputs.marks, vertical=args.vertical,
        earth=earth,
    )  # fmt: skip
    ensure_finite(_drift3d_json(table, inputs))
    warn_if_nonlinear(
        "drift", table.total_max_horizontal, max(abs(errors.psi0), abs(errors.psi_z0))
    )
    csv = csv_path(args)
    if plot is not None or csv is not None:
        t = schuler.time_grid(duration, step)
        curves = {}
        for s in table.sources:
            one = schuler.ChannelErrors(**{s: float(np.asarray(getattr(errors, s)))})
            curves[s] = local_level.propagate(
                local_level.to_ins_errors(one), t, latitude, vertical=args.vertical, earth=earth
            )
        curves["total"] = local_level.propagate(
            local_level.to_ins_errors(errors), t, latitude, vertical=args.vertical, earth=earth
        )
    if csv is not None:
        cols = {"time_s": t}
        for s, st in curves.items():
            pos = np.asarray(st.position)
            for k, axis in enumerate(("north", "east", "down")):
                cols[f"{s} {axis}_m"] = pos[:, k]
            cols[f"{s} horizontal_m"] = np.asarray(st.horizontal)
        write_csv(csv, cols)
    if plot is not None:
        from .. import plots
        from .._io import save_figure

        fig = plots.ned_errors(
            t,
            curves,
            earth=earth,
            length_unit=args.unit,
            title=f"Local-level (3D) errors, latitude {math.degrees(latitude):.3g} deg, "
            f"vertical {args.vertical}",
        )
        save_figure(fig, plot, dpi=120)
    emit(
        args, plot, lambda: _drift3d_json(table, inputs),
        lambda: _drift3d_text(table, args.unit, inputs), csv=csv,
    )  # fmt: skip
    return 0


def _drift3d_text(table, length_unit: str, inputs: DriftInputs) -> str:
    from .. import schuler

    scale = LENGTH_UNITS[length_unit]
    end = fmt_time(table.duration)
    lines = [
        f"inspro drift: local-level (3D) model, vertical {table.vertical}, latitude "
        f"{math.degrees(table.latitude):.4g} deg, {fmt_time(table.duration)}",
        f"Earth R = {float(table.earth.radius):.10g} m, g = {float(table.earth.gravity):.8g} "
        f"m/s^2, Omega = {float(table.earth.rate):.8g} rad/s"
        if table.earth.shape == "sphere"
        else f"Earth: {table.earth.describe()}",
        f"horizontal position error [{length_unit}] of each source alone, then north / east / "
        f"down at {end}; maxima over a {table.step:g} s grid",
        *_defaults_line(inputs),
        "",
    ]
    heads = ["source", "value", "growth (3D)", *inputs.labels]
    heads += ["max", f"N {end}", f"E {end}", f"D {end}"]
    rows = []
    for i, s in enumerate(table.sources):
        rows.append(
            [
                f"{s} ({schuler.SOURCE_INFO[s][0]})",
                _fmt_source_value(s, table.values[i]),
                str(table.growth[i]),
            ]
            + [f"{v / scale:.4g}" for v in table.horizontal[i]]
            + [f"{table.max_horizontal[i] / scale:.4g}"]
            + [f"{v / scale:.4g}" for v in table.position[i, -1]]
        )
    rows.append(
        ["total (all together)", "", ""]
        + [f"{v / scale:.4g}" for v in table.total_horizontal]
        + [f"{table.total_max_horizontal / scale:.4g}"]
        + [f"{v / scale:.4g}" for v in table.total_position[-1]]
    )
    lines += text_table(heads, rows, 3)
    return "\n".join(lines)


def _drift3d_json(table, inputs: DriftInputs) -> dict:

    return {
        "model": "local-level",
        "vertical": table.vertical,
        **_drift_header(table),
        "marks_s": [float(m) for m in table.marks],
        "mark_labels": inputs.labels,
        "defaults_used": inputs.defaulted,
        "sources": [
            {
                **_drift_source(table, i, s),
                "horizontal_m": [float(v) for v in table.horizontal[i]],
                "position_ned_m": [[float(x) for x in row] for row in table.position[i]],
                "max_horizontal_m": float(table.max_horizontal[i]),
            }
            for i, s in enumerate(table.sources)
        ],
        "total": {
            "horizontal_m": [float(v) for v in table.total_horizontal],
            "position_ned_m": [[float(x) for x in row] for row in table.total_position],
            "max_horizontal_m": table.total_max_horizontal,
        },
    }
