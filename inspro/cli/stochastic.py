"""``inspro covariance`` and ``inspro montecarlo``: a stochastic IMU spec, analysed."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from .. import sources as registry
from .. import units
from .._io import write_csv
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
        "--imu",
        default=None,
        metavar="FILE",
        help="IMU spec TOML (see examples/imu-*.toml) or a built-in part (stim300, hg9900, ...)",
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
        choices=registry.MODELS,
        help="error model [default local-level]",
    )
    p.add_argument(
        "--unit", default="nmi", choices=sorted(LENGTH_UNITS), help="length unit [default nmi]"
    )
    p.add_argument(
        "--marks",
        default=None,
        metavar="TIMES",
        help="comma-separated table columns (times of the --step grid), e.g. '1 h,4 h,8 h' "
        "[default: round times up to the duration]; the budget is printed at each",
    )
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument("--plot", default=None, metavar="FILE", help="write a figure (.png, .pdf, .svg)")
    add_csv_flag(p)
    add_earth_flag(p)
    p.set_defaults(run=run)
    return p


def _imu_from_args(args):
    import dataclasses as dc

    from .. import sensors

    if args.imu and args.grade:
        raise UsageError("--imu and --grade: give one of them")
    try:
        imu = (
            sensors.load_imu(args.imu)
            if args.imu
            else sensors.from_grade(args.grade or "navigation")
        )
    except ValueError as err:
        raise UsageError(f"{'--imu' if args.imu else '--grade'}: {err}") from None
    gyro, accel = dc.asdict(imu.gyro), dc.asdict(imu.accel)
    for flag, triad, field, dim in _IMU_FLAGS:
        text = getattr(args, field_attr(flag))
        if text is not None:
            try:
                (gyro if triad == "gyro" else accel)[field] = units.parse(text, dim)
            except ValueError as err:
                raise UsageError(f"{flag}: {err}") from None
    given = [flag for flag, *_ in _IMU_FLAGS if getattr(args, field_attr(flag))]
    origin = f"--imu {args.imu}" if args.imu else f"--grade {args.grade or 'navigation'}"
    if not (args.imu or args.grade):
        origin += " (the default)"
    if given:
        origin += " with " + ", ".join(given)
    try:
        imu = sensors.IMUSpec(gyro=sensors.SensorSpec(**gyro), accel=sensors.SensorSpec(**accel))
    except ValueError as err:
        raise UsageError(str(err)) from None
    return imu, origin


def _imu_lines(imu, origin: str) -> list[str]:
    """The IMU analysed, in datasheet units, at the top of every text output."""
    from .. import sensors

    return [f"IMU: {origin}"] + [f"  {line}" for line in sensors.describe(imu).splitlines()]


def _imu_json(imu, origin: str) -> dict:
    from .. import sensors

    return {"origin": origin, **sensors.datasheet(imu)}


def _stochastic_inputs(args):
    latitude, duration, step = mission_grid(args, max_steps=2e6)
    check_memory(
        "covariance", duration / step, "--duration / --step",
        "use a coarser --step (the discretisation is exact at any step)",
    )  # fmt: skip
    n = round(duration / step)
    t = np.linspace(0.0, n * step, n + 1)
    imu, origin = _imu_from_args(args)
    return imu, origin, latitude, t, plot_path(args)


def _marks(args, t) -> tuple[list[int], list[str]]:
    """Indices into the output grid ``t`` of --marks (default: round times up to the end)
    and their labels; a mark must be a time of the grid (a multiple of --step)."""
    from .. import schuler

    default = [m for m in schuler.default_marks(float(t[-1])) if np.min(np.abs(t - m)) < 1e-6]
    times, labels = parse_marks(args, float(t[-1]), default)  # default: those on the grid
    idx = []
    for m, label in zip(times, labels, strict=True):
        k = int(np.argmin(np.abs(t - m)))
        if abs(t[k] - m) > 1e-9 * max(1.0, m):
            raise UsageError(
                f"--marks: {label!r} is not a time of the --step {args.step!r} grid; use "
                "multiples of the step"
            )
        idx.append(k)
    return idx, labels


def _budget_rows(cov, idx) -> tuple[list[str], list[list[tuple[float, float]]]]:
    """Groups (largest at the last mark first) and, per group, (sigma [m], share) per mark."""
    tables = [{g: (sg, f) for g, sg, f in cov.budget_table(float(cov.t[k]))} for k in idx]
    order = [g for g, _s, _f in cov.budget_table(float(cov.t[idx[-1]]))]
    return order, [[tab[g] for tab in tables] for g in order]


def _earth_note(args) -> str:
    return ", on the WGS84 ellipsoid (normal gravity)" if args.earth != "sphere" else ""


def _model_note(model: str, duration: float) -> list[str]:
    from ..local_level import single_channel_note

    note = single_channel_note(duration) if model == "single-channel" else None
    return [] if note is None else [f"note: {note}"]


def _covariance_lines(args, cov, imu_lines, idx, labels, latitude, scale) -> list:
    """The text output of ``inspro covariance``."""
    lines = [
        f"inspro covariance: {args.model} model, latitude {math.degrees(latitude):.4g} deg, "
        f"{fmt_time(float(cov.t[-1]))}, exact (Van Loan) discretisation{_earth_note(args)}",
        *imu_lines,
        *_model_note(args.model, float(cov.t[-1])),
        "",
        f"horizontal error [{args.unit}] (2-D distribution of the correlated N/E error)",
    ]
    lines += text_table(
        ["", *labels],
        [
            ["DRMS", *[f"{cov.drms[i] / scale:.4g}" for i in idx]],
            ["CEP50", *[f"{cov.cep50[i] / scale:.4g}" for i in idx]],
            ["R95", *[f"{cov.r95[i] / scale:.4g}" for i in idx]],
        ],
        1,
    )
    order, cells = _budget_rows(cov, idx)
    lines += [
        "",
        f"error budget: horizontal 1-sigma [{args.unit}] of each source (share of the variance; "
        "contributions' variances add)",
    ]
    lines += text_table(
        ["source", *labels],
        [
            [g, *[f"{sg / scale:.4g} ({100 * f:.0f} %)" for sg, f in row]]
            for g, row in zip(order, cells, strict=True)
        ],
        1,
    )
    return lines


def _run_grades(args) -> int:
    """``inspro covariance --grades``: every catalog grade's R95 like for like."""
    from .. import covariance

    given = [f for f, *_ in _IMU_FLAGS if getattr(args, field_attr(f)) is not None]
    if args.imu or args.grade or args.plot or args.csv or given:
        raise UsageError(
            "--grades: compares the catalog's own grades (no --imu, --grade, sensor flags, "
            "--plot or --csv)"
        )
    latitude = parse_flag(args, "--latitude", "angle", "deg")
    if abs(latitude) > math.pi / 2:
        raise UsageError(f"--latitude: {args.latitude!r} is outside [-90, 90] deg")
    radius = parse_flag(args, "--radius", "length", None)
    if not radius > 0:
        raise UsageError(f"--radius: {args.radius!r} must be positive")
    horizon = 24 * 3600.0  # --marks as on every command (a bare number is hours)
    times, _labels = parse_marks(args, horizon, (60.0, 600.0, 3600.0))
    table = covariance.grade_table(
        latitude, times=times, radius=radius, horizon=horizon, model=args.model,
        earth=earth_choice(args, args.model),
    )  # fmt: skip
    if args.json:
        data = {
            "model": args.model,
            "latitude_deg": math.degrees(latitude),
            "radius_m": radius,
            "times_s": [float(x) for x in table.times],
            "grades": [
                {
                    "grade": g,
                    "r95_m": [float(v) for v in table.r95[i]],
                    "linear": [bool(v) for v in table.linear[i]],
                    "time_to_radius_s": (
                        float(table.time_to_radius[i])
                        if math.isfinite(table.time_to_radius[i])
                        else None
                    ),
                }
                for i, g in enumerate(table.grades)
            ],
        }
        print(json.dumps(data, indent=2))
        return 0
    print(
        f"inspro covariance: every catalog grade, like for like (turn-on biases and random "
        f"walks only, no initial error), {args.model} model, latitude "
        f"{math.degrees(latitude):.4g} deg; free-inertial from turn-on"
    )
    print()
    print(table.text(args.unit))
    return 0


