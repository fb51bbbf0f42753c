"""Reading the files users write (study, IMU, catalog TOML): one place for the checks.

A path that is a directory, missing or unreadable, a file that is not TOML, and a key or
table that is not in the schema are each a ``ValueError`` naming the file and the key, with
the nearest valid name where there is one (``statistc`` -> did you mean ``statistic``?).
"""

from __future__ import annotations

import difflib
import tomllib
from collections.abc import Iterable
from pathlib import Path


def read_toml(path, what: str) -> dict:
    """The parsed TOML of ``path``; ``what`` names the kind of file in messages."""
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{what} file {str(path)!r} is a directory, not a file")
    if not p.exists():
        raise ValueError(f"{what} file {str(path)!r} does not exist")
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{what} file {str(path)!r} cannot be read: {err}") from None
    return parse_toml(text, str(path))


def parse_toml(text: str, where: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{where}: not valid TOML: {err}") from None


def check_keys(table, allowed: Iterable[str], where: str, kind: str = "key") -> None:
    """Every key of ``table`` must be in ``allowed``; the message names the nearest one."""
    if not isinstance(table, dict):
        raise ValueError(f"{where} must be a table, got {table!r}")
    allowed = list(allowed)
    for key in table:
        if key not in allowed:
            near = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise ValueError(
                f"{where}: unknown {kind} {key!r}{hint} (expected one of {', '.join(allowed)})"
            )


def parse_value(table: dict, key: str, dimension: str, where: str, default_unit: str | None = None):
    """``table[key]`` (a string with its unit) in SI, of ``dimension``; a ``ValueError``
    names the place as ``where.key``."""
    from . import units

    try:
        return units.parse(str(table[key]), dimension, default_unit=default_unit)
    except ValueError as err:
        raise ValueError(f"{where}.{key}: {err}") from None
