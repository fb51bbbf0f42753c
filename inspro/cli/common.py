"""What every command shares: flag parsing in engineering units, one-line errors, the
output (JSON or text, and the plot line), time formatting, text tables."""

from __future__ import annotations

import argparse
import json
import math

from .. import units
from .._table import aligned
from ..earth import EARTHS

LENGTH_UNITS = {"m": 1.0, "km": units.KM, "nmi": units.NMI}


class UsageError(Exception):
    """A bad flag value: reported on one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def field_attr(flag: str) -> str:
    """The argparse attribute of a flag: ``--gyro-drift`` -> ``gyro_drift``."""
    return flag.lstrip("-").replace("-", "_")


def add_earth_flag(p) -> None:
    p.add_argument(
        "--earth",
        default="sphere",
        choices=tuple(EARTHS),
        help="Earth of the 3D model: the sphere (R = WGS84 a, g = 9.80665) or the WGS84 "
        "ellipsoid with normal gravity [default sphere]",
    )


def earth_choice(args, model: str):
    """The Earth of ``--earth`` for ``model`` (the single channel keeps the sphere)."""
    from ..earth import earth_named

    if args.earth == "sphere":
        return earth_named("sphere")
    if model == "single-channel":
        raise UsageError(
            "--earth wgs84-ellipsoid: the single-channel model keeps the lecture notes' "
            "sphere; use --model local-level"
        )
    return earth_named(args.earth, "--earth")


def parse_flag(args, flag: str, expected: str, default_unit: str | None = None) -> float:
    text = getattr(args, field_attr(flag))
    try:
        return units.parse(text, expected, default_unit=default_unit)
    except ValueError as err:
        raise UsageError(f"{flag}: {err}") from None


def ensure_finite(result) -> None:
    """Refuse a result with NaN or inf anywhere (nested dicts, lists, arrays): say so, exit 2,
    before any file is written."""
    import numpy as np

    def bad(x) -> bool:
        if isinstance(x, dict):
            return any(bad(v) for v in x.values())
        if isinstance(x, list | tuple):
            return any(bad(v) for v in x)
        if isinstance(x, float | int | np.ndarray | np.generic) and not isinstance(x, bool):
            return not bool(np.all(np.isfinite(np.asarray(x, dtype=float))))
        return False

    if bad(result):
        raise UsageError(
            "the result is not finite (NaN or inf): the errors grew beyond what the linear "
            "model and float64 represent; shorten --duration or reduce the error sources"
        )


from .._checks import (  # noqa: E402  (the linear regime; the memory a run may use)
    ANGLE_LIMIT_DEG,
    POSITION_LIMIT,
    available_memory,
)


def warn_if_nonlinear(command: str, position_m: float, angle_rad: float = 0.0) -> None:
    """One warning line on stderr when a result leaves the linear models' regime."""
    import sys

    from ..earth import WGS84

    if abs(angle_rad) > math.radians(ANGLE_LIMIT_DEG):
        print(
            f"inspro {command}: warning: an attitude error of {math.degrees(abs(angle_rad)):.3g} deg "
            f"exceeds {ANGLE_LIMIT_DEG:g} deg, where the small-angle error model holds; treat the "
            "numbers as indicative",
            file=sys.stderr,
        )
    limit = POSITION_LIMIT * WGS84.radius
    if abs(position_m) > limit:
        print(
            f"inspro {command}: warning: a position error of {abs(position_m) / 1000:.4g} km exceeds "
            f"{100 * POSITION_LIMIT:g} % of the Earth radius ({limit / 1000:.0f} km), where the linear "
            "error model holds; treat the numbers as indicative",
            file=sys.stderr,
        )


#: A step's rotation above which its constant (mean) environment no longer describes the
#: motion within it [deg].
TURN_PER_STEP_LIMIT_DEG = 45.0


