"""The CLI's output against tests/goldens/ (made by tests/golden_commands.py): every command of
the documentation pages, of examples/README.md and of ``make demo``.

They test behaviour, not last bits. Text: line by line, the words equal (runs of spaces
count as one: a table's alignment follows its widest number) and every number equal to the
printed resolution: two printed numbers may differ by one unit of the finer one's last
digit, which is what a value within round-off of a rounding boundary prints on another CPU
or XLA build (26.195 prints 26.2 or 26.19), and by no more (26.2 against 26.18 fails).
``--json`` output: as data, every number to 1e-9 relative. A seeded Monte Carlo gives the
same statistics on every CPU to ~1e-11 (tests/test_reproducible.py), so it is held to the
same rule."""

import json
import math
import re
from pathlib import Path

import golden_commands as gc
import pytest

_NUMBER = re.compile(r"\d{1,3}(?:,\d{3})+(?:\.\d+)?|\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


def _value_and_unit(token: str) -> tuple[float, float]:
    """A printed number and one unit of its last digit (32,768 -> 1; 1.229e-06 -> 1e-09)."""
    mantissa, _, exponent = token.replace(",", "").lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return float(token.replace(",", "")), 10.0 ** (int(exponent or 0) - decimals)


def _same_text(got: str, expected: str) -> None:
    lines_g, lines_e = got.splitlines(), expected.splitlines()
    assert len(lines_g) == len(lines_e), f"{len(lines_g)} lines, expected {len(lines_e)}"
    for n, (g, e) in enumerate(zip(lines_g, lines_e, strict=True), 1):
        words_g = " ".join(_NUMBER.sub("#", g).split())
        words_e = " ".join(_NUMBER.sub("#", e).split())
        assert words_g == words_e, f"line {n}:\n  got      {g}\n  expected {e}"
        for tg, te in zip(_NUMBER.findall(g), _NUMBER.findall(e), strict=True):
            (vg, ug), (ve, ue) = _value_and_unit(tg), _value_and_unit(te)
            slack = min(ug, ue) * (1 + 1e-9) + 1e-9 * abs(ve)
            assert abs(vg - ve) <= slack, f"line {n}: {tg} vs {te}\n  got      {g}\n  expected {e}"


def test_the_text_rule_allows_a_rounding_flip_and_nothing_more():
    _same_text("DRMS   26.2 nmi", "DRMS 26.19 nmi")  # 26.195 either way
    _same_text("32,768 samples, 1 %", "32,768 samples, 1 %")
    _same_text("share 1.229e-06", "share 1.23e-06")
    for got, expected in [
        ("DRMS 26.2 nmi", "DRMS 26.18 nmi"),  # the Monte Carlo that moved with the CPU
        ("at 16.9 min", "at 16.97 min"),
        ("at 543.5 s", "at 542 s"),
        ("R95 45.53", "R95 45.69"),
        ("1 source", "1 sources"),
        ("a\nb", "a"),
    ]:
        with pytest.raises(AssertionError):
            _same_text(got, expected)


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
        assert math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-300), f"{path}: {a!r} vs {b!r}"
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
        _same_text(got, expected)


def test_every_example_study_and_mission_is_run_by_a_golden():
    """The example files are run through the goldens (which replaced a separate loop over
    them): a new example file must appear in a documented command."""
    commands = " ".join(gc.commands())
    for path in sorted((gc.ROOT / "examples").glob("*.toml")):
        text = path.read_text()
        if "[mission]" in text:  # a study or an aided mission (the IMU files are inputs)
            assert f"examples/{path.name}" in commands, path.name
