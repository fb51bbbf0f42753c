"""``inspro covariance`` and ``inspro montecarlo``: a stochastic IMU spec, analysed."""

from __future__ import annotations

import argparse
import math

import numpy as np

from .. import units
from .common import (
    LENGTH_UNITS,
    UsageError,
    check_memory,
    emit,
    ensure_finite,
    fmt_time,
    mission_grid,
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
        "--unit", default="nmi", choices=sorted(LENGTH_UNITS), help="length unit [default nmi]"
    )
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument("--plot", default=None, metavar="FILE", help="write a figure (.png, .pdf, .svg)")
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
        text = getattr(args, flag.lstrip("-").replace("-", "_"))
        if text is not None:
            try:
                (gyro if triad == "gyro" else accel)[field] = units.parse(text, dim)
            except ValueError as err:
                raise UsageError(f"{flag}: {err}") from None
    try:
        return sensors.IMUSpec(gyro=sensors.SensorSpec(**gyro), accel=sensors.SensorSpec(**accel))
    except ValueError as err:
        raise UsageError(str(err)) from None


def _stochastic_inputs(args):
    latitude, duration, step = mission_grid(args, max_steps=2e6)
    check_memory(
        "covariance", duration / step, "--duration / --step",
        "use a coarser --step (the discretisation is exact at any step)",
    )  # fmt: skip
    n = round(duration / step)
    t = np.linspace(0.0, n * step, n + 1)
    return _imu_from_args(args), latitude, t, plot_path(args)


def _covariance_lines(args, cov, rows, latitude, scale) -> list:
    """The text output of ``inspro covariance``."""
    lines = [
        f"inspro covariance: {args.model} model, latitude {math.degrees(latitude):.4g} deg, "
        f"{fmt_time(float(cov.t[-1]))}, exact (Van Loan) discretisation",
        "",
        f"error budget at {fmt_time(float(cov.t[-1]))} (horizontal; contributions' variances add)",
    ]
    lines += text_table(
        ["source", f"1-sigma [{args.unit}]", "share of variance"],
        [[g, f"{sg / scale:.4g}", f"{100 * f:.1f} %"] for g, sg, f in rows],
        1,
    )
    marks = schuler_marks(float(cov.t[-1]))
    idx = [int(np.argmin(np.abs(cov.t - m))) for m in marks]
    lines += ["", f"horizontal error [{args.unit}] (2-D distribution of the correlated N/E error)"]
    lines += text_table(
        ["", *[fmt_time(float(cov.t[i])) for i in idx]],
        [
            ["DRMS", *[f"{cov.drms[i] / scale:.4g}" for i in idx]],
            ["CEP50", *[f"{cov.cep50[i] / scale:.4g}" for i in idx]],
            ["R95", *[f"{cov.r95[i] / scale:.4g}" for i in idx]],
        ],
        1,
    )
    return lines


def _run_covariance(args) -> int:
    from .. import covariance

    imu, latitude, t, plot = _stochastic_inputs(args)
    try:
        cov = covariance.covariance(imu, t, latitude, model=args.model)
    except ValueError as err:
        raise UsageError(str(err)) from None
    scale = LENGTH_UNITS[args.unit]
    ensure_finite([cov.drms, cov.cep50, cov.r95, cov.P])
    warn_if_nonlinear("covariance", float(np.max(cov.r95)))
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

    emit(
        args, plot, as_json, lambda: "\n".join(_covariance_lines(args, cov, rows, latitude, scale))
    )
    return 0


def schuler_marks(duration: float):
    from ..schuler import default_marks

    return default_marks(duration)


def _run_montecarlo(args) -> int:
    import jax

    from .. import montecarlo
    from ..progress import TqdmProgress

    imu, latitude, t, plot = _stochastic_inputs(args)
    if not 2 <= args.samples <= 10**8:
        raise UsageError(f"--samples: {args.samples} must be between 2 and 1e8")
    if not 0 <= args.seed < 2**63:
        raise UsageError(f"--seed: {args.seed} must be an integer in [0, 2^63)")
    try:
        mc = montecarlo.monte_carlo(
            jax.random.PRNGKey(args.seed),
            imu,
            t,
            latitude,
            n_samples=args.samples,
            model=args.model,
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
        head = [f"horizontal [{args.unit}]", *[fmt_time(float(t[i])) for i in idx]]
        return "\n".join(lines + text_table(head, rows, 1))

    emit(args, plot, as_json, as_text)
    return 0


def add_covariance_parser(sub) -> None:
    _stochastic_parser(
        sub,
        "covariance",
        "error budget of a stochastic IMU spec by linear covariance (DRMS, CEP50, R95)",
        _run_covariance,
    )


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