def warn_if_off_model(
    command: str, altitude_m: float, turn_per_step_rad: float, step: float
) -> None:
    """One warning line on stderr when the motion leaves what the models describe: an
    altitude above 1 % of the Earth radius (the near-Earth gravity and curvature are
    extrapolated there), a turn that rotates the vehicle more than
    :data:`TURN_PER_STEP_LIMIT_DEG` within one step."""
    import sys

    from ..earth import WGS84

    limit = POSITION_LIMIT * WGS84.radius
    if abs(altitude_m) > limit:
        print(
            f"inspro {command}: warning: an altitude of {abs(altitude_m) / 1000:.4g} km exceeds "
            f"{limit / 1000:.0f} km ({100 * POSITION_LIMIT:g} % of the Earth radius), where the "
            "near-Earth gravity and curvature of the model hold; treat the numbers as indicative",
            file=sys.stderr,
        )
    turn = math.degrees(abs(turn_per_step_rad))
    if turn > TURN_PER_STEP_LIMIT_DEG:
        print(
            f"inspro {command}: warning: the vehicle turns at up to {turn / step:.4g} deg/s, "
            f"{turn:.4g} deg within one {step:g} s step (over {TURN_PER_STEP_LIMIT_DEG:g} deg), "
            "where a step's mean environment describes the motion; take a shorter step",
            file=sys.stderr,
        )


#: Memory a run keeps per output time [bytes], measured on this project's runs with a
#: margin (``drift`` single channel / 3D, ``covariance`` and ``montecarlo``), per
#: constraint time of a budget, and the runtime's own footprint.
BYTES_PER_TIME = {"drift": 800, "drift-3d": 5000, "covariance": 8000, "budget": 20000}


def check_memory(kind: str, count: float, what: str, fix: str) -> None:
    """Refuse up front a run whose estimated memory (``count`` times ``BYTES_PER_TIME[kind]``)
    exceeds :func:`available_memory`, saying what to change."""
    need = count * BYTES_PER_TIME[kind]
    have = available_memory()
    if need > have:
        raise UsageError(
            f"{what}: this run needs about {need / 1e9:.1f} GB ({count:,.0f} times); about "
            f"{have / 1e9:.1f} GB is available: {fix}"
        )


def emit(args, plot, make_json, make_text, csv=None) -> None:
    """Print the command's result: JSON (with the plot's and CSV's paths) or the text and a
    line per file written."""
    if args.json:
        out = make_json()
        if plot is not None:
            out["plot"] = str(plot)
        if csv is not None:
            out["csv"] = str(csv)
        print(json.dumps(out, indent=2, allow_nan=False))  # strict JSON: no NaN / Infinity
    else:
        print(make_text())
        if plot is not None:
            print(f"\nplot written to {plot}")
        if csv is not None:
            print(f"{'' if plot is not None else chr(10)}CSV written to {csv}")


def add_csv_flag(p) -> None:
    p.add_argument(
        "--csv",
        default=None,
        metavar="FILE",
        help="write the time series (and each source's contribution) as CSV, units in the header",
    )


def output_path(args, flag: str, suffixes: tuple[str, ...]):
    """The file ``flag`` names, checked before any work is done (writable, one of
    ``suffixes``); None when the flag was not given."""
    value = getattr(args, field_attr(flag), None)
    if value is None:
        return None
    from .._io import check_output_path

    try:
        return check_output_path(value, suffixes, flag)
    except ValueError as err:
        raise UsageError(str(err)) from None


def csv_path(args):
    """The --csv target, checked before any work is done (None when not asked for)."""
    return output_path(args, "--csv", (".csv",))


def mission_grid(args, max_steps: float) -> tuple[float, float, float]:
    """--latitude [rad], --duration and --step [s], checked (one-line errors)."""
    latitude = parse_flag(args, "--latitude", "angle", "deg")
    if abs(latitude) > math.pi / 2:
        raise UsageError(f"--latitude: {args.latitude!r} is outside [-90, 90] deg")
    duration = parse_flag(args, "--duration", "time", "h")
    step = parse_flag(args, "--step", "time", "s")
    if duration <= 0:
        raise UsageError(f"--duration: {args.duration!r} must be positive")
    if step <= 0 or step > duration:
        raise UsageError(
            f"--step: {args.step!r} must be positive and at most the duration ({args.duration})"
        )
    if duration / step > max_steps:
        limit = f"{max_steps:.0e}".replace("e+0", "e")  # 5e6
        raise UsageError(
            f"--step: {args.step!r} makes {duration / step:.3g} steps; use at most {limit}"
        )
    return latitude, duration, step


