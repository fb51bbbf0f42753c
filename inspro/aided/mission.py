"""Aided mission files (TOML, engineering units, strict): the trajectory, the IMU, the aids
with their rates, noise and outages, the filter design and the requirements, read into an
:class:`AidedMission` that :func:`run_mission` analyses.

Schema (every value a string with its unit; see ``examples/*-aided.toml``):

```text
[mission]       step = "1 s", duration (default: the trajectory's), vertical = "none"|"free",
                earth = "sphere" (default) | "wgs84-ellipsoid", name
[trajectory]    latitude, longitude, altitude, heading, speed (at the start),
                legs = [{duration, speed (at the leg's end), turn, climb}, ...], repeat
                (the legs N times: strides, laps): a closed-form path
                (:class:`inspro.local_level.Legs`, exact force and rates);
                samples_per_second samples it instead (level legs only; the force then
                by differences, as before the closed form);
                or file = "drive.csv" (columns time_s, latitude_deg, longitude_deg,
                altitude_m, v_north_m_s, v_east_m_s, v_down_m_s, roll_deg, pitch_deg,
                heading_deg); or only latitude (stationary)
[imu]           file = "imu.toml" | grade = "tactical" | [imu.gyro] / [imu.accel] tables
[initial]       attitude, velocity, position (one value or three: N E D)
[[aid]]         type = gnss-position | gnss-velocity | zupt | nhc | odometer | baro |
                heading; sigma, rate, outages = [[start, end], ...], windows (or
                period + stance = [start, end] within every period), name;
                lever_arm, lever_arm_sigma (GNSS position and velocity, odometer),
                scale_factor (odometer),
                mounting_sigma (nhc: the IMU-to-vehicle misalignment),
                bias, bias_time (baro)
[filter]        imu (as [imu]; default the true one), initial (default the true one),
                measurement_sigma = {"GNSS position noise" = "3 m"}
[[requirement]] kind = "outage" (statistic at the end of, and through, every outage) |
                "aided" (while no outage, from ``from``), with bound; or "rate" (drift
                rate after ``from``: rate = "1 nmi/h", grace = "1 h"); statistic = R95 |
                DRMS | CEP50
[sources.NAME]  cost models for ``inspro budget`` (NAME in :data:`AIDED_SOURCES`)
[design]        the manoeuvre ``inspro design`` frees (:mod:`inspro.aided.manoeuvre`)
[tune]          the filter knobs ``inspro tune`` may change (:mod:`inspro.aided.tune_plan`)
```
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from .. import sensors, units
from .. import sources as registry
from .._cost import parse_source
from .._files import check_keys, parse_value, read_toml
from .._uncertainty import InitialUncertainty
from ..earth import WGS84, Earth, earth_named
from ..local_level import Legs, Motion, Trajectory
from ..scenario import Scenario
from . import measurements as meas
from .aiding import Aiding
from .design import FilterDesign
from .lincov import aided_covariance

__all__ = [
    "AIDED_SOURCES",
    "AidedMission",
    "MissionRequirement",
    "RequirementCheck",
    "check_requirements",
    "describe_aid",
    "load_mission",
]

_TABLES = (
    "mission", "trajectory", "imu", "initial", "aid", "filter", "requirement", "sources", "design",
    "tune",
)  # fmt: skip
_MISSION_KEYS = ("step", "duration", "vertical", "name", "earth")
_TRAJ_KEYS = (
    "latitude", "longitude", "altitude", "heading", "speed", "legs", "samples_per_second",
    "file", "repeat",
)  # fmt: skip
_LEG_KEYS = ("duration", "speed", "turn", "climb", "weave", "weave_period")
_AID_COMMON = ("type", "sigma", "rate", "outages", "windows", "period", "stance", "name")
_CSV_COLUMNS = (
    "time_s", "latitude_deg", "longitude_deg", "altitude_m", "v_north_m_s", "v_east_m_s",
    "v_down_m_s", "roll_deg", "pitch_deg", "heading_deg",
)  # fmt: skip
_STATISTICS = ("R95", "DRMS", "CEP50")

#: IMU fields an aided budget allocates: name -> (triad, SensorSpec field, dimension, the
#: covariance's source group). One spec per triad (all three axes). From the registry
#: (:data:`inspro.sources.IMU`).
AIDED_SOURCES = {
    s.key: (s.triad, s.field, s.dimension, s.label)
    for s in registry.IMU
    if registry.AIDED in s.models
}


@dataclasses.dataclass(frozen=True)
class MissionRequirement:
    """A requirement on the filtered INS's horizontal error.

    Attributes:
        kind: ``"outage"`` (the statistic at the end of every outage, and through it, is at
            most ``bound``), ``"aided"`` (at every time outside the outages from ``start``)
            or ``"rate"`` (free-inertial drift rate: at most ``bound`` x (t - ``start``)
            from ``start`` + ``grace`` on, e.g. 1 nmi/h after the aiding ends at ``start``).
        statistic: ``"R95"``, ``"DRMS"`` or ``"CEP50"``; bound: [m] (``"rate"``: [m/s]);
        start: [s]; grace: [s] (``"rate"`` only; default 1 h).
    """

    kind: str
    statistic: str
    bound: float
    start: float = 0.0
    grace: float = 3600.0

    def __post_init__(self):
        if self.kind not in ("outage", "aided", "rate"):
            raise ValueError(
                f"requirement kind={self.kind!r}; expected 'outage', 'aided' or 'rate'"
            )
        if self.statistic not in _STATISTICS:
            raise ValueError(
                f"requirement statistic={self.statistic!r}; expected one of {', '.join(_STATISTICS)}"
            )
        unit = "m/s" if self.kind == "rate" else "m"
        if not (math.isfinite(self.bound) and self.bound > 0):
            raise ValueError(f"requirement bound={self.bound!r} {unit} must be positive")
        if not (math.isfinite(self.grace) and self.grace >= 0):
            raise ValueError(f"requirement grace={self.grace!r} s must be >= 0")

    def describe(self) -> str:
        if self.kind == "rate":
            return (
                f"{self.statistic} <= {units.to(self.bound, 'nmi/h'):.4g} nmi/h x (t - "
                f"{self.start:g} s) from {self.start + self.grace:g} s"
            )
        where = "at the end of every outage" if self.kind == "outage" else "while aided"
        after = f" from {self.start:g} s" if self.kind == "aided" and self.start > 0 else ""
        return f"{self.statistic} <= {self.bound:g} m {where}{after}"

    def bound_at(self, t) -> np.ndarray:
        """The bound [m] at the times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        if self.kind == "rate":
            return self.bound * np.maximum(t - self.start, 0.0)
        return np.full(t.shape, self.bound)

    def mask(self, t, outages) -> np.ndarray:
        """(T,) the times of ``t`` [s] the requirement holds at."""
        t = np.asarray(t, dtype=float)
        if self.kind == "rate":
            return t >= self.start + max(self.grace, 1e-9)
        inside = np.zeros(len(t), bool)
        for o in outages:
            inside |= (t > o.start) & (t <= o.end)
        if self.kind == "outage":
            return inside
        return ~inside & (t >= self.start)