def _run_covariance(args) -> int:
    from .. import covariance

    if args.grades:
        return _run_grades(args)
    imu, origin, latitude, t, plot = _stochastic_inputs(args)
    idx, labels = _marks(args, t)
    try:
        cov = covariance.covariance(
            imu, t, latitude, model=args.model, earth=earth_choice(args, args.model)
        )
    except ValueError as err:
        raise UsageError(str(err)) from None
    scale = LENGTH_UNITS[args.unit]
    ensure_finite([cov.drms, cov.cep50, cov.r95, cov.P])
    warn_if_nonlinear("covariance", float(np.max(cov.r95)))
    csv = csv_path(args)
    if plot is not None:
        from .. import plots
        from .._io import save_figure

        save_figure(
            plots.error_budget(
                cov,
                length_unit=args.unit,
                title=f"Error budget, {args.model}, {math.degrees(latitude):.3g} deg",
            ),
            plot,
            dpi=120,
        )
    if csv is not None:
        _covariance_csv(csv, cov)
    order, cells = _budget_rows(cov, idx)

    def as_json():
        return {
            "model": args.model,
            "earth": args.earth,
            "latitude_deg": math.degrees(latitude),
            "imu": _imu_json(imu, origin),
            "times_s": [float(x) for x in cov.t],
            "drms_m": [float(x) for x in cov.drms],
            "cep50_m": [float(x) for x in cov.cep50],
            "r95_m": [float(x) for x in cov.r95],
            "position_sigma_m": [[float(v) for v in r] for r in cov.position_sigma],
            "marks": [
                {
                    "label": label,
                    "time_s": float(cov.t[k]),
                    "drms_m": float(cov.drms[k]),
                    "r95_m": float(cov.r95[k]),
                    "budget": [
                        {"source": g, "sigma_m": row[j][0], "variance_share": row[j][1]}
                        for g, row in zip(order, cells, strict=True)
                    ],
                }
                for j, (k, label) in enumerate(zip(idx, labels, strict=True))
            ],
        }

    emit(
        args,
        plot,
        as_json,
        lambda: "\n".join(
            _covariance_lines(args, cov, _imu_lines(imu, origin), idx, labels, latitude, scale)
        ),
        csv=csv,
    )
    return 0


