"""Static IMU logs from CSV or NumPy files, ROS bags and PX4 ULogs, in SI rates, with their
units checked.

A log is a table of samples, one column per axis, optionally a time column. Each data
column needs a unit, from the header (``gx [deg/s]`` or ``gx (deg/s)``) or from ``units``;
the unit's dimension says what the column holds: an angular rate (``deg/s``, ``rad/s``,
``deg/h``) or an acceleration (``m/s^2``, ``g``, ``mg``) is a rate sample; an angle
(``rad``, ``deg``) or a velocity (``m/s``) is an increment over the sample interval
(delta-angle, delta-velocity) and is divided by it. A time column (``t``, ``time``, in s or
a unit given the same way) sets the sample rate when none is given and marks missing samples
as gaps (NaN), which the Allan deviation skips.

ROS 1 bags (``.bag``) and ROS 2 bags (a bag directory with its ``metadata.yaml``, or its
``.db3`` / ``.mcap`` file) are read through the ``rosbags`` package (no ROS install): the
``sensor_msgs/Imu`` topic (``topic=`` when there are several), time from each message's
header stamp (the bag's receive time where the driver leaves it zero), axes gx, gy, gz
(angular_velocity, rad/s) and ax, ay, az (linear_acceleration, m/s^2). PX4 ULogs (``.ulg``)
through ``pyulog``: the ``sensor_combined`` topic (gyro_rad, accelerometer_m_s2, timestamp
in us), or the ``sensor_gyro`` and ``sensor_accel`` topics (x, y, z; time from
``timestamp_sample`` where the log has it) together where they are sampled together, else
the one named by ``topic``. Both are the ``logs`` extra: ``pip install 'inspro[logs]'``.
"""

from __future__ import annotations

import dataclasses
import io
import math
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..units import dimension_of, parse

__all__ = ["Log", "parse_rate", "parse_units", "read_log"]

_TIME_NAMES = ("t", "time", "timestamp")
_SKIP = ("-", "_")
_HEAD = re.compile(r"^\s*([^\[\(]+?)\s*(?:[\[\(]\s*(.*?)\s*[\]\)])?\s*$")
_KIND = {
    "angular rate": ("gyro", False),
    "angle": ("gyro", True),
    "acceleration": ("accel", False),
    "velocity": ("accel", True),
}


@dataclasses.dataclass(frozen=True)
class Log:
    """A static log in SI rates.

    Attributes:
        data: rate samples (samples, axes) [rad/s | m/s^2], NaN at gaps.
        axes: axis names.
        rate_hz: sample rate [Hz].
        units: the unit each axis was given in.
        increments: whether each axis was an increment (divided by the interval).
        path: the file read.
    """

    data: np.ndarray
    axes: tuple[str, ...]
    rate_hz: float
    units: tuple[str, ...]
    increments: tuple[bool, ...]
    path: str

    @property
    def duration(self) -> float:
        """Length of the log [s]."""
        return self.data.shape[0] / self.rate_hz

    def kind(self, axis: str) -> str:
        """``"gyro"`` or ``"accel"``: what the unit of ``axis`` says it measures."""
        return _KIND[dimension_of(self.units[self.axes.index(axis)])][0]


def parse_rate(text: str) -> float:
    """A sample rate [Hz] from ``"100Hz"``, ``"100 Hz"``, ``"0.01 s"`` (an interval) or a bare
    number of Hz."""
    t = str(text).strip()
    try:
        return _positive(float(t), text)
    except ValueError:
        pass
    spaced = re.sub(r"^([0-9.eE+-]+)([A-Za-z])", r"\1 \2", t)
    try:
        return _positive(parse(spaced, "frequency"), text)
    except ValueError:
        pass
    try:
        return 1.0 / _positive(parse(spaced, "time"), text)
    except ValueError:
        raise ValueError(
            f"rate={text!r}; expected a sample rate like '100Hz' or an interval like '0.01 s'"
        ) from None


def _positive(v: float, text) -> float:
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"rate={text!r} must be > 0")
    return v