def plot_path(args):
    """The --plot target, checked before any work is done (None when not asked for)."""
    from .._io import FIGURE_FORMATS

    return output_path(args, "--plot", FIGURE_FORMATS)


fmt_time = units.show_time  # "30 s", "10 min", "1.5 h"


def parse_marks(args, duration: float, default) -> tuple[list[float], list[str]]:
    """--marks (comma-separated times; a bare number is hours) -> (times [s], labels as the
    user wrote them); without the flag ``default`` (times [s]) labelled by :func:`fmt_time`."""
    import itertools

    if args.marks is None:
        times = [float(m) for m in default]
        return times, [fmt_time(m) for m in times]
    texts = [m.strip() for m in args.marks.split(",")]
    try:
        times = [units.parse(m, "time", default_unit="h") for m in texts]
    except ValueError as err:
        raise UsageError(f"--marks: {err}") from None
    if (
        any(b <= a for a, b in itertools.pairwise(times))
        or times[0] <= 0
        or times[-1] > duration * (1 + 1e-12)
    ):
        raise UsageError(
            f"--marks: {args.marks!r} must be increasing, positive and within the duration"
        )
    labels = [m if any(c.isalpha() for c in m) else f"{m} h" for m in texts]
    return times, labels


def text_table(heads, rows, left: int) -> list[str]:
    """The CLI's tables: :func:`inspro._table.aligned`, the first ``left`` columns left."""
    return aligned(heads, rows, right_from=left)


def version() -> str:
    from .. import __version__

    return f"inspro {__version__}"


def add_mission_design_flags(p, out_help: str, plot_help: str) -> None:
    """The flags of the commands that re-design a mission file (``design``, ``tune``):
    ``--unit``, ``--json``, ``--out FILE.toml``, ``--plot``, ``--csv``."""
    p.add_argument(
        "--unit", default="m", choices=sorted(LENGTH_UNITS), help="length unit [default m]"
    )
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument("--out", default=None, metavar="FILE", help=out_help)
    p.add_argument("--plot", default=None, metavar="FILE", help=plot_help)
    add_csv_flag(p)


def mission_out_path(args):
    """``--out`` as a Path (None if not given), refused before any work unless it can be a
    mission file (.toml) in an existing directory."""
    from pathlib import Path

    if args.out is None:
        return None
    out = Path(args.out)
    if out.is_dir():
        raise UsageError(f"--out {args.out!r}: a directory, not a file")
    if not out.parent.is_dir():
        raise UsageError(f"--out {args.out!r}: directory {str(out.parent)!r} does not exist")
    if out.suffix != ".toml":
        raise UsageError(f"--out {args.out!r}: expected a file ending in .toml (a mission)")
    return out


def objective_words(statistic: str, over: str, time: float) -> str:
    """What a design or a tuning minimises, in words: ``"R95 at 3 min"``, ``"the heading
    1-sigma at 2 min"``, ..."""
    stat = statistic.upper() if statistic in ("drms", "cep50", "r95") else f"{statistic} 1-sigma"
    if " " in stat:
        return {
            "end": f"the {stat} at {fmt_time(time)}",
            "rms": f"the RMS of the {stat} over the outage that ends at {fmt_time(time)}",
            "worst": f"the worst {stat} at the end of the outages up to {fmt_time(time)}",
            "aided": f"the RMS of the {stat} while aided, up to {fmt_time(time)}",
        }[over]
    return {
        "end": f"{stat} at {fmt_time(time)}",
        "rms": f"the RMS of {stat} over the outage that ends at {fmt_time(time)}",
        "worst": f"the worst {stat} at the end of the outages up to {fmt_time(time)}",
        "aided": f"the RMS of {stat} while aided, up to {fmt_time(time)}",
    }[over]