def _covariance_csv(path, cov) -> None:
    """Time series of the covariance analysis: DRMS, CEP50, R95, N/E/D sigmas and each
    source's horizontal 1-sigma [m]."""
    idx = cov.horizontal_index
    cols = {
        "time_s": cov.t,
        "drms_m": cov.drms,
        "cep50_m": cov.cep50,
        "r95_m": cov.r95,
        "sigma_north_m": cov.position_sigma[:, 0],
        "sigma_east_m": cov.position_sigma[:, 1],
        "sigma_down_m": cov.position_sigma[:, 2],
    }
    for g, c in cov.contributions.items():
        var = sum(np.asarray(c)[:, i, i] for i in idx)
        cols[f"{g} horizontal sigma_m"] = np.sqrt(np.maximum(var, 0.0))
    write_csv(path, cols)


#: The longest Monte Carlo the command starts [s of estimated work on 2 cores]; the API
#: (inspro.montecarlo.monte_carlo) runs any.
MAX_WORK_SECONDS = 3600.0


def _check_work(seconds: float, args, n_times: int) -> None:
    """Refuse a run estimated past :data:`MAX_WORK_SECONDS`, saying what to change; say how
    long one of over a minute will be before it starts."""
    import sys

    work = f"{args.samples:,} samples x {n_times:,} output times"
    span, unit = next((seconds / d, u) for d, u in ((3600, "h"), (60, "min"), (1, "s"))
                      if seconds >= 2 * d or d == 1)  # fmt: skip
    about = f"{span:.2g} {unit}"  # 1441 s: "24 min"
    if seconds > MAX_WORK_SECONDS:
        raise UsageError(
            f"--samples: {work} is about {about} of work on 2 cores (at most "
            f"{units.show_time(MAX_WORK_SECONDS)}): use fewer --samples (10^6 give the DRMS to "
            "0.1 %) or a coarser --step; the API (inspro.montecarlo.monte_carlo) runs any"
        )
    if seconds > 60.0:
        print(
            f"inspro montecarlo: {work}, about {about} of work on 2 cores; Ctrl-C stops it",
            file=sys.stderr,
        )