@dataclasses.dataclass(frozen=True)
class AidedMission:
    """An aided mission: everything :func:`inspro.aided.aided_covariance` takes, the
    requirements and (for budgets) the sources' cost models.

    Attributes:
        trajectory: a :class:`inspro.local_level.Legs` or ``Trajectory``, or a latitude [rad]
            (stationary); imu: the true :class:`inspro.sensors.IMUSpec`; aids: the
            measurements; filter: the :class:`FilterDesign`; initial: true initial
            uncertainty; duration, step: [s]; vertical: ``"none"`` or ``"free"``;
            requirements: :class:`MissionRequirement` s; sources: ``{name: SourceBudget}``;
            name: how outputs call it; earth: the sphere (default) or
            :data:`inspro.earth.WGS84_ELLIPSOID`.
    """

    trajectory: Motion | float
    imu: sensors.IMUSpec
    aids: tuple
    filter: FilterDesign
    initial: InitialUncertainty
    duration: float
    step: float = 1.0
    vertical: str = "none"
    requirements: tuple = ()
    sources: dict = dataclasses.field(default_factory=dict)
    name: str = "mission"
    earth: Earth = WGS84

    @property
    def scenario(self) -> Scenario:
        """The mission's :class:`inspro.Scenario` (its truth, motion and time grid)."""
        return Scenario(
            self.imu, self.trajectory, duration=self.duration, step=self.step,
            initial=self.initial, vertical=self.vertical, earth=self.earth,  # type: ignore[arg-type]
        )  # fmt: skip

    @property
    def aiding(self) -> Aiding:
        """The mission's :class:`inspro.aided.Aiding` (its aids and filter design)."""
        return Aiding(self.aids, self.filter)

    def run(self, imu: sensors.IMUSpec | None = None, *, budget: bool = True):
        """The aided covariance of the mission, with ``imu`` in place of the true IMU when
        given (a filter that assumes the true IMU, the default, is then designed for it)."""
        scenario = self.scenario if imu is None else self.scenario.replace(imu=imu)
        return aided_covariance(scenario, self.aiding, budget=budget)


