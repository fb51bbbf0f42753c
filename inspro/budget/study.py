"""Study files (TOML, engineering units): mission, requirement, cost models, catalog."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from .. import catalog as catalog_module
from .. import sources as registry
from .. import units
from .._cost import COST_KEYS, parse_source
from .._files import check_keys, parse_toml, parse_value, read_toml
from .specs import NOISE_SOURCES, Mission, Requirement

_TABLES = ("mission", "requirement", "sources", "catalog")
_MISSION_KEYS = ("duration", "latitude", "points", "alignment", "model", "earth")
_REQUIREMENT_KEYS = ("statistic", "bound", "rate", "grace", "profile")
_SOURCE_KEYS = (*COST_KEYS, "tie", "correlation_time")
_CATALOG_KEYS = ("file", "slots")

SOURCE_DIMENSION = {c.key: c.dimension for c in registry.CHANNEL}

#: The built-in study of ``inspro budget`` with no file (same as examples/cruise-4h.toml):
#: on the 3D model, so the requirement bounds the horizontal (radial) error; the single
#: channel (``model = "single-channel"``) bounds one axis and answers cheaper.
DEFAULT_STUDY = """
[mission]
duration = "4 h"
latitude = "45 deg"
alignment = "given"
model = "local-level"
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


def load_study(path=None) -> Study:
    """Read a study TOML file (``None``: :data:`DEFAULT_STUDY`). Schema in docs/guides/budgets.md."""
    if path is None:
        raw, where, base = parse_toml(DEFAULT_STUDY, "built-in study"), "built-in study", Path(".")
    else:
        raw, where, base = read_toml(path, "study"), str(path), Path(path).parent
    return study_from_table(raw, where, base)


def study_from_table(raw: dict, where: str, base: Path) -> Study:
    """The :class:`Study` of a study file's parsed TOML ``raw`` (``where`` names it in
    messages, relative paths are relative to ``base``): :func:`load_study` without the file,
    for studies changed in memory (:mod:`inspro.sweep`'s cases)."""
    check_keys(raw, _TABLES, where, "table")
    for section in ("mission", "requirement", "sources"):
        if section not in raw:
            raise ValueError(f"{where}: missing [{section}] table")
    m, r = raw["mission"], raw["requirement"]
    check_keys(m, _MISSION_KEYS, f"{where}: [mission]")
    check_keys(r, _REQUIREMENT_KEYS, f"{where}: [requirement]")
    for key in ("duration", "latitude"):
        if key not in m:
            raise ValueError(f"{where}: [mission] needs {key!r}")
    duration = parse_value(m, "duration", "time", "mission", "h")
    if not duration > 0:
        raise ValueError(f"{where}: mission.duration = {m['duration']!r} must be positive")
    latitude = parse_value(m, "latitude", "angle", "mission", "deg")
    if abs(latitude) > math.pi / 2 * (1 + 1e-12):
        raise ValueError(f"{where}: mission.latitude = {m['latitude']!r} is outside [-90, 90] deg")
    points = m.get("points", 241)
    if isinstance(points, bool) or not isinstance(points, int) or points < 2:
        raise ValueError(f"{where}: mission.points = {points!r} must be an integer >= 2")
    mission = Mission(
        duration=duration,
        latitude=latitude,
        points=points,
        alignment=m.get("alignment", "given"),
        model=m.get(
            "model", "local-level"
        ),  # a file's default: the 3D model, as the built-in study
        earth=_earth(m, where),
    )
    kw = {"statistic": r.get("statistic", "95%")}
    if "bound" in r:
        kw["bound"] = parse_value(r, "bound", "length", "requirement")
        if not kw["bound"] > 0:
            raise ValueError(f"{where}: requirement.bound = {r['bound']!r} must be positive")
    if "rate" in r:
        kw["rate"] = parse_value(r, "rate", "velocity", "requirement")
        if not kw["rate"] > 0:
            raise ValueError(f"{where}: requirement.rate = {r['rate']!r} must be positive")
    if "grace" in r:
        kw["grace"] = parse_value(r, "grace", "time", "requirement", "h")
        if not 0 <= kw["grace"] < duration:
            raise ValueError(
                f"{where}: requirement.grace = {r['grace']!r} must lie within the mission "
                f"({m['duration']!r})"
            )
    if "profile" in r:
        try:
            kw["profile"] = tuple(
                (units.parse(str(tt), "time", default_unit="h"), units.parse(str(bb), "length"))
                for tt, bb in r["profile"]
            )
        except (ValueError, TypeError) as err:
            raise ValueError(f"{where}: requirement.profile: {err}") from None
        beyond = [
            tt
            for (tt, _b), (t_si, _) in zip(r["profile"], kw["profile"], strict=True)
            if t_si > duration
        ]
        if beyond:
            raise ValueError(
                f"{where}: requirement.profile time {beyond[0]!r} is beyond the mission "
                f"({m['duration']!r})"
            )
    try:
        requirement = Requirement(**kw)
    except ValueError as err:
        raise ValueError(f"{where}: [requirement]: {err}") from None
    sources = {}
    for name, body in raw["sources"].items():
        here = f"sources.{name}"
        check_keys(body, _SOURCE_KEYS, f"{where}: [{here}]")
        tie = _tie(body, name, where)
        dim = _dimension(name, tie, where)
        extra: dict = {}
        if tie is not None:
            extra["tie"] = tie
        if "correlation_time" in body:
            if NOISE_SOURCES.get(name, ("", ""))[1] != "instability":
                raise ValueError(
                    f"{where}: [{here}] correlation_time applies to gyro_instability and "
                    "accel_instability only"
                )
            extra["correlation_time"] = parse_value(body, "correlation_time", "time", here, "h")
        body = {k: v for k, v in body.items() if k not in ("tie", "correlation_time")}
        sources[name] = parse_source(body, dim, here, where, extra)
    cat, slots = None, None
    if "catalog" in raw:
        c = raw["catalog"]
        check_keys(c, _CATALOG_KEYS, f"{where}: [catalog]")
        cat = catalog_module.load(base / c["file"] if "file" in c else None)
        names = c.get("slots", list(cat.slots))
        unknown = [s for s in names if s not in cat.slots]
        if unknown:
            raise ValueError(
                f"{where}: catalog.slots {unknown} not in the catalog ({', '.join(cat.slots)})"
            )
        slots = {s: cat.slots[s][0] for s in names}
    return Study(mission, requirement, sources, cat, slots)