def _run_montecarlo(args) -> int:
    import jax

    from .. import montecarlo
    from ..progress import TqdmProgress

    imu, origin, latitude, t, plot = _stochastic_inputs(args)
    idx, labels = _marks(args, t)
    csv = csv_path(args)
    if not 2 <= args.samples <= 10**8:
        raise UsageError(f"--samples: {args.samples} must be between 2 and 1e8")
    if not 0 <= args.seed < 2**63:
        raise UsageError(f"--seed: {args.seed} must be an integer in [0, 2^63)")
    _check_work(montecarlo.work_seconds(imu, len(t), args.samples, args.model), args, len(t))
    try:
        mc = montecarlo.monte_carlo(
            jax.random.PRNGKey(args.seed),
            imu,
            t,
            latitude,
            n_samples=args.samples,
            model=args.model,
            earth=earth_choice(args, args.model),
            generator=args.generator,
            progress=TqdmProgress(delay=3.0),  # a bar on stderr once a run lasts 3 s
        )
    except ValueError as err:
        raise UsageError(str(err)) from None
    cov = mc.covariance  # the prediction the run is compared with (built once, in the run)
    scale = LENGTH_UNITS[args.unit]
    ensure_finite([mc.drms, mc.cep50, mc.r95, cov.drms])
    warn_if_nonlinear("montecarlo", float(np.max(mc.r95)))
    if plot is not None:
        from .. import plots
        from .._io import save_figure

        fig = plots.monte_carlo_check(mc, length_unit=args.unit)
        save_figure(fig, plot, dpi=120)
    if csv is not None:
        write_csv(
            csv,
            {
                "time_s": t,
                "mc_drms_m": mc.drms,
                "mc_cep50_m": mc.cep50,
                "mc_r95_m": mc.r95,
                "covariance_drms_m": cov.drms,
                "covariance_cep50_m": cov.cep50,
                "covariance_r95_m": cov.r95,
            },
        )
    order, cells = _budget_rows(cov, idx)

    def as_json():
        return {
            "model": args.model,
            "earth": args.earth,
            "imu": _imu_json(imu, origin),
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
            "marks": [
                {
                    "label": label,
                    "time_s": float(t[k]),
                    "budget": [
                        {"source": g, "sigma_m": row[j][0], "variance_share": row[j][1]}
                        for g, row in zip(order, cells, strict=True)
                    ],
                }
                for j, (k, label) in enumerate(zip(idx, labels, strict=True))
            ],
        }

    def as_text():
        lines = [
            f"inspro montecarlo: {mc.n_samples:,} samples ({mc.path} path, {mc.devices} device(s)), "
            f"{args.model} model, latitude {math.degrees(latitude):.4g} deg{_earth_note(args)}",
            *_imu_lines(imu, origin),
            *_model_note(args.model, float(mc.t[-1])),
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
        head = [f"horizontal [{args.unit}]", *labels]
        lines += text_table(head, rows, 1)
        lines += ["", f"error budget (covariance): horizontal 1-sigma [{args.unit}] of each source"]
        lines += text_table(
            ["source", *labels],
            [
                [g, *[f"{sg / scale:.4g} ({100 * f:.0f} %)" for sg, f in row]]
                for g, row in zip(order, cells, strict=True)
            ],
            1,
        )
        return "\n".join(lines)

    emit(args, plot, as_json, as_text, csv=csv)
    return 0


def add_covariance_parser(sub) -> None:
    p = _stochastic_parser(
        sub,
        "covariance",
        "error budget of a stochastic IMU spec by linear covariance (DRMS, CEP50, R95)",
        _run_covariance,
    )
    p.add_argument(
        "--grades",
        action="store_true",
        help="instead: every catalog grade like for like (its biases and random walks): R95 "
        "at the --marks (default 1, 10, 60 min) and the time until R95 reaches --radius",
    )
    p.add_argument("--radius", default="1 nmi", metavar="L", help="with --grades [default '1 nmi']")


def add_montecarlo_parser(sub) -> None:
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