def parse_units(text: str | None, columns: list[str]) -> dict[str, str]:
    """``"deg/s,deg/s,deg/s,g,g,g"`` (one per data column) or ``"gyro=deg/s,accel=g"`` /
    ``"gx=deg/s,..."`` into ``{column: unit}`` (``gyro`` / ``accel`` cover gx..gz / ax..az;
    ``t=ns`` gives the time column's unit)."""
    if not text:
        return {}
    items = [s.strip() for s in text.split(",") if s.strip()]
    named = [s for s in items if "=" in s]
    if named and len(named) != len(items):
        raise ValueError(f"units={text!r}: give all as name=unit or none (positional)")
    data_cols = [c for c in columns if c not in _SKIP and c.lower() not in _TIME_NAMES]
    if not named:
        if len(items) != len(data_cols):
            raise ValueError(
                f"units={text!r} gives {len(items)} units for {len(data_cols)} data columns "
                f"({', '.join(data_cols)})"
            )
        return dict(zip(data_cols, items, strict=True))
    out = {}
    named_cols = [c for c in columns if c not in _SKIP]  # a time column's unit too (t=ns)
    for item in named:
        key, unit = (s.strip() for s in item.split("=", 1))
        targets = [
            c for c in named_cols
            if c == key or (key in ("gyro", "accel") and c in data_cols and c[:1] == key[0])
        ]  # fmt: skip
        if not targets:
            raise ValueError(f"units={text!r}: {key!r} names no column of {', '.join(named_cols)}")
        for c in targets:
            out[c] = unit
    return out


def _read_table(path: Path) -> tuple[np.ndarray, list[str] | None]:
    if path.suffix == ".npy":
        try:
            arr = np.load(path, mmap_mode="r", allow_pickle=False)
        except (OSError, ValueError, EOFError) as err:  # truncated, or not an array at all
            raise ValueError(f"{path}: cannot read it as a .npy array ({err})") from None
        if arr.ndim == 1:
            arr = arr[:, None]
        if arr.ndim != 2:
            raise ValueError(f"{path}: array of shape {arr.shape}; expected (samples, columns)")
        if arr.dtype.kind not in "iuf":  # complex would lose its imaginary part, bool be 0/1
            raise ValueError(
                f"{path}: array of dtype {arr.dtype}; expected real numbers (float or integer)"
            )
        return np.asarray(arr, dtype=np.float64), None
    try:  # read once; a byte-order mark is not part of a name
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as err:  # a Latin-1 export
        raise ValueError(
            f"{path}: not UTF-8 text (byte {err.start}: {err.reason}); save it as UTF-8"
        ) from None
    first = text.split("\n", 1)[0]
    delim = "," if "," in first else None
    header = None
    if delim:
        cells = [c.strip() for c in first.split(delim)]
    else:  # whitespace-separated: a name keeps its bracketed unit ('gx [deg/s]')
        cells = re.findall(r"[^\s\[\(]+(?:\s*[\[\(][^\]\)]*[\]\)])?", first)
    try:
        [float(c) for c in cells]
    except ValueError:
        header = cells
    try:
        with warnings.catch_warnings():  # an empty table is said below, not warned
            warnings.simplefilter("ignore", UserWarning)
            arr = np.loadtxt(
                io.StringIO(text), delimiter=delim, skiprows=1 if header else 0, ndmin=2
            )
    except ValueError:
        arr = _with_text_columns(text, delim, bool(header), path)
    if arr.size == 0:
        raise ValueError(f"{path}: no samples (the file is empty or only a header)")
    return arr, header


def _with_text_columns(text: str, delim, header: bool, path) -> np.ndarray:
    """The table of a CSV some of whose columns are text (a ROS ``frame_id``): their cells
    NaN, to be skipped (a column read as data with text in it is refused by name)."""
    rows = [line for line in text.splitlines()[1 if header else 0 :] if line.strip()]
    cells = [line.split(delim) if delim else line.split() for line in rows]
    width = len(cells[0]) if cells else 0
    out = np.full((len(cells), width), np.nan)
    for i, row in enumerate(cells):
        if len(row) != width:
            raise ValueError(f"{path}: row {i + 1} has {len(row)} cells, the first {width}")
        for j, c in enumerate(row):
            try:
                out[i, j] = float(c)
            except ValueError:
                out[i, j] = np.inf  # text: a marker no number gives (inf is refused as data)
    return out


def _mean_interval(t: np.ndarray, median: float) -> float:
    """The sample interval from the whole span over its count of intervals (gaps counted as
    missing samples): a stamp's round-off (256 ns on an epoch in ns) averages out, where the
    median interval keeps it."""
    k = round(float(t[-1] - t[0]) / median)
    return float(t[-1] - t[0]) / k if k > 0 else median