def _triple(table: dict, key: str, dim: str, where: str):
    raw = table[key]
    if isinstance(raw, list):
        if len(raw) != 3:
            raise ValueError(f"{where}.{key}: a per-axis list needs three values, got {raw!r}")
        return np.array([parse_value({key: v}, key, dim, where) for v in raw])
    return parse_value(table, key, dim, where)


def _windows(raw, where: str) -> tuple:
    if not isinstance(raw, list):
        raise ValueError(f"{where}: {raw!r} must be a list of [start, end] pairs")
    out = []
    for w in raw:
        if not (isinstance(w, list) and len(w) == 2):
            raise ValueError(f"{where}: {w!r} is not a [start, end] pair")
        out.append(tuple(parse_value({"t": x}, "t", "time", where) for x in w))
    return tuple(out)


def aid_sigma_dimension(aid: meas.Measurement) -> str:
    """The dimension of an aid's sigma in a mission file (``"length"``, ``"velocity"``,
    ``"angle"``)."""
    return type(aid).sigma_dimension


#: The unit an aid's sigma is shown in, by its dimension.
_SHOWN = {"length": "m", "velocity": "m/s", "angle": "deg"}


def aid_sigma_unit(aid: meas.Measurement) -> str:
    """The unit an aid's sigma is shown in (``"m"``, ``"m/s"``, ``"deg"``)."""
    return _SHOWN[aid_sigma_dimension(aid)]


def imu_of_table(table, where: str, base: Path) -> sensors.IMUSpec:
    """The IMU spec of an ``[imu]``-like table (``file``, ``grade`` or inline ``[gyro]`` /
    ``[accel]``), files relative to ``base``."""
    return _imu(table, where, base)


def rebase_files(raw: dict, source, out) -> None:
    """Rewrite the relative file names of a parsed mission file ``source`` (its trajectory,
    IMU and filter IMU, a [tune]'s truths) for a copy written to ``out``, in place."""
    import os

    base, target = Path(source).resolve().parent, Path(out).resolve().parent
    if base == target:
        return
    tables = [raw.get("trajectory", {}), raw.get("imu", {}), raw.get("filter", {}).get("imu", {})]
    tables += list(raw.get("tune", {}).get("truths", []))
    for table in tables:
        name = table.get("file") if isinstance(table, dict) else None
        if isinstance(name, str) and (base / name).exists():
            table["file"] = os.path.relpath(base / name, target)


