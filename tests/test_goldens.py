"""The CLI's output is kept byte for byte (tests/goldens/, made by tests/golden_commands.py):
every command of the documentation pages, of examples/README.md and of ``make demo``. Text is compared
exactly; ``--json`` output is compared as data, numbers to 1e-12 relative (the last bit of a
float may move with the XLA version; a changed answer may not)."""

import json
import math
from pathlib import Path

import golden_commands as gc
import pytest


def _close(a, b, path="$"):
    if isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), f"{path}: keys {list(a)} vs {list(b)}"
        for k in a:
            _close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{path}: length"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-300), f"{path}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{path}: {a!r} vs {b!r}"


@pytest.mark.parametrize("cmd", gc.commands(), ids=gc.golden_name)
def test_cli_output_is_unchanged(cmd, tmp_path):
    expected = (gc.GOLDENS / gc.golden_name(cmd)).read_text()
    code, got = gc.run(cmd, tmp_path)
    if code in (0, 1):  # every file the command was asked to write is there, whole
        for arg in gc.argv_for(cmd, tmp_path):
            if arg.startswith(str(tmp_path)):
                data = Path(arg).read_bytes()
                assert data, arg
                if arg.endswith(".png"):
                    assert data[:4] == b"\x89PNG", arg
    if "--json" in cmd:
        head_e, body_e = expected.split("\n", 2)[:2], expected.split("\n", 2)[2]
        head_g, body_g = got.split("\n", 2)[:2], got.split("\n", 2)[2]
        assert head_g == head_e
        _close(json.loads(body_g), json.loads(body_e))
    else:
        assert got == expected


def test_every_example_study_and_mission_is_run_by_a_golden():
    """The example files are run through the goldens (which replaced a separate loop over
    them): a new example file must appear in a documented command."""
    commands = " ".join(gc.commands())
    for path in sorted((gc.ROOT / "examples").glob("*.toml")):
        text = path.read_text()
        if "[mission]" in text:  # a study or an aided mission (the IMU files are inputs)
            assert f"examples/{path.name}" in commands, path.name