_IMU_AXES = ["t", "gx", "gy", "gz", "ax", "ay", "az"]
_IMU_UNITS = {
    "t": "s",
    **dict.fromkeys(_IMU_AXES[1:4], "rad/s"),
    **dict.fromkeys(_IMU_AXES[4:], "m/s^2"),
}


def _is_bag(p: Path) -> bool:
    return p.suffix in (".bag", ".db3", ".mcap") or (p.is_dir() and (p / "metadata.yaml").is_file())


def _read_bag(p: Path, topic: str | None) -> np.ndarray:
    """(n, 7) t [s], angular velocity [rad/s], linear acceleration [m/s^2] of a bag's Imu topic."""
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise ValueError(
            f"{p}: reading ROS bags needs the rosbags package: pip install 'inspro[logs]'"
        ) from None
    bag = p.parent if p.suffix in (".db3", ".mcap") else p
    try:
        with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            imus = sorted({c.topic for c in reader.connections if c.msgtype.endswith("/Imu")})
            topics = sorted({c.topic for c in reader.connections})
            if not imus:
                raise ValueError(
                    f"{p}: no sensor_msgs/Imu topic (topics: {', '.join(topics) or 'none'})"
                )
            if topic is None and len(imus) > 1:
                raise ValueError(
                    f"{p}: several Imu topics ({', '.join(imus)}); choose one with topic"
                )
            chosen = topic or imus[0]
            if chosen not in imus:
                raise ValueError(f"{p}: topic {chosen!r} is not an Imu topic ({', '.join(imus)})")
            rows, stamps = [], []
            for conn, received, raw in reader.messages(
                connections=[c for c in reader.connections if c.topic == chosen]
            ):
                msg: Any = reader.deserialize(raw, conn.msgtype)
                st = msg.header.stamp
                ns = st.sec * 1_000_000_000 + (st.nanosec if hasattr(st, "nanosec") else st.nsec)
                w, a = msg.angular_velocity, msg.linear_acceleration
                stamps.append(ns or received)  # integer ns: an epoch in float64 is 256 ns
                rows.append((0.0, w.x, w.y, w.z, a.x, a.y, a.z))
    except ValueError:
        raise
    except Exception as err:  # the reader's own errors: a file that is not a bag
        raise ValueError(f"{p}: not a readable ROS bag ({type(err).__name__}: {err})") from None
    table = np.array(rows, dtype=float).reshape(-1, 7)
    if stamps:
        table[:, 0] = (np.array(stamps, dtype=np.int64) - stamps[0]) * 1e-9
    return table


#: A ULog's IMU topics: the fields each holds, and the axes they are.
_ULOG_TOPICS = {
    "sensor_combined": (
        [f"gyro_rad[{k}]" for k in range(3)] + [f"accelerometer_m_s2[{k}]" for k in range(3)],
        _IMU_AXES[1:],
    ),
    "sensor_gyro": (["x", "y", "z"], _IMU_AXES[1:4]),
    "sensor_accel": (["x", "y", "z"], _IMU_AXES[4:]),
}