def _imu(table, where: str, base: Path) -> sensors.IMUSpec:
    if not isinstance(table, dict):
        raise ValueError(f"{where} must be a table, got {table!r}")
    given = [k for k in ("file", "grade") if k in table]
    inline = [k for k in ("gyro", "accel") if k in table]
    if len(given) + bool(inline) != 1:
        raise ValueError(f"{where}: give one of file, grade or [gyro] / [accel] tables")
    check_keys(table, ("file", "grade", "gyro", "accel"), where)
    if inline:  # its messages name the place already
        return sensors.imu_from_table(table, where)
    try:
        if "file" in table:
            return sensors.load_imu(base / str(table["file"]))
        return sensors.from_grade(str(table["grade"]))
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None


def _initial(table, where: str) -> InitialUncertainty:
    check_keys(table, ("attitude", "velocity", "position"), where)
    dims = {"attitude": "angle", "velocity": "velocity", "position": "length"}
    try:
        return InitialUncertainty(**{k: _triple(table, k, dims[k], where) for k in table})
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None


def _trajectory(table, where: str, base: Path, earth: Earth = WGS84):
    check_keys(table, _TRAJ_KEYS, where)
    if "file" in table:
        return _trajectory_csv(base / str(table["file"]), where)
    if "latitude" not in table:
        raise ValueError(f"{where}: needs 'latitude' (or a 'file' of samples)")
    lat = parse_value(table, "latitude", "angle", where)
    if abs(lat) >= math.pi / 2:
        raise ValueError(f"{where}.latitude = {table['latitude']!r} must lie inside (-90, 90) deg")
    if "legs" not in table:
        return lat
    legs = []
    repeat = table.get("repeat", 1)
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise ValueError(f"{where}.repeat = {repeat!r} must be an integer >= 1")
    if not (isinstance(table["legs"], list) and all(isinstance(g, dict) for g in table["legs"])):
        raise ValueError(
            f"{where}.legs = {table['legs']!r} must be a list of tables, e.g. legs = "
            '[{duration = "10 s", speed = "5 m/s"}, {duration = "5 s", turn = "90 deg"}]'
        )
    if len(table["legs"]) * repeat > _MAX_LEGS:
        raise ValueError(
            f"{where}: {len(table['legs'])} legs x repeat = {repeat!r} makes "
            f"{len(table['legs']) * repeat:,} legs (at most {_MAX_LEGS:,}): repeat fewer times"
        )
    for k, leg in enumerate(table["legs"] * repeat):
        here = f"{where}.legs[{k}]"
        check_keys(leg, _LEG_KEYS, here)
        if "duration" not in leg:
            raise ValueError(f"{here}: needs 'duration'")
        if ("weave" in leg) != ("weave_period" in leg):
            raise ValueError(f"{here}: a weave needs both 'weave' (amplitude) and 'weave_period'")
        duration = parse_value(leg, "duration", "time", here)
        legs.append(
            (
                duration,
                parse_value(leg, "speed", "velocity", here) if "speed" in leg else None,
                parse_value(leg, "turn", "angle", here) if "turn" in leg else 0.0,
                parse_value(leg, "climb", "length", here) if "climb" in leg else 0.0,
                parse_value(leg, "weave", "angle", here) if "weave" in leg else 0.0,
                parse_value(leg, "weave_period", "time", here) if "weave" in leg else duration,
            )
        )
    opt: dict = {
        "speed": parse_value(table, "speed", "velocity", where) if "speed" in table else 0.0,
        "heading": parse_value(table, "heading", "angle", where) if "heading" in table else 0.0,
        "altitude": parse_value(table, "altitude", "length", where) if "altitude" in table else 0.0,
        "longitude": parse_value(table, "longitude", "angle", where)
        if "longitude" in table
        else 0.0,
    }
    try:
        if "samples_per_second" not in table:
            return Legs.build(lat, legs, **opt)
        if any(leg[3] or leg[4] for leg in legs):
            raise ValueError(
                "samples_per_second samples level legs without weaves only: drop it for "
                "climbs and weaves"
            )
        rate = table["samples_per_second"]  # checked by the profile
        level = [leg[:3] for leg in legs]
        return Trajectory.profile(lat, level, earth=earth, samples_per_second=rate, **opt)
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None


