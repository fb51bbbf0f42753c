"""``inspro budget`` and ``inspro report``: one study pipeline (:func:`inspro.budget.run_study`)
behind both, so the same study gives the same answer and exit status."""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from .. import units
from .._io import write_csv
from .._table import aligned
from .common import (
    UsageError,
    add_csv_flag,
    check_memory,
    csv_path,
    emit,
    ensure_finite,
    fmt_time,
    plot_path,
)


def add_budget_parser(sub) -> None:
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
    p.add_argument(
        "study",
        nargs="?",
        default=None,
        help="study TOML file, or an aided mission file with [sources] (schemas in docs/guides/budgets.md and aided.md)",
    )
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
    p.add_argument(
        "--grades",
        action="store_true",
        help="aided missions: also find the cheapest catalog grades (gyro, accelerometer) "
        "whose IMU meets the requirements",
    )
    what_if = p.add_argument_group(
        "what-ifs on top of a study file (a comma-separated list sweeps: one row per "
        "combination; an aided mission: edit its file)"
    )
    what_if.add_argument("--latitude", metavar="LAT", help="e.g. '60 deg' or '0,30,60' (degrees)")
    what_if.add_argument("--duration", metavar="T", help="e.g. '8 h' or '2,4,8' (hours)")
    what_if.add_argument("--rate", metavar="V", help="requirement drift rate, e.g. '1 nmi/h'")
    what_if.add_argument("--bound", metavar="L", help="requirement bound, e.g. '2 nmi'")
    what_if.add_argument(
        "--statistic", metavar="S", help="e.g. '95%%', '1-sigma', 'CEP50', 'worst-case'"
    )
    what_if.add_argument(
        "--model", metavar="M", help="'single-channel' or 'local-level' (the 3D model)"
    )
    add_csv_flag(p)
    p.set_defaults(run=_run_budget)


#: --flag: (dimension, unit of a bare number) of the what-if overrides.
_WHAT_IF = {
    "--latitude": ("angle", "deg"),
    "--duration": ("time", "h"),
    "--rate": ("velocity", None),
    "--bound": ("length", None),
    "--statistic": (None, None),
    "--model": (None, None),
}


def _what_ifs(args) -> dict:
    """``{field: [values, SI]}`` of the overrides given (one-line errors naming the flag)."""
    from ..budget import MODELS, STATISTICS

    out: dict[str, list] = {}
    for flag, (dim, default_unit) in _WHAT_IF.items():
        text = getattr(args, flag[2:])
        if text is None:
            continue
        items = [t.strip() for t in str(text).split(",")]
        if not all(items):
            raise UsageError(f"{flag}: {text!r} has an empty item")
        choices = {"--model": tuple(MODELS), "--statistic": tuple(STATISTICS)}.get(flag)
        if choices is not None:  # a word from a list
            bad = [t for t in items if t not in choices]
            if bad:
                raise UsageError(f"{flag}: {bad[0]!r}; expected one of {', '.join(choices)}")
            out[flag[2:]] = items
            continue
        values = []
        for t in items:
            try:
                values.append(units.parse(t, dim, default_unit=default_unit))
            except ValueError as err:
                raise UsageError(f"{flag}: {err}") from None
        if flag == "--latitude" and any(abs(v) > math.pi / 2 for v in values):
            raise UsageError(f"{flag}: {text!r} is outside [-90, 90] deg")
        if flag != "--latitude" and any(not v > 0 for v in values):
            raise UsageError(f"{flag}: {text!r} must be positive")
        out[flag[2:]] = values
    if "rate" in out and "bound" in out:
        raise UsageError("--rate and --bound: give one (the requirement is a rate or a bound)")
    return out


def _apply_what_ifs(study, what: dict):
    """The study with single-valued overrides applied (a ValueError becomes one line)."""
    from ..budget import what_if

    try:
        return what_if(study, **{k: v[0] for k, v in what.items()})
    except ValueError as err:
        raise UsageError(str(err)) from None


