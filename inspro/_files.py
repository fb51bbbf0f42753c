"""Reading the files users write (study, IMU, catalog TOML): one place for the checks.

A path that is a directory, missing or unreadable, a file that is not TOML, and a key or
table that is not in the schema are each a ``ValueError`` naming the file and the key, with
the nearest valid name where there is one (``statistc`` -> did you mean ``statistic``?).
"""

from __future__ import annotations

import difflib
import math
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


def dump_toml(data: dict) -> str:
    """TOML text of ``data`` (what :func:`parse_toml` reads back equal): strings, booleans,
    integers, floats (``repr``: every bit), arrays, inline tables inside arrays, tables and
    arrays of tables, as the mission files use them."""
    lines: list[str] = []
    _dump_table(data, (), lines)
    return "\n".join(lines).lstrip("\n") + "\n"


def _dump_table(table: dict, path: tuple, lines: list) -> None:
    """``table``'s own values under its header, then its sub-tables; top-level lists of
    tables as arrays of tables (``[[aid]]``), deeper ones inline."""
    name = ".".join(_key(p) for p in path)
    nested = {k: v for k, v in table.items() if isinstance(v, dict)}
    arrays = {k: v for k, v in table.items() if not path and _is_table_array(v)}
    plain = {k: v for k, v in table.items() if k not in nested and k not in arrays}
    if path and (plain or not table):
        lines += ["", f"[{name}]"]
    for k, v in plain.items():
        if _is_table_array(v):  # one inline table a line
            lines += [f"{_key(k)} = [", *(f"  {_value(x)}," for x in v), "]"]
        else:
            lines.append(f"{_key(k)} = {_value(v)}")
    for k, v in nested.items():
        _dump_table(v, (*path, k), lines)
    for k, items in arrays.items():
        for item in items:
            lines += ["", f"[[{_key(k)}]]"]
            lines += [f"{_key(ik)} = {_value(iv)}" for ik, iv in item.items()]


def _is_table_array(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _key(k: str) -> str:
    bare = k.replace("_", "").replace("-", "").isalnum() and k.isascii()
    return k if bare else _string(k)


def _string(s: str) -> str:
    out = s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\t", "\\t")
    return f'"{out}"'


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise ValueError(f"cannot write {v!r} ({type(v).__name__}) as TOML")