def _trajectory_csv(path: Path, where: str) -> Trajectory:
    if path.is_dir():
        raise ValueError(f"{where}.file: {str(path)!r} is a directory, not a CSV file")
    if not path.is_file():
        raise ValueError(f"{where}.file: {str(path)!r} does not exist")
    try:
        data = np.genfromtxt(path, delimiter=",", names=True)
    except ValueError as err:
        raise ValueError(f"{where}.file: {str(path)!r}: {err}") from None
    missing = [c for c in _CSV_COLUMNS if c not in (data.dtype.names or ())]
    if missing:
        raise ValueError(f"{where}.file: {str(path)!r} lacks the columns {', '.join(missing)}")
    if data.size < 2:
        raise ValueError(f"{where}.file: {str(path)!r} has {data.size} samples; needs two or more")
    d = units.DEG
    try:
        return Trajectory(
            data["time_s"], data["latitude_deg"] * d, data["longitude_deg"] * d,
            data["altitude_m"],
            np.stack([data["v_north_m_s"], data["v_east_m_s"], data["v_down_m_s"]], -1),
            np.stack([data["roll_deg"], data["pitch_deg"], data["heading_deg"]], -1) * d,
        )  # fmt: skip
    except ValueError as err:
        raise ValueError(f"{where}.file: {str(path)!r}: {err}") from None


def _aid(table, where: str, horizon: float):
    if "type" not in table:
        raise ValueError(f"{where}: needs 'type' ({', '.join(meas.file_types())})")
    kind, types = table["type"], meas.file_types()  # each measurement model's file_type
    if kind not in types:
        raise ValueError(f"{where}.type = {kind!r}; expected one of {', '.join(types)}")
    cls = types[kind]
    sigma_dim, dims = cls.sigma_dimension, dict(cls.file_fields)
    check_keys(table, _AID_COMMON + tuple(dims), where)
    kw: dict = {}
    if "sigma" in table:
        kw["sigma"] = parse_value(table, "sigma", sigma_dim, where)
    if "rate" in table:
        kw["rate"] = parse_value(table, "rate", "frequency", where)
        if kw["rate"] > 0 and 1.0 / kw["rate"] > horizon * (1 + 1e-9):
            raise ValueError(
                f"{where}.rate = {table['rate']!r} measures first at {1.0 / kw['rate']:g} s, "
                f"after the mission's end ({horizon:g} s): it would never measure"
            )
    for key in ("outages", "windows"):
        if key in table:
            kw[key] = _windows(table[key], f"{where}.{key}")
            late = [w for w in kw[key] if w[1] > horizon * (1 + 1e-9)]
            if late:
                raise ValueError(
                    f"{where}.{key}: ({late[0][0]:g}, {late[0][1]:g}) s goes past the mission's "
                    f"end ({horizon:g} s); end it there or lengthen the mission"
                )
    if ("period" in table) != ("stance" in table):
        raise ValueError(f"{where}: 'period' and 'stance' go together (a window in every period)")
    if "period" in table:
        if "windows" in table:
            raise ValueError(f"{where}: give 'windows' or 'period' and 'stance', not both")
        kw["windows"] = _periodic(table, where, horizon)
    if "name" in table:
        kw["name"] = str(table["name"])
    for key, dim in dims.items():
        if key in table:
            v = _triple(table, key, dim, where)
            kw[key] = tuple(v) if key == "lever_arm" and np.ndim(v) else v
    try:
        return cls(**kw)
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None


#: The most windows a periodic aid may have (a stride a second for 27 h), the most legs a
#: trajectory may have (after its repeat).
_MAX_WINDOWS = _MAX_LEGS = 100_000


