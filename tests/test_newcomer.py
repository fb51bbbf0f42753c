"""The newcomer path the README promises: clone, `make demo`, `make test`, then each example.

CI runs `make test` on a clean clone (that is the second step, for real); the example
commands run in tests/test_cli.py. Here: a fresh clone of the committed tree, the Makefile's
plan for `make demo` on it (a venv and an install come first), and the demo's own commands
run inside the clone with this environment's `inspro` (no network needed), which must write
both figures and leave the clone clean."""

import pathlib
import shlex
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent


def test_readme_and_ci_follow_the_same_path():
    setup = ROOT.joinpath("README.md").read_text().split("## Set-up", 1)[1].split("\n## ", 1)[0]
    assert "make demo" in setup and "make test" in setup
    assert "make test" in ROOT.joinpath(".ci", "run").read_text()


def test_make_demo_on_a_fresh_clone(tmp_path):
    clone = tmp_path / "inspro"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True, timeout=120)
    plan = subprocess.run(
        ["make", "-n", "demo"], cwd=clone, capture_output=True, text=True, check=True
    ).stdout
    # a fresh machine: the venv is made and inspro installed before the demo runs
    lines = plan.splitlines()
    venv = next(i for i, line in enumerate(lines) if "-m venv .venv" in line)
    install = next(i for i, line in enumerate(lines) if "pip install" in line and "-e ." in line)
    demo = [i for i, line in enumerate(lines) if line.startswith(".venv/bin/inspro ")]
    assert len(demo) == 2 and venv < install < demo[0]
    inspro = pathlib.Path(sys.executable).parent / "inspro"
    for i in demo:
        argv = shlex.split(lines[i])
        argv[0] = str(inspro)
        done = subprocess.run(argv, cwd=clone, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, (lines[i], done.stderr)
        assert "Traceback" not in done.stderr
    for png in ("demo-budget.png", "demo-drift.png"):
        assert (clone / png).stat().st_size > 10_000
    status = subprocess.run(
        ["git", "status", "--porcelain"], cwd=clone, capture_output=True, text=True, check=True
    ).stdout
    assert status == "", status  # the demo's outputs are ignored: the clone stays clean