def _tie(body: dict, name: str, where: str) -> tuple[str, ...] | None:
    if "tie" not in body:
        return None
    tie = body["tie"]
    if not (isinstance(tie, list) and len(tie) >= 2 and all(isinstance(m, str) for m in tie)):
        raise ValueError(
            f"{where}: sources.{name}.tie = {tie!r} must list two or more sources, e.g. "
            '["eps_g", "eps_gz"]'
        )
    if name in SOURCE_DIMENSION or name in NOISE_SOURCES:
        raise ValueError(
            f"{where}: [sources.{name}] ties sources: give the part its own name (e.g. "
            "[sources.gyro]), not a source's"
        )
    for m in tie:
        if m not in SOURCE_DIMENSION:
            raise ValueError(
                f"{where}: sources.{name}.tie: unknown source {m!r}; expected "
                f"{', '.join(SOURCE_DIMENSION)}"
            )
    return tuple(tie)


def _dimension(name: str, tie, where: str) -> str:
    """The dimension of a source's values: its own, a noise term's, or a tied part's (its
    sources must share one)."""
    if tie is not None:
        dims = {SOURCE_DIMENSION[m] for m in tie}
        if len(dims) > 1:
            raise ValueError(
                f"{where}: sources.{name}.tie mixes dimensions ({', '.join(sorted(dims))}): "
                "one spec needs one unit"
            )
        return dims.pop()
    if name in SOURCE_DIMENSION:
        return SOURCE_DIMENSION[name]
    if name in NOISE_SOURCES:
        return NOISE_SOURCES[name][2]
    raise ValueError(
        f"{where}: unknown source [sources.{name}]; expected one of "
        f"{', '.join(SOURCE_DIMENSION)}, a noise term ({', '.join(NOISE_SOURCES)}) or a part "
        "with tie = [...]"
    )


def _earth(m: dict, where: str):
    """mission.earth: the sphere (default) or the WGS84 ellipsoid, the latter for the 3D model."""
    from ..earth import earth_named

    name = str(m.get("earth", "sphere"))
    earth = earth_named(name, f"{where}: mission.earth")
    if earth.shape != "sphere" and m.get("model", "local-level") == "single-channel":
        raise ValueError(
            f'{where}: mission.earth = {name!r} needs model = "local-level" (the single '
            "channel keeps the lecture notes' sphere)"
        )
    return earth
