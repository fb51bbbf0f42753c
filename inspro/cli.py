"""Command line: a thin layer over the Python API (every number printed comes from it).

Bad input prints one line on stderr, ``inspro <command>: error: <flag>: <problem>``, and
exits with status 2; nothing is written.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys

import numpy as np

from . import units
from .earth import WGS84, Earth

_LENGTH_UNITS = {"m": 1.0, "km": units.KM, "nmi": units.NMI}


class _UsageError(Exception):
    """A bad flag value: reported on one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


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


def _value(args, flag: str, expected: str, default_unit: str | None = None) -> float:
    text = getattr(args, flag.lstrip("-").replace("-", "_"))
    try:
        return units.parse(text, expected, default_unit=default_unit)
    except ValueError as err:
        raise _UsageError(f"{flag}: {err}") from None


def _emit(args, plot, make_json, make_text) -> None:
    """Print the command's result: JSON (with the plot's path) or the text and a plot line."""
    if args.json:
        out = make_json()
        if plot is not None:
            out["plot"] = str(plot)
        print(json.dumps(out, indent=2))
    else:
        print(make_text())
        if plot is not None:
            print(f"\nplot written to {plot}")


def _mission_grid(args, max_steps: float) -> tuple[float, float, float]:
    """--latitude [rad], --duration and --step [s], checked (one-line errors)."""
    latitude = _value(args, "--latitude", "angle", "deg")
    if abs(latitude) > math.pi / 2:
        raise _UsageError(f"--latitude: {args.latitude!r} is outside [-90, 90] deg")
    duration = _value(args, "--duration", "time", "h")
    step = _value(args, "--step", "time", "s")
    if duration <= 0:
        raise _UsageError(f"--duration: {args.duration!r} must be positive")
    if step <= 0 or step > duration:
        raise _UsageError(
            f"--step: {args.step!r} must be positive and at most the duration ({args.duration})"
        )
    if duration / step > max_steps:
        limit = f"{max_steps:.0e}".replace("e+0", "e")  # 5e6
        raise _UsageError(
            f"--step: {args.step!r} makes {duration / step:.3g} steps; use at most {limit}"
        )
    return latitude, duration, step


def _plot_path(args):
    """The --plot target, checked before any work is done (None when not asked for)."""
    if args.plot is None:
        return None
    from ._io import FIGURE_FORMATS, check_output_path

    try:
        return check_output_path(args.plot, FIGURE_FORMATS, "--plot")
    except ValueError as err:
        raise _UsageError(str(err)) from None


def _drift_parser(sub) -> None:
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
            flag, default=default, metavar="VALUE", help=f"{text} [{expected}; default {default!r}]"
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
        choices=sorted(_LENGTH_UNITS),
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
        choices=("single-channel", "local-level"),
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
    p.set_defaults(run=_run_drift)


def _drift_inputs(args):
    from . import schuler

    values = {
        field: _value(args, flag, expected) for flag, field, expected, _d, _h in _SOURCE_FLAGS
    }
    latitude, duration, step = _mission_grid(args, max_steps=5e6)
    marks = None
    if args.marks is not None:
        try:
            marks = [units.parse(m, "time", default_unit="h") for m in args.marks.split(",")]
        except ValueError as err:
            raise _UsageError(f"--marks: {err}") from None
        if (
            any(b <= a for a, b in itertools.pairwise(marks))
            or marks[0] <= 0
            or marks[-1] > duration
        ):
            raise _UsageError(
                f"--marks: {args.marks!r} must be increasing, positive and within the duration"
            )
    try:
        earth = Earth(
            radius=_value(args, "--earth-radius", "length"),
            gravity=_value(args, "--gravity", "acceleration"),
            rate=_value(args, "--earth-rate", "angular rate"),
        )
    except ValueError as err:
        raise _UsageError(str(err)) from None
    plot = _plot_path(args)
    return schuler.ChannelErrors(**values), latitude, duration, step, marks, earth, plot


def _fmt_time(seconds: float) -> str:
    if seconds < units.HOUR and abs(seconds / 60 - round(seconds / 60)) < 1e-9:
        return f"{seconds / 60:g} min"
    if abs(seconds / units.HOUR - round(seconds / units.HOUR)) < 1e-9:
        return f"{seconds / units.HOUR:g} h"
    return f"{seconds / units.HOUR:.3g} h"