def _read_ulog(p: Path, topic: str | None) -> tuple[np.ndarray, list[str]]:
    """(n, 1 + axes) time [s] and rates from a PX4 ULog, and the column names: the topic
    named (``sensor_combined``, ``sensor_gyro``, ``sensor_accel``; ``NAME:K`` for the K-th
    instance of several IMUs), or by default ``sensor_combined``, else ``sensor_gyro`` and
    ``sensor_accel`` together where they are sampled together (else one must be named)."""
    try:
        from pyulog import ULog
    except ImportError:
        raise ValueError(
            f"{p}: reading ULogs needs the pyulog package: pip install 'inspro[logs]'"
        ) from None
    name, _, instance = (topic or "").partition(":")
    if topic is not None and (name not in _ULOG_TOPICS or not (instance or "0").isdigit()):
        raise ValueError(
            f"{p}: topic {topic!r} is not a ULog IMU topic; expected one of "
            f"{', '.join(_ULOG_TOPICS)} (NAME:K for the K-th instance)"
        )
    try:
        log = ULog(str(p), list(_ULOG_TOPICS))
    except Exception as err:
        raise ValueError(f"{p}: not a readable ULog ({type(err).__name__}: {err})") from None
    found = {(d.name, d.multi_id): d.data for d in log.data_list}

    def table(topic_name: str, k: int) -> np.ndarray:
        d = found[topic_name, k]
        fields, _axes = _ULOG_TOPICS[topic_name]
        stamp = d["timestamp_sample"] if "timestamp_sample" in d else d["timestamp"]
        return np.column_stack([stamp * 1e-6] + [d[f] for f in fields]).astype(float)

    if topic is not None:
        if (name, int(instance or 0)) not in found:
            have = ", ".join(f"{n}:{k}" for n, k in sorted(found)) or "none"
            raise ValueError(f"{p}: no {topic} in this ULog (its IMU topics: {have})")
        return table(name, int(instance or 0)), ["t", *_ULOG_TOPICS[name][1]]
    if ("sensor_combined", 0) in found:
        return table("sensor_combined", 0), list(_IMU_AXES)
    gyro, accel = (("sensor_gyro", 0) in found), (("sensor_accel", 0) in found)
    if not (gyro or accel):
        raise ValueError(f"{p}: no sensor_combined, sensor_gyro or sensor_accel topic in this ULog")
    if not (gyro and accel):
        only = "sensor_gyro" if gyro else "sensor_accel"
        return table(only, 0), ["t", *_ULOG_TOPICS[only][1]]
    g, a = table("sensor_gyro", 0), table("sensor_accel", 0)
    n = min(len(g), len(a))
    step = float(np.median(np.diff(g[:, 0]))) if len(g) > 1 else 0.0
    if abs(len(g) - len(a)) > 1 or np.max(np.abs(g[:n, 0] - a[:n, 0])) > step / 2:
        rates = [f"{1 / np.median(np.diff(x[:, 0])):,.0f} Hz" if len(x) > 1 else "one sample"
                 for x in (g, a)]  # fmt: skip
        raise ValueError(
            f"{p}: sensor_gyro ({rates[0]}, {len(g):,} samples) and sensor_accel ({rates[1]}, "
            f"{len(a):,}) are not sampled together: read one (topic 'sensor_gyro' or "
            "'sensor_accel')"
        )
    return np.column_stack([g[:n], a[:n, 1:]]), list(_IMU_AXES)