def _periodic(table, where: str, horizon: float) -> tuple:
    """Windows repeating every ``period``: ``stance = [start, end]`` within each (a foot's
    stance phase in every stride), up to ``horizon`` [s] (the mission's end)."""
    period = parse_value(table, "period", "time", where)
    ((a, b),) = _windows([table["stance"]], f"{where}.stance")
    if not (period > 0 and b <= period):
        raise ValueError(f"{where}: stance {table['stance']!r} must lie within the period")
    count = horizon / period + 1
    if count > _MAX_WINDOWS:
        raise ValueError(
            f"{where}: period {period:g} s over the mission's {horizon:g} s makes {count:.3g} "
            f"windows (at most {_MAX_WINDOWS:,}): lengthen the period"
        )
    return tuple((k * period + a, k * period + b) for k in range(int(count)))


def _requirement(table, where: str) -> MissionRequirement:
    check_keys(table, ("kind", "statistic", "bound", "rate", "from", "grace"), where)
    if "kind" not in table:
        raise ValueError(f"{where}: needs 'kind' (outage, aided or rate)")
    rate = table["kind"] == "rate"
    key, dim = ("rate", "velocity") if rate else ("bound", "length")
    if key not in table or ("bound" if rate else "rate") in table:
        raise ValueError(f"{where}: a {table['kind']!r} requirement needs {key!r} (only)")
    if "grace" in table and not rate:
        raise ValueError(f"{where}: 'grace' applies to a 'rate' requirement only")
    start = parse_value(table, "from", "time", where) if "from" in table else 0.0
    grace = parse_value(table, "grace", "time", where) if "grace" in table else 3600.0
    try:
        return MissionRequirement(
            str(table["kind"]), str(table.get("statistic", "R95")), parse_value(table, key, dim, where),
            start, grace,
        )  # fmt: skip
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None


def load_mission(path) -> AidedMission:
    """Read an aided mission file (schema in the module docstring and docs/guides/aided.md)."""
    return mission_from_table(read_toml(path, "mission"), str(path), Path(path).parent)


def mission_from_table(raw: dict, where: str, base: Path) -> AidedMission:
    """The :class:`AidedMission` of a mission file's parsed TOML ``raw`` (``where`` names it in
    messages; relative paths in it are relative to ``base``): :func:`load_mission` without the
    file, for missions changed in memory (:mod:`inspro.sweep`'s cases)."""
    path = Path(where)
    check_keys(raw, _TABLES, where, "table")
    for section in ("trajectory", "imu", "aid"):
        if section not in raw:
            raise ValueError(f"{where}: missing [{section}] table")
    m = raw.get("mission", {})
    check_keys(m, _MISSION_KEYS, f"{where}: [mission]")
    earth = earth_named(str(m.get("earth", "sphere")), f"{where}: mission.earth")
    traj = _trajectory(raw["trajectory"], f"{where}: trajectory", base, earth)
    step = parse_value(m, "step", "time", f"{where}: mission") if "step" in m else 1.0
    if isinstance(traj, Motion):
        duration = traj.span
    elif "duration" not in m:
        raise ValueError(f"{where}: [mission] needs 'duration' for a stationary vehicle")
    if "duration" in m:
        duration = parse_value(m, "duration", "time", f"{where}: mission")
    if not (step > 0 and duration >= step):
        raise ValueError(f"{where}: mission step {step:g} s and duration {duration:g} s conflict")
    duration = step * math.floor(duration / step + 1e-9)  # a whole number of steps
    vertical = str(m.get("vertical", "none"))
    if vertical not in ("none", "free"):
        raise ValueError(f"{where}: mission.vertical = {vertical!r}; expected 'none' or 'free'")
    imu = _imu(raw["imu"], f"{where}: [imu]", base)
    initial = _initial(raw.get("initial", {}), f"{where}: [initial]")
    aids_raw = raw["aid"] if isinstance(raw["aid"], list) else [raw["aid"]]
    aids = tuple(_aid(a, f"{where}: aid[{k}]", duration) for k, a in enumerate(aids_raw))
    f = raw.get("filter", {})
    check_keys(f, ("imu", "initial", "measurement_sigma"), f"{where}: [filter]")
    sig = {}
    if not isinstance(f.get("measurement_sigma", {}), dict):
        raise ValueError(
            f"{where}: filter.measurement_sigma = {f['measurement_sigma']!r} must be a table "
            'of aid names, e.g. measurement_sigma = { "GNSS position noise" = "3 m" }'
        )
    for name, value in f.get("measurement_sigma", {}).items():
        kinds = {a.name: type(a).sigma_dimension for a in aids}
        if name not in kinds:
            raise ValueError(
                f"{where}: filter.measurement_sigma: no aid is named {name!r} ({', '.join(kinds)})"
            )
        sig[name] = parse_value(
            {name: value}, name, kinds[name], f"{where}: filter.measurement_sigma"
        )
    f_imu = _imu(f["imu"], f"{where}: [filter.imu]", base) if "imu" in f else None
    f_init = _initial(f["initial"], f"{where}: [filter.initial]") if "initial" in f else None
    try:
        design = FilterDesign(imu=f_imu, initial=f_init, measurement_sigma=sig or None)
    except ValueError as err:
        raise ValueError(f"{where}: [filter]: {err}") from None
    reqs = tuple(
        _requirement(r, f"{where}: requirement[{k}]")
        for k, r in enumerate(raw.get("requirement", []))
    )
    sources = {}
    for name, body in raw.get("sources", {}).items():
        if name not in AIDED_SOURCES:
            raise ValueError(
                f"{where}: unknown source [sources.{name}]; expected one of "
                f"{', '.join(AIDED_SOURCES)}"
            )
        sources[name] = parse_source(body, AIDED_SOURCES[name][2], f"sources.{name}", where)
    return AidedMission(
        traj, imu, aids, design, initial, float(duration), float(step), vertical, reqs, sources,
        str(m.get("name", Path(path).stem)), earth,
    )  # fmt: skip


