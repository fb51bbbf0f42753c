"""Ctrl-C at any moment (while the libraries load, while compiling, solving, sampling) ends
the command with one line on stderr and status 130, no traceback, no partial file, and no
segmentation fault (one in three interrupted budget runs used to end with status 139)."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
INSPRO = Path(sys.executable).parent / "inspro"  # the installed command (make test's venv)

CASES = [
    (0.3, ["budget", str(ROOT / "examples" / "ship-24h.toml"), "--pareto", "300"]),
    (1.5, ["budget", str(ROOT / "examples" / "ship-24h.toml"), "--pareto", "300"]),
    (4.0, ["budget", str(ROOT / "examples" / "ship-24h.toml"), "--pareto", "300"]),
    (5.0, ["montecarlo", "--duration", "1h", "--step", "1s", "--samples", "2000000"]),
]


def _interrupted(command: list, delay: float, tmp_path) -> None:
    """Run ``command`` with a plot into ``tmp_path``, send SIGINT after ``delay`` s: one
    line on stderr, status 130, no traceback, nothing written."""
    proc = subprocess.Popen(
        [*command, "--plot", str(tmp_path / "out.png")], stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, cwd=tmp_path,
    )  # fmt: skip
    time.sleep(delay)
    assert proc.poll() is None, "the command ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (proc.returncode, err[-2000:])
    assert "Traceback" not in err
    lines = [
        line  # a long run's work estimate comes first ("about 24 min of work ...")
        for line in err.strip().splitlines()
        if not line.endswith("of work on 2 cores; Ctrl-C stops it")
    ]
    assert len(lines) == 1 and lines[0].endswith("interrupted"), lines
    assert list(tmp_path.iterdir()) == []  # neither the plot nor a temporary


@pytest.mark.parametrize(("delay", "argv"), CASES, ids=[f"{a[0]} at {d} s" for d, a in CASES])
def test_ctrl_c_is_one_line_status_130_and_no_partial_file(delay, argv, tmp_path):
    assert INSPRO.exists(), INSPRO
    _interrupted([str(INSPRO), *argv], delay, tmp_path)


@pytest.mark.parametrize("delay", [0.5, 3.0])
def test_python_m_inspro_cli_is_interrupted_the_same_way(delay, tmp_path):
    """``python -m inspro.cli`` too: at 0.5 s the libraries are loading (it printed
    'Exception ignored ... KeyboardInterrupt', the run went on and exited 0), at 3 s the
    command runs."""
    argv = ["budget", str(ROOT / "examples" / "ship-24h.toml"), "--pareto", "300"]
    _interrupted([sys.executable, "-m", "inspro.cli", *argv], delay, tmp_path)