def _fmt_source_value(field: str, value: float) -> str:
    from .schuler import DISPLAY_UNITS

    return f"{units.to(value, DISPLAY_UNITS[field]):.4g} {DISPLAY_UNITS[field]}"


def _drift_text(table, length_unit: str) -> str:
    from . import schuler

    scale = _LENGTH_UNITS[length_unit]
    lines = [
        f"inspro drift: single-channel Schuler model, latitude {math.degrees(table.latitude):.4g} deg, "
        f"{_fmt_time(table.duration)}",
        f"Earth R = {float(table.earth.radius):.10g} m, g = {float(table.earth.gravity):.8g} m/s^2, "
        f"Omega = {float(table.earth.rate):.8g} rad/s; Schuler period "
        f"{float(table.earth.schuler_period) / 60:.2f} min",
        f"position error [{length_unit}] of each source alone; maxima over a {table.step:g} s grid",
        "",
    ]
    heads = ["source", "value", "growth"] + [_fmt_time(m) for m in table.marks] + ["max |x|"]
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
    lines += _table(heads, rows, 3)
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
        },
    }


def _drift_source(table, i: int, s: str) -> dict:
    from . import schuler

    return {
        "name": s,
        "description": schuler.SOURCE_INFO[s][0],
        "value_si": table.values[i],
        "unit_si": schuler.SOURCE_INFO[s][1],
        "growth": table.growth[i].label,
        "secular_degree": table.growth[i].degree,
    }