def _run_budget(args) -> int:
    from .. import budget

    plot = plot_path(args)
    csv = csv_path(args)
    if not 2 <= args.pareto <= 500:
        raise UsageError(f"--pareto: {args.pareto} must be between 2 and 500")
    from .aided import is_aided_mission, run_aided_budget

    if is_aided_mission(args.study):
        given = [f for f in _WHAT_IF if getattr(args, f[2:]) is not None]
        if given:  # they were silently ignored: the mission file holds these
            raise UsageError(
                f"{given[0]}: the what-ifs apply to study files; on an aided mission edit its "
                "file (trajectory, [[requirement]])"
            )
        return run_aided_budget(args, plot, csv)
    if args.grades:
        raise UsageError("--grades: applies to aided missions (files with [[aid]])")
    what = _what_ifs(args)
    try:
        study = budget.load_study(args.study)
    except ValueError as err:
        raise UsageError(str(err)) from None
    check_memory("budget", study.mission.points, "mission.points", "use fewer constraint times")
    name = args.study or "built-in study"
    if any(len(v) > 1 for v in what.values()):
        return _run_sweep(args, study, name, what, plot, csv)
    study = _apply_what_ifs(study, what)
    result = budget.run_study(
        study,
        name=name,
        pareto_points=args.pareto if plot is not None or args.json else None,
        curve_points=CSV_POINTS if csv is not None else None,
    )
    alloc, derivative, cat, pareto = (
        result.allocation, result.cost_derivative, result.catalog, result.pareto
    )  # fmt: skip
    ensure_finite([alloc.achieved, alloc.bound, list(alloc.specs.values())])
    if plot is not None:
        from .. import plots
        from .._io import save_figure

        fig = plots.budget_allocation(
            alloc, pareto, title=f"Budget: {study.requirement.describe()}"
        )
        save_figure(fig, plot, dpi=120)
    csv = _study_csv(csv, result)
    emit(
        args,
        plot,
        lambda: _budget_json(name, study, alloc, derivative, cat, pareto),
        lambda: _budget_text(name, study, alloc, derivative, cat),
        csv=csv,
    )
    return 0 if alloc.feasible else 1


def _run_sweep(args, study, name, what, plot, csv) -> int:
    """A comma-separated what-if: one allocation per combination, printed as a table."""
    from .. import budget
    from ..progress import TqdmProgress

    if plot is not None:
        raise UsageError("--plot: a sweep prints a table (give one value per what-if to plot)")
    count = math.prod(len(v) for v in what.values())
    if count > 2000:
        raise UsageError(f"the what-ifs make {count} combinations; sweep at most 2000")
    try:
        table = budget.sweep(study, progress=TqdmProgress(), **what)
    except ValueError as err:
        raise UsageError(str(err)) from None
    if csv is not None:
        write_csv(csv, table.columns)
    if args.json:

        def plain(v):
            v = v.item() if hasattr(v, "item") else v
            return None if isinstance(v, float) and not math.isfinite(v) else v

        rows = [{k: plain(col[i]) for k, col in table.columns.items()} for i in range(len(table))]
        print(json.dumps({"study": name, "sweep": rows, "diagnoses": list(table.diagnoses)}))
    else:
        print(f"inspro budget: {name}: {len(table)} combinations (what-ifs on the study)")
        print(f"requirement: {study.requirement.describe()}; specs in datasheet units")
        print()
        print(table.text())
        if csv is not None:
            print(f"\ncsv: {csv}")
    return 0 if bool(table.columns["feasible"].all()) else 1


#: Times of the --csv curve through the mission (the constraint times are added to them).
CSV_POINTS = 400


def _study_csv(path, result):
    """The allocation through the whole mission as CSV (bound, achieved error at the
    statistic, each source's contribution [m]); nothing when the study is infeasible."""
    if path is None or result.curve_times is None:
        if path is not None:
            print(
                f"inspro: note: --csv {path}: not written (no feasible allocation)", file=sys.stderr
            )
        return None
    req = result.study.requirement
    start = req.start(result.study.mission.duration)
    bound = np.where(result.curve_times >= start, req.bound_at(result.curve_times), np.nan)
    cols = {"time_s": result.curve_times, "bound_m": bound, "achieved_m": result.curve_achieved}
    for s, c in (result.curve_contributions or {}).items():
        cols[f"{s} contribution_m"] = c
    write_csv(path, cols)
    return path


def _margin(m: float) -> str:
    if abs(m) < 1e-2:  # solver tolerance: the bound is met with equality
        return "0 nmi (the bound is met with equality where active)"
    return f"{m / units.NMI:.3g} nmi"


def _money(x: float) -> str:
    return f"{x:,.0f}"


