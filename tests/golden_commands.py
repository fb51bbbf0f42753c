"""The CLI commands whose output is kept as goldens (tests/goldens/): every command of the
documentation pages (docs/guides) and examples/README.md, and the two of ``make demo``. Plots go to a placeholder
directory, replaced by ``{tmp}`` in the stored text. tests/test_goldens.py compares them number by
number to the printed resolution, not byte for byte.

Regenerate (only when an output change is intended, and say so in the commit):
``python tests/golden_commands.py``.
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GOLDENS = Path(__file__).resolve().parent / "goldens"

README_COMMANDS = [
    "inspro drift",
    'inspro drift --gyro-drift "0.003 deg/h" --accel-bias "25 ug" --tilt "5 arcsec" '
    '--azimuth-drift "0.005 deg/h" --latitude 60 --duration "8 h" --plot drift.png',
    "inspro drift --json",
    "inspro covariance --imu examples/imu-navigation.toml --duration 8h --plot budget.png",
    'inspro covariance --grade tactical --arw "0.1 deg/sqrt(h)" --json',
    "inspro montecarlo --imu examples/imu-mems.toml --duration 10min --step 1s --samples 5000",
    "inspro budget",
    "inspro budget examples/cruise-4h.toml --json",
    "inspro budget --latitude 0,45,75 --model single-channel,local-level",
    "inspro report examples/cruise-4h.toml -o report.html",
    "inspro allan examples/static-mems.npy --rate 20Hz --columns gx,gy,gz,ax,ay,az "
    "--units gyro=deg/s,accel=g --plot allan.png --imu-out imu-fit.toml --kalibr-out imu.yaml",
    "inspro budget --plot demo-budget.png",
    "inspro drift --plot demo-drift.png",
]


def example_commands() -> list[str]:
    text = (ROOT / "examples" / "README.md").read_text()
    return [c.replace("docs/", "") for c in re.findall(r"`(inspro [^`]+)`", text)]


def commands() -> list[str]:
    return README_COMMANDS + example_commands()


def golden_name(cmd: str) -> str:
    slug = re.sub(r"[^a-z0-9]+", "-", cmd.lower().removeprefix("inspro ")).strip("-")
    return slug[:90] + ".txt"


_FILE_ARGS = re.compile(r"\.(png|pdf|svg|html)$")
_OUTPUT_FLAGS = ("--imu-out", "--kalibr-out", "--matlab-out", "--csv")


def argv_for(cmd: str, tmp: Path) -> list[str]:
    """The command's arguments with output files moved into ``tmp``, inputs from the repo."""
    out = []
    for a in shlex.split(cmd)[1:]:
        if _FILE_ARGS.search(a) or (out and out[-1] in _OUTPUT_FLAGS):
            a = str(tmp / Path(a).name)
        elif a.startswith("examples/"):
            a = str(ROOT / a)
        out.append(a)
    return out


def run(cmd: str, tmp: Path) -> tuple[int, str]:
    from inspro import cli

    buf, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(err):
        code = cli.main(argv_for(cmd, tmp))
    text = buf.getvalue().replace(str(tmp), "{tmp}").replace(str(ROOT), "{root}")
    return code, f"$ {cmd}\nexit {code}\n{text}"


def main() -> None:
    GOLDENS.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as d:
        for cmd in commands():
            _code, text = run(cmd, Path(d))
            (GOLDENS / golden_name(cmd)).write_text(text)
            print(golden_name(cmd), file=sys.stderr)


if __name__ == "__main__":
    main()