def _drift_json(table) -> dict:

    return {
        "model": "single-channel",
        **_drift_header(table),
        "schuler_period_s": float(table.earth.schuler_period),
        "marks_s": [float(m) for m in table.marks],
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
    errors, latitude, duration, step, marks, earth, plot = _drift_inputs(args)
    from . import schuler

    if args.model == "local-level":
        return _run_drift_3d(args, errors, latitude, duration, step, marks, earth, plot)
    if args.vertical != "none":
        raise _UsageError("--vertical: applies to --model local-level only")

    table = schuler.drift_table(errors, duration, latitude, step=step, marks=marks, earth=earth)
    if plot is not None:
        from . import plots
        from ._io import save_figure

        t = schuler.time_grid(duration, step)
        states = schuler.contributions(errors, t, latitude, earth)
        states["total"] = schuler.propagate(errors, t, latitude, earth)
        fig = plots.channel_responses(
            t,
            states,
            earth=earth,
            length_unit=args.unit,
            title=f"Single-channel Schuler errors, latitude {math.degrees(latitude):.3g} deg",
        )
        save_figure(fig, plot, dpi=120)
    _emit(args, plot, lambda: _drift_json(table), lambda: _drift_text(table, args.unit))
    return 0


def _run_drift_3d(args, errors, latitude, duration, step, marks, earth, plot) -> int:
    from . import local_level, schuler

    table = local_level.drift_table(
        errors, duration, latitude, step=step, marks=marks, vertical=args.vertical, earth=earth
    )
    if plot is not None:
        from . import plots
        from ._io import save_figure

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
        fig = plots.ned_errors(
            t,
            curves,
            earth=earth,
            length_unit=args.unit,
            title=f"Local-level (3D) errors, latitude {math.degrees(latitude):.3g} deg, "
            f"vertical {args.vertical}",
        )
        save_figure(fig, plot, dpi=120)
    _emit(args, plot, lambda: _drift3d_json(table), lambda: _drift3d_text(table, args.unit))
    return 0


def _table(heads, rows, left: int) -> list[str]:
    widths = [max(len(r[k]) for r in [heads, *rows]) for k in range(len(heads))]

    def line(cells):
        a = [c.ljust(w) for c, w in zip(cells[:left], widths[:left], strict=True)]
        b = [c.rjust(w) for c, w in zip(cells[left:], widths[left:], strict=True)]
        return "  ".join(a + b).rstrip()

    return [line(heads), "  ".join("-" * w for w in widths), *(line(r) for r in rows)]


def _drift3d_text(table, length_unit: str) -> str:
    from . import schuler

    scale = _LENGTH_UNITS[length_unit]
    end = _fmt_time(table.duration)
    lines = [
        f"inspro drift: local-level (3D) model, vertical {table.vertical}, latitude "
        f"{math.degrees(table.latitude):.4g} deg, {_fmt_time(table.duration)}",
        f"Earth R = {float(table.earth.radius):.10g} m, g = {float(table.earth.gravity):.8g} "
        f"m/s^2, Omega = {float(table.earth.rate):.8g} rad/s",
        f"horizontal position error [{length_unit}] of each source alone, then north / east / "
        f"down at {end}; maxima over a {table.step:g} s grid",
        "",
    ]
    heads = ["source", "value", "growth (3D)"] + [_fmt_time(m) for m in table.marks]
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
    lines += _table(heads, rows, 3)
    return "\n".join(lines)


def _drift3d_json(table) -> dict:

    return {
        "model": "local-level",
        "vertical": table.vertical,
        **_drift_header(table),
        "marks_s": [float(m) for m in table.marks],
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


def _budget_parser(sub) -> None:
    p = sub.add_parser(
        "budget",
        help="cheapest sensor specs meeting a drift requirement (continuous and catalog)",
        description=(
            "Allocate a specification to every error source at least cost so that the "
            "position error meets the study's requirement at every time (cvxpy). Without a "
            "file: a 4 h cruise at 45 deg N, 1 nmi/h at 95 %. Exit status 1 when the "
            "requirement cannot be met (the diagnosis says why)."
        ),
    )
    p.add_argument("study", nargs="?", default=None, help="study TOML file (schema in the README)")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument(
        "--plot",
        default=None,
        metavar="FILE",
        help="write the allocation and Pareto plot (.png, .pdf or .svg)",
    )
    p.add_argument(
        "--pareto",
        type=int,
        default=25,
        metavar="N",
        help="points of the Pareto front [default 25]",
    )
    p.set_defaults(run=_run_budget)


def _run_budget(args) -> int:
    from . import budget

    plot = _plot_path(args)
    if not 2 <= args.pareto <= 500:
        raise _UsageError(f"--pareto: {args.pareto} must be between 2 and 500")
    try:
        study = budget.load_study(args.study)
    except ValueError as err:
        raise _UsageError(str(err)) from None
    allocator = budget.Allocator(study.mission, study.requirement, study.sources)
    alloc = allocator.solve()
    derivative = allocator.cost_derivative(alloc) if alloc.feasible else None
    cat = None
    if study.catalog is not None:
        fixed = {s: sb.fixed for s, sb in study.sources.items() if sb.fixed is not None}
        cat = budget.allocate_catalog(
            study.mission, study.requirement, study.catalog, study.slots, fixed
        )
    pareto = (
        allocator.pareto(np.geomspace(0.5, 4.0, args.pareto))
        if plot is not None or args.json
        else None
    )
    if plot is not None:
        from . import plots
        from ._io import save_figure

        fig = plots.budget_allocation(
            alloc, pareto, title=f"Budget: {study.requirement.describe()}"
        )
        save_figure(fig, plot, dpi=120)
    name = args.study or "built-in study"
    _emit(
        args,
        plot,
        lambda: _budget_json(name, study, alloc, derivative, cat, pareto),
        lambda: _budget_text(name, study, alloc, derivative, cat),
    )
    return 0 if alloc.feasible else 1


def _margin(m: float) -> str:
    if abs(m) < 1e-2:  # solver tolerance: the bound is met with equality
        return "0 nmi (the bound is met with equality where active)"
    return f"{m / units.NMI:.3g} nmi"


def _money(x: float) -> str:
    return f"{x:,.0f}"


def _budget_module():
    from . import budget

    return budget


def _budget_text(name, study, alloc, derivative, cat) -> str:
    m, r = study.mission, study.requirement
    lines = [
        f"inspro budget: {name}: {_fmt_time(m.duration)} at {math.degrees(m.latitude):.4g} deg, "
        f"{m.model}, alignment {m.alignment}",
        f"requirement: {r.describe()} ({m.points} constraint times)",
    ]
    if m.model == "local-level" and r.k is not None:
        k = _budget_module().STATISTICS_RADIAL[r.statistic]
        lines.append(
            f"  3D: horizontal radial error, stationary, level, heading north; the bound holds "
            f"{k:.4g} x DRMS (valid for any N/E error ellipse)"
        )
    lines.append("")
    if not alloc.feasible:
        lines.append(alloc.diagnosis)
        return "\n".join(lines)
    i = int(np.argmin(alloc.bound - alloc.achieved))
    tc = alloc.times[i]
    if alloc.statistic == "worst-case":
        shares = {s: c[i] / alloc.achieved[i] for s, c in alloc.contributions.items()}
    else:
        shares = {s: c[i] ** 2 / alloc.achieved[i] ** 2 for s, c in alloc.contributions.items()}
    head = [
        "source",
        "spec",
        "cost",
        f"share at {_fmt_time(tc)}",
        f"error at {_fmt_time(tc)} [nmi]",
    ]
    rows = []
    for s in alloc.specs:
        fixed = s in alloc.fixed
        rows.append(
            [
                s,
                alloc.specs_display[s] + (" (fixed)" if fixed else ""),
                "-" if fixed else _money(alloc.cost_by_source[s]),
                f"{100 * shares[s]:.1f} %",
                f"{alloc.contributions[s][i] / units.NMI:.4g}",
            ]
        )
    widths = [max(len(x[k]) for x in [head, *rows]) for k in range(len(head))]
    lines.append("  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)))
    lines.append("  ".join("-" * w for w in widths))
    lines.extend("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in rows)
    lines += [
        "",
        f"total cost: {_money(alloc.cost)}",
        "active constraints at: " + ", ".join(_fmt_time(t) for t in alloc.critical_times),
        f"margin: {_margin(alloc.margin)} (min over t of bound - achieved)",
        f"shadow price: {alloc.shadow_price * units.NMI:,.0f} per nmi of uniform relaxation of the bound",
    ]
    if derivative is not None:
        lines.append(
            f"d cost / d latitude: {derivative['latitude'] * units.DEG:,.1f} per deg; "
            f"d cost / d duration: {derivative['duration'] * units.HOUR:,.1f} per h"
        )
    if alloc.assumed_zero:
        lines.append("not budgeted (assumed error-free): " + ", ".join(alloc.assumed_zero))
    if cat is not None:
        lines.append("")
        if cat.feasible:
            lines.append(
                "catalog (one grade per slot): "
                + ", ".join(f"{k} = {v}" for k, v in cat.grades.items())
                + f"; cost {_money(cat.cost)}; margin {cat.margin / units.NMI:.3g} nmi"
            )
        else:
            lines.append(f"catalog: {cat.diagnosis}")
    return "\n".join(lines)


def _statistic_k(mission, requirement):
    """The factor on the RMS (1-D sigma or DRMS) that the statistical rule bounds."""
    table = _budget_module().STATISTICS_RADIAL if mission.model == "local-level" else None
    return (table or _budget_module().STATISTICS)[requirement.statistic]


def _budget_json(name, study, alloc, derivative, cat, pareto) -> dict:
    m, r = study.mission, study.requirement
    out = {
        "study": name,
        "mission": {
            "duration_s": m.duration,
            "latitude_deg": math.degrees(m.latitude),
            "alignment": m.alignment,
            "model": m.model,
            "points": m.points,
        },
        "requirement": {
            "statistic": r.statistic,
            "description": r.describe(),
            "k": _statistic_k(m, r),
        },
        "feasible": alloc.feasible,
        "diagnosis": alloc.diagnosis,
        "cost": alloc.cost if alloc.feasible else None,
        "sources": [
            {
                "name": s,
                "spec_si": alloc.specs[s],
                "spec": alloc.specs_display[s],
                "fixed": s in alloc.fixed,
                "cost": alloc.cost_by_source[s],
                "contribution_m": [float(v) for v in alloc.contributions[s]],
            }
            for s in alloc.specs
        ],
        "times_s": [float(v) for v in alloc.times],
        "bound_m": [float(v) for v in alloc.bound],
        "achieved_m": [float(v) for v in alloc.achieved],
        "critical_times_s": [float(v) for v in alloc.critical_times],
        "margin_m": alloc.margin,
        "shadow_price_per_m": alloc.shadow_price if alloc.feasible else None,
        "cost_derivative": None
        if derivative is None
        else {"latitude_per_rad": derivative["latitude"], "duration_per_s": derivative["duration"]},
        "assumed_zero": list(alloc.assumed_zero),
    }
    if cat is not None:
        out["catalog"] = {
            "feasible": cat.feasible,
            "grades": cat.grades,
            "cost": cat.cost if cat.feasible else None,
            "margin_m": cat.margin,
            "diagnosis": cat.diagnosis,
        }
    if pareto is not None:
        s, c = pareto
        out["pareto"] = {
            "bound_scale": [float(v) for v in s],
            "cost": [float(v) if np.isfinite(v) else None for v in c],
        }
    return out


_IMU_FLAGS = (
    ("--gyro-bias", "gyro", "bias", "angular rate"),
    ("--gyro-instability", "gyro", "instability", "angular rate"),
    ("--gyro-tau", "gyro", "correlation_time", "time"),
    ("--arw", "gyro", "random_walk", "angle random walk"),
    ("--gyro-rrw", "gyro", "rate_random_walk", "rate random walk"),
    ("--gyro-scale-factor", "gyro", "scale_factor", "dimensionless"),
    ("--accel-bias", "accel", "bias", "acceleration"),
    ("--accel-instability", "accel", "instability", "acceleration"),
    ("--accel-tau", "accel", "correlation_time", "time"),
    ("--vrw", "accel", "random_walk", "velocity random walk"),
    ("--accel-scale-factor", "accel", "scale_factor", "dimensionless"),
)


def _stochastic_parser(sub, name: str, helptext: str, run) -> argparse.ArgumentParser:
    p = sub.add_parser(name, help=helptext, description=helptext)
    p.add_argument(
        "--imu", default=None, metavar="FILE", help="IMU spec TOML (see examples/imu-*.toml)"
    )
    p.add_argument(
        "--grade",
        default=None,
        help="a catalog grade (consumer, industrial, tactical, navigation, strategic)",
    )
    for flag, _t, field, dim in _IMU_FLAGS:
        p.add_argument(
            flag,
            default=None,
            metavar="VALUE",
            help=f"{field.replace('_', ' ')} [{dim}]; overrides --imu/--grade",
        )
    p.add_argument(
        "--latitude",
        default="45 deg",
        metavar="ANGLE",
        help="latitude [default '45 deg'; bare: degrees]",
    )
    p.add_argument(
        "--duration", default="4 h", metavar="TIME", help="duration [default '4 h'; bare: hours]"
    )
    p.add_argument(
        "--step", default="60 s", metavar="TIME", help="output step [default '60 s'; bare: seconds]"
    )
    p.add_argument(
        "--model",
        default="local-level",
        choices=("single-channel", "local-level"),
        help="error model [default local-level]",
    )
    p.add_argument(
        "--unit", default="nmi", choices=sorted(_LENGTH_UNITS), help="length unit [default nmi]"
    )
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument("--plot", default=None, metavar="FILE", help="write a figure (.png, .pdf, .svg)")
    p.set_defaults(run=run)
    return p


def _imu_from_args(args):
    import dataclasses as dc

    from . import sensors

    if args.imu and args.grade:
        raise _UsageError("--imu and --grade: give one of them")
    try:
        imu = (
            sensors.load_imu(args.imu)
            if args.imu
            else sensors.from_grade(args.grade or "navigation")
        )
    except ValueError as err:
        raise _UsageError(f"{'--imu' if args.imu else '--grade'}: {err}") from None
    gyro, accel = dc.asdict(imu.gyro), dc.asdict(imu.accel)
    for flag, triad, field, dim in _IMU_FLAGS:
        text = getattr(args, flag.lstrip("-").replace("-", "_"))
        if text is not None:
            try:
                (gyro if triad == "gyro" else accel)[field] = units.parse(text, dim)
            except ValueError as err:
                raise _UsageError(f"{flag}: {err}") from None
    try:
        return sensors.IMUSpec(gyro=sensors.SensorSpec(**gyro), accel=sensors.SensorSpec(**accel))
    except ValueError as err:
        raise _UsageError(str(err)) from None


def _stochastic_inputs(args):
    latitude, duration, step = _mission_grid(args, max_steps=2e6)
    n = round(duration / step)
    t = np.linspace(0.0, n * step, n + 1)
    return _imu_from_args(args), latitude, t, _plot_path(args)


def _covariance_lines(args, cov, rows, latitude, scale) -> list:
    """The text output of ``inspro covariance``."""
    lines = [
        f"inspro covariance: {args.model} model, latitude {math.degrees(latitude):.4g} deg, "
        f"{_fmt_time(float(cov.t[-1]))}, exact (Van Loan) discretisation",
        "",
        f"error budget at {_fmt_time(float(cov.t[-1]))} (horizontal; contributions' variances add)",
    ]
    lines += _table(
        ["source", f"1-sigma [{args.unit}]", "share of variance"],
        [[g, f"{sg / scale:.4g}", f"{100 * f:.1f} %"] for g, sg, f in rows],
        1,
    )
    marks = schuler_marks(float(cov.t[-1]))
    idx = [int(np.argmin(np.abs(cov.t - m))) for m in marks]
    lines += ["", f"horizontal error [{args.unit}] (2-D distribution of the correlated N/E error)"]
    lines += _table(
        ["", *[_fmt_time(float(cov.t[i])) for i in idx]],
        [
            ["DRMS", *[f"{cov.drms[i] / scale:.4g}" for i in idx]],
            ["CEP50", *[f"{cov.cep50[i] / scale:.4g}" for i in idx]],
            ["R95", *[f"{cov.r95[i] / scale:.4g}" for i in idx]],
        ],
        1,
    )
    return lines


def _run_covariance(args) -> int:
    from . import covariance

    imu, latitude, t, plot = _stochastic_inputs(args)
    try:
        cov = covariance.covariance(imu, t, latitude, model=args.model)
    except ValueError as err:
        raise _UsageError(str(err)) from None
    scale = _LENGTH_UNITS[args.unit]
    if plot is not None:
        from . import plots
        from ._io import save_figure

        save_figure(
            plots.error_budget(
                cov,
                length_unit=args.unit,
                title=f"Error budget, {args.model}, {math.degrees(latitude):.3g} deg",
            ),
            plot,
            dpi=120,
        )
    rows = cov.budget_table()

    def as_json():
        return {
            "model": args.model,
            "latitude_deg": math.degrees(latitude),
            "times_s": [float(x) for x in cov.t],
            "drms_m": [float(x) for x in cov.drms],
            "cep50_m": [float(x) for x in cov.cep50],
            "r95_m": [float(x) for x in cov.r95],
            "position_sigma_m": [[float(v) for v in r] for r in cov.position_sigma],
            "budget_at_end": [{"source": g, "sigma_m": s, "variance_share": f} for g, s, f in rows],
        }

    _emit(
        args, plot, as_json, lambda: "\n".join(_covariance_lines(args, cov, rows, latitude, scale))
    )
    return 0


def schuler_marks(duration: float):
    from .schuler import default_marks

    return default_marks(duration)


def _run_montecarlo(args) -> int:
    import jax

    from . import covariance, montecarlo

    imu, latitude, t, plot = _stochastic_inputs(args)
    if not 2 <= args.samples <= 10**8:
        raise _UsageError(f"--samples: {args.samples} must be between 2 and 1e8")
    try:
        mc = montecarlo.monte_carlo(
            jax.random.PRNGKey(args.seed),
            imu,
            t,
            latitude,
            n_samples=args.samples,
            model=args.model,
            generator=args.generator,
        )
        cov = covariance.covariance(imu, t, latitude, model=args.model)
    except ValueError as err:
        raise _UsageError(str(err)) from None
    scale = _LENGTH_UNITS[args.unit]
    if plot is not None:
        from . import plots
        from ._io import save_figure

        fig = plots.position_errors(
            t,
            {
                "MC DRMS": mc.drms,
                "covariance DRMS": cov.drms,
                "MC CEP50": mc.cep50,
                "covariance CEP50": cov.cep50,
                "MC R95": mc.r95,
                "covariance R95": cov.r95,
            },
            length_unit=args.unit,
            title=f"Monte Carlo ({mc.n_samples:,} samples) vs covariance",
        )
        save_figure(fig, plot, dpi=120)

    def as_json():
        return {
            "model": args.model,
            "samples": mc.n_samples,
            "path": mc.path,
            "devices": mc.devices,
            "times_s": [float(x) for x in t],
            "drms_m": [float(x) for x in mc.drms],
            "cep50_m": [float(x) for x in mc.cep50],
            "r95_m": [float(x) for x in mc.r95],
            "covariance_drms_m": [float(x) for x in cov.drms],
            "covariance_cep50_m": [float(x) for x in cov.cep50],
            "covariance_r95_m": [float(x) for x in cov.r95],
        }

    def as_text():
        marks = schuler_marks(float(t[-1]))
        idx = [int(np.argmin(np.abs(t - m))) for m in marks]
        lines = [
            f"inspro montecarlo: {mc.n_samples:,} samples ({mc.path} path, {mc.devices} device(s)), "
            f"{args.model} model, latitude {math.degrees(latitude):.4g} deg",
            "",
        ]
        rows = []
        for name, a, b in (
            ("DRMS", mc.drms, cov.drms),
            ("CEP50", mc.cep50, cov.cep50),
            ("R95", mc.r95, cov.r95),
        ):
            rows.append([f"{name} Monte Carlo", *[f"{a[i] / scale:.4g}" for i in idx]])
            rows.append([f"{name} covariance", *[f"{b[i] / scale:.4g}" for i in idx]])
        head = [f"horizontal [{args.unit}]", *[_fmt_time(float(t[i])) for i in idx]]
        return "\n".join(lines + _table(head, rows, 1))

    _emit(args, plot, as_json, as_text)
    return 0


def _report_parser(sub) -> None:
    p = sub.add_parser(
        "report",
        help="a self-contained HTML report of a budget study (mission, assumptions, allocation, plots)",
        description="Write one HTML file with the study, the assumptions, the allocation and the figures.",
    )
    p.add_argument(
        "study", nargs="?", default=None, help="study TOML file [default: the built-in study]"
    )
    p.add_argument("-o", "--output", required=True, metavar="FILE.html", help="the report to write")
    p.add_argument("--json", action="store_true", help="print {report, study} as JSON")
    p.set_defaults(run=_run_report)


def _run_report(args) -> int:
    from . import budget, report
    from ._io import check_output_path

    try:
        out = check_output_path(args.output, (".html", ".htm"), "--output")
        study = budget.load_study(args.study)
    except ValueError as err:
        raise _UsageError(str(err)) from None
    name = args.study or "built-in study"
    report.write_report(study, name, out)
    if args.json:
        print(json.dumps({"report": str(out), "study": name}))
    else:
        print(f"report written to {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="inspro",
        description="Differentiable INS error budgets and sensor-specification studies.",
    )
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    _drift_parser(sub)
    _budget_parser(sub)
    _stochastic_parser(
        sub,
        "covariance",
        "error budget of a stochastic IMU spec by linear covariance (DRMS, CEP50, R95)",
        _run_covariance,
    )
    _report_parser(sub)
    mc = _stochastic_parser(
        sub,
        "montecarlo",
        "Monte Carlo of a stochastic IMU spec, with the covariance prediction beside it",
        _run_montecarlo,
    )
    mc.add_argument("--samples", type=int, default=10000, help="number of samples [default 10000]")
    mc.add_argument("--seed", type=int, default=0, help="random seed [default 0]")
    mc.add_argument(
        "--generator",
        choices=("splitmix", "threefry"),
        default="splitmix",
        help="normals driving the noise: fast counter-based (default) or jax.random.normal",
    )
    return parser


def _version() -> str:
    from . import __version__

    return f"inspro {__version__}"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``inspro`` command; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # --help, --version or a usage error (already printed)
        return int(exit_.code or 0)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return args.run(args)
    except _UsageError as err:
        print(f"inspro {args.command}: error: {err}", file=sys.stderr)
        return 2
    except ValueError as err:  # the API's own boundary checks
        print(f"inspro {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