@dataclasses.dataclass(frozen=True)
class RequirementCheck:
    """How a run meets one requirement: ``worst`` value of the statistic [m] where it
    applies, at time ``at`` [s], ``met`` (to a relative 1e-9), and ``applies`` (False when no
    time of the run is one it holds at, e.g. an outage requirement without outages)."""

    requirement: MissionRequirement
    worst: float
    at: float
    met: bool
    applies: bool = True


def check_requirements(mission: AidedMission, run) -> tuple[RequirementCheck, ...]:
    """Each requirement of ``mission`` on an :class:`~inspro.aided.AidedCovariance` of it:
    where the statistic comes closest to (or beyond) its bound."""
    out = []
    for req in mission.requirements:
        y = np.asarray(getattr(run, req.statistic.lower()))
        mask = req.mask(run.t, run.outages)
        if not np.any(mask):
            out.append(RequirementCheck(req, math.nan, math.nan, True, applies=False))
            continue
        idx = np.flatnonzero(mask)
        ratio = y[idx] / req.bound_at(run.t[idx])
        k = int(idx[np.argmax(ratio)])
        out.append(
            RequirementCheck(req, float(y[k]), float(run.t[k]), float(np.max(ratio)) <= 1 + 1e-9)
        )
    return tuple(out)


def describe_aid(aid) -> str:
    """One line per aid in engineering units: ``GNSS position noise: 2 m at 1 Hz, outages
    600-660 s``."""
    sig = np.atleast_1d(np.asarray(aid.sigma, dtype=float))
    unit = aid_sigma_unit(aid)
    scale = units.DEG if unit == "deg" else 1.0
    text = "/".join(f"{v / scale:.3g}" for v in sig) + f" {unit} at {aid.rate:g} Hz"
    if aid.outages:
        text += ", outages " + ", ".join(f"{a:g}-{b:g} s" for a, b in aid.outages)
    if aid.windows is not None:
        text += ", available " + ", ".join(f"{a:g}-{b:g} s" for a, b in aid.windows)
    return f"{aid.name}: {text}"
