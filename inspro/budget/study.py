"""Study files (TOML, engineering units): mission, requirement, cost models, catalog."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

from .. import catalog as catalog_module
from .. import units
from .specs import Mission, Requirement, SourceBudget

SOURCE_DIMENSION = {
    "psi0": "angle",
    "eps_a": "acceleration",
    "eps_g": "angular rate",
    "eps_gz": "angular rate",
    "v0": "velocity",
    "psi_z0": "angle",
}

#: The built-in study of ``inspro budget`` with no file (same as examples/cruise-4h.toml).
DEFAULT_STUDY = """
[mission]
duration = "4 h"
latitude = "45 deg"
alignment = "given"
points = 241

[requirement]
rate = "1 nmi/h"
grace = "1 h"
statistic = "95%"

[sources.eps_g]
reference = "0.01 deg/h"
cost = 30000
exponent = 1.0
lower = "0.0005 deg/h"
upper = "100 deg/h"

[sources.eps_gz]
reference = "0.01 deg/h"
cost = 20000
exponent = 1.0
lower = "0.0005 deg/h"
upper = "100 deg/h"

[sources.eps_a]
reference = "50 ug"
cost = 10000
exponent = 1.0
lower = "1 ug"
upper = "10000 ug"

[sources.psi0]
fixed = "5 arcsec"

[sources.psi_z0]
fixed = "0.5 arcmin"

[catalog]
slots = ["gyro", "accelerometer"]
"""


@dataclasses.dataclass(frozen=True)
class Study:
    """A budget study read from TOML: mission, requirement, sources, optional catalog."""

    mission: Mission
    requirement: Requirement
    sources: dict
    catalog: object | None = None
    slots: dict | None = None


def _parse(table: dict, key: str, dimension: str, where: str, default_unit: str | None = None):
    try:
        return units.parse(str(table[key]), dimension, default_unit=default_unit)
    except ValueError as err:
        raise ValueError(f"{where}.{key}: {err}") from None


def load_study(path=None) -> Study:
    """Read a study TOML file (``None``: :data:`DEFAULT_STUDY`). Schema in the README."""
    if path is None:
        text, where, base = DEFAULT_STUDY, "built-in study", Path(".")
    else:
        p = Path(path)
        if not p.is_file():
            raise ValueError(f"study file {str(path)!r} does not exist")
        text, where, base = p.read_text(), str(path), p.parent
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{where}: not valid TOML: {err}") from None
    for section in ("mission", "requirement", "sources"):
        if section not in raw:
            raise ValueError(f"{where}: missing [{section}] table")
    m, r = raw["mission"], raw["requirement"]
    for key in ("duration", "latitude"):
        if key not in m:
            raise ValueError(f"{where}: [mission] needs {key!r}")
    mission = Mission(
        duration=_parse(m, "duration", "time", "mission", "h"),
        latitude=_parse(m, "latitude", "angle", "mission", "deg"),
        points=int(m.get("points", 241)),
        alignment=m.get("alignment", "given"),
        model=m.get("model", "single-channel"),
    )
    kw = {"statistic": r.get("statistic", "95%")}
    if "bound" in r:
        kw["bound"] = _parse(r, "bound", "length", "requirement")
    if "rate" in r:
        kw["rate"] = _parse(r, "rate", "velocity", "requirement")
    if "grace" in r:
        kw["grace"] = _parse(r, "grace", "time", "requirement", "h")
    if "profile" in r:
        try:
            kw["profile"] = tuple(
                (units.parse(str(tt), "time", default_unit="h"), units.parse(str(bb), "length"))
                for tt, bb in r["profile"]
            )
        except (ValueError, TypeError) as err:
            raise ValueError(f"requirement.profile: {err}") from None
    requirement = Requirement(**kw)
    sources = {}
    for name, body in raw["sources"].items():
        if name not in SOURCE_DIMENSION:
            raise ValueError(
                f"{where}: unknown source [sources.{name}]; expected one of "
                f"{', '.join(SOURCE_DIMENSION)}"
            )
        dim, here = SOURCE_DIMENSION[name], f"sources.{name}"
        if "fixed" in body:
            sources[name] = SourceBudget(fixed=_parse(body, "fixed", dim, here))
            continue
        for key in ("reference", "cost"):
            if key not in body:
                raise ValueError(f"{where}: [{here}] needs {key!r} (or 'fixed')")
        sources[name] = SourceBudget(
            reference=_parse(body, "reference", dim, here),
            cost=float(body["cost"]),
            exponent=float(body.get("exponent", 1.0)),
            lower=_parse(body, "lower", dim, here) if "lower" in body else None,
            upper=_parse(body, "upper", dim, here) if "upper" in body else None,
        )
    cat, slots = None, None
    if "catalog" in raw:
        c = raw["catalog"]
        cat = catalog_module.load(base / c["file"] if "file" in c else None)
        names = c.get("slots", list(cat.slots))
        unknown = [s for s in names if s not in cat.slots]
        if unknown:
            raise ValueError(
                f"{where}: catalog.slots {unknown} not in the catalog ({', '.join(cat.slots)})"
            )
        slots = {s: cat.slots[s][0] for s in names}
    return Study(mission, requirement, sources, cat, slots)