def read_log(
    path,
    *,
    rate_hz: float | None = None,
    columns: list[str] | None = None,
    units: dict[str, str] | None = None,
    topic: str | None = None,
) -> Log:
    """Read a static log (``.csv`` / ``.txt`` with an optional header row, ``.npy``, a ROS
    bag or a PX4 ``.ulg``: the module docstring).

    Args:
        path: the file (a ROS 2 bag: its directory or its storage file).
        rate_hz: sample rate [Hz]; needed unless the log has a time column (bags and ULogs
            have one).
        columns: names of the file's columns in order (``-`` skips one, ``t`` is time);
            default: the header's.
        units: ``{column: unit}`` for columns whose header carries none (see
            :func:`parse_units`).
        topic: a bag's Imu topic, when it has several; a ULog's topic
            (``sensor_combined``, ``sensor_gyro``, ``sensor_accel``, ``NAME:K`` for the K-th
            instance), when its gyro and accelerometer topics are not sampled together.
    """
    p = Path(path)
    messages = _is_bag(p) or p.suffix == ".ulg"
    if p.is_dir() and not messages:
        raise ValueError(f"log {str(path)!r} is a directory, not a log file (nor a ROS 2 bag)")
    if not p.exists():
        raise ValueError(f"log {str(path)!r}: no such file")
    if messages:
        if columns is not None or units is not None:
            raise ValueError(f"{p}: a bag or ULog names its own columns and units")
        if p.suffix == ".ulg":
            table, columns = _read_ulog(p, topic)
        else:
            table, columns = _read_bag(p, topic), list(_IMU_AXES)
        header, units = None, {c: _IMU_UNITS[c] for c in columns}
    elif topic is not None:
        raise ValueError(
            f"{p}: topic is for ROS bags and ULogs; this is a {p.suffix or 'plain'} file"
        )
    else:
        table, header = _read_table(p)
    head_units: dict[str, str] = {}
    names: list[str]
    if header is not None:
        names = []
        for cell in header:
            m = _HEAD.match(cell)
            name, unit = (m.group(1), m.group(2)) if m else (cell, None)
            names.append(name)
            if unit:
                head_units[name] = unit
    if columns is not None:
        names = list(columns)
    elif header is None:
        raise ValueError(f"{p}: no header row; name the columns (e.g. --columns gx,gy,gz)")
    if len(names) != table.shape[1]:
        raise ValueError(
            f"{p}: {table.shape[1]} columns in the file, {len(names)} names ({', '.join(names)})"
        )
    given = {**head_units, **(units or {})}
    time_idx = [i for i, n in enumerate(names) if n.lower() in _TIME_NAMES]
    data_idx = [i for i, n in enumerate(names) if n not in _SKIP and i not in time_idx]
    if not data_idx:
        raise ValueError(f"{p}: no data column among {', '.join(names)}")
    for i in (*time_idx, *data_idx):  # text (or inf) where numbers are read
        bad = np.flatnonzero(np.isinf(table[:, i]))
        if bad.size:
            raise ValueError(
                f"{p}: column {names[i]!r} is not numbers (row {int(bad[0]) + 1} of the data); "
                "skip it with '-' in --columns"
            )
    if len(set(names[i] for i in data_idx)) != len(data_idx):
        raise ValueError(f"{p}: column names repeat: {', '.join(names)}")
    n = table.shape[0]
    if n < 4:
        raise ValueError(f"{p}: {n} samples; an Allan deviation needs a long static log")
    index = None
    if time_idx:
        t_unit = given.get(names[time_idx[0]], "s")
        t = table[:, time_idx[0]] * parse(f"1 {t_unit}", "time")
        dt = np.diff(t)
        if not np.all(np.isfinite(t)) or np.any(dt <= 0):
            raise ValueError(f"{p}: the time column must increase at every sample")
        median = float(np.median(dt))
        step = 1.0 / rate_hz if rate_hz else _mean_interval(t, median)
        if rate_hz and abs(median * rate_hz - 1.0) > 0.01:
            raise ValueError(
                f"{p}: the rate {rate_hz:g} Hz disagrees with the time column (a sample every "
                f"{median:g} s: {1.0 / median:.6g} Hz); drop the rate or correct it"
            )
        index = np.round((t - t[0]) / step).astype(np.int64)
        if np.any(np.diff(index) < 1):
            raise ValueError(f"{p}: samples closer than the sample interval {step:g} s")
        rate_hz = rate_hz or float(f"{1.0 / step:.10g}")  # 1 / 0.01 s, not 100.00000000009
    if not rate_hz:
        raise ValueError(f"{p}: no time column; give the sample rate (e.g. --rate 100Hz)")
    out_units, incr = [], []
    rows = int(index[-1]) + 1 if index is not None else n
    if rows > max(4 * n, n + 1_000_000):  # the gaps would be most of the log
        assert index is not None
        k = int(np.argmax(np.diff(index)))
        raise ValueError(
            f"{p}: the time column spans {rows:,} sample intervals for {n:,} samples: the gap "
            f"after t = {float(t[k]):g} s ({float(t[k + 1] - t[k]):g} s) would be most of the "
            "log; split the log there"
        )
    data = np.full((rows, len(data_idx)), np.nan)
    for j, i in enumerate(data_idx):
        name = names[i]
        unit = given.get(name)
        if unit is None:
            raise ValueError(
                f"{p}: column {name!r} has no unit; write it in the header as "
                f"'{name} [deg/s]' or give --units"
            )
        try:
            dim = dimension_of(unit)
            factor = parse(f"1 {unit}")
        except ValueError as err:
            raise ValueError(f"{p}: column {name!r}: {err}") from None
        if dim not in _KIND:
            raise ValueError(
                f"{p}: column {name!r} in {unit!r} ({dim}); expected an angular rate, an "
                "acceleration, or an increment (angle, velocity)"
            )
        scale = factor * (rate_hz if _KIND[dim][1] else 1.0)
        col = table[:, i] * scale
        if index is not None:
            data[index, j] = col
        else:
            data[:, j] = col
        out_units.append(unit)
        incr.append(_KIND[dim][1])
    return Log(
        data=data,
        axes=tuple(names[i] for i in data_idx),
        rate_hz=float(rate_hz),
        units=tuple(out_units),
        increments=tuple(incr),
        path=str(p),
    )