def _budget_text(name, study, alloc, derivative, cat) -> str:
    m, r = study.mission, study.requirement
    lines = [
        f"inspro budget: {name}: {fmt_time(m.duration)} at {math.degrees(m.latitude):.4g} deg, "
        f"{m.model}, alignment {m.alignment}",
        f"requirement: {r.describe()} ({m.points} constraint times)",
    ]
    if m.model == "local-level" and r.k is not None:
        from ..budget import STATISTICS_RADIAL

        k = STATISTICS_RADIAL[r.statistic]
        lines.append(
            f"  3D: horizontal radial error, stationary, level, heading north; the bound holds "
            f"{k:.4g} x DRMS (valid for any N/E error ellipse)"
        )
    if m.model == "single-channel":
        from ..local_level import single_channel_note

        lines.append("  single channel: the bound holds one axis, not the horizontal error")
        note = single_channel_note(m.duration)
        if note is not None:
            lines.append("  note: " + note.replace("--model local-level", 'model = "local-level"'))
    lines.append("")
    if not alloc.feasible:
        lines.append(alloc.diagnosis)
        return "\n".join(lines)
    i = alloc.tightest_index()
    tc = alloc.times[i]
    shares = alloc.shares(i)
    head = [
        "source",
        "spec",
        "cost",
        f"share at {fmt_time(tc)}",
        f"error at {fmt_time(tc)} [nmi]",
    ]
    rows = []
    for s in alloc.specs:
        fixed = s in alloc.fixed
        tie = study.sources[s].tie if s in study.sources else None
        rows.append(
            [
                f"{s} ({' + '.join(tie)})" if tie else s,
                alloc.specs_display[s] + (" (fixed)" if fixed else ""),
                "-" if fixed else _money(alloc.cost_by_source[s]),
                f"{100 * shares[s]:.1f} %",
                f"{alloc.contributions[s][i] / units.NMI:.4g}",
            ]
        )
    lines += aligned(head, rows)
    lines += [
        "",
        f"total cost: {_money(alloc.cost)}",
        "active constraints at: "
        + ", ".join(dict.fromkeys(fmt_time(t) for t in alloc.critical_times)),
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
    from ..budget import STATISTICS, STATISTICS_RADIAL

    table = STATISTICS_RADIAL if mission.model == "local-level" else STATISTICS
    return table[requirement.statistic]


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
                "tie": list(study.sources[s].tie or ()) if s in study.sources else [],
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


def add_report_parser(sub) -> None:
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
    add_csv_flag(p)
    p.set_defaults(run=_run_report)


def _run_report(args) -> int:
    from .. import budget, report
    from .._io import check_output_path
    from .aided import is_aided_mission

    if is_aided_mission(args.study):
        return _run_aided_report(args)
    try:
        out = check_output_path(args.output, (".html", ".htm"), "--output")
        study = budget.load_study(args.study)
    except ValueError as err:
        raise UsageError(str(err)) from None
    check_memory("budget", study.mission.points, "mission.points", "use fewer constraint times")
    csv = csv_path(args)
    name = args.study or "built-in study"
    result = report.write_report(study, name, out)
    csv = _study_csv(csv, result)
    if args.json:
        info = {"report": str(out), "study": name, "feasible": result.feasible}
        print(json.dumps(info | ({"csv": str(csv)} if csv is not None else {})))
    else:
        print(f"report written to {out}")
        if csv is not None:
            print(f"CSV written to {csv}")
        if not result.feasible:
            print(result.allocation.diagnosis)
    return 0 if result.feasible else 1  # as `inspro budget`


def _run_aided_report(args) -> int:
    """``inspro report MISSION.toml``: the aided report (exit 1 when a requirement fails)."""
    from .. import report
    from .._io import check_output_path
    from ..aided import load_mission

    try:
        out = check_output_path(args.output, (".html", ".htm"), "--output")
        mission = load_mission(args.study)
    except ValueError as err:
        raise UsageError(str(err)) from None
    if getattr(args, "csv", None) is not None:
        raise UsageError("--csv: for an aided mission use inspro aided --csv")
    ok = report.write_aided_report(mission, out)
    if args.json:
        print(json.dumps({"report": str(out), "mission": mission.name, "met": ok}))
    else:
        print(f"report written to {out}")
    return 0 if ok else 1
