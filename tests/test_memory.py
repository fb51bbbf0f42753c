"""Runs that would not fit in memory are refused up front with the estimate and what to
change, never an out-of-memory traceback: each command runs in a subprocess under an
address-space limit (resource.setrlimit), and either succeeds or exits 2 with the message."""

import subprocess
import sys
import textwrap

import pytest

LIMIT_GB = 3

ROWS = [
    (["drift", "--model", "local-level", "--duration", "1388h", "--step", "1s"], 2),
    (["covariance", "--duration", "555h", "--step", "1s"], 2),
    (["drift", "--model", "local-level", "--duration", "24h", "--step", "1s"], 0),
]


@pytest.mark.parametrize(("argv", "code"), ROWS, ids=[" ".join(r[0][:4]) for r in ROWS])
def test_too_big_is_refused_under_a_memory_limit(argv, code, tmp_path):
    script = textwrap.dedent(
        f"""
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, ({LIMIT_GB} << 30, {LIMIT_GB} << 30))
        from inspro import cli
        sys.exit(cli.main(sys.argv[1:]))
        """
    )
    proc = subprocess.run(
        [sys.executable, "-c", script, *argv], capture_output=True, text=True, timeout=600,
        cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == code, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    if code == 2:
        line = proc.stderr.strip()
        assert "\n" not in line and "this run needs about" in line and "GB is available" in line
        assert "use a coarser --step" in line
