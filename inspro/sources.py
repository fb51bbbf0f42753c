"""The error sources, each written once: the registry every table of names is read from.

Each IMU error source (:data:`IMU`) has one entry: its key (the budget's source name and
:meth:`inspro.sensors.IMUSpec.from_datasheet`'s argument), where it lives in an IMU spec
(triad and :class:`~inspro.sensors.SensorSpec` field), the dimension and datasheet unit its
values are given in, its SI unit, its plain label (also the name of its source group in a
covariance budget), the models that carry it, and its name as a filter-tuning knob. The
single-channel (Schuler) sources (:data:`CHANNEL`) and the filter's initial-uncertainty
knobs (:data:`PRIORS`) have theirs.

Adding an IMU error source touches this registry (one entry) and the module that holds its
physics (``inspro/local_level/augmented.py``: its states and how they drive the errors);
every name table (datasheet arguments, units, budget keys, covariance groups, aided budget
sources, tuning knobs) is derived from here. See docs/architecture.md.

Examples:
    >>> from inspro import sources
    >>> s = sources.by_key("gyro_rrw")
    >>> s.triad, s.field, s.unit, s.label
    ('gyro', 'rate_random_walk', 'deg/h/sqrt(h)', 'gyro rate random walk')
    >>> sources.by_label("accel turn-on bias").key
    'accel_bias'
"""

from __future__ import annotations

from typing import Literal, NamedTuple

__all__ = [
    "CHANNEL",
    "FIELDS",
    "IMU",
    "MODELS",
    "PARAMETERS",
    "PRIORS",
    "ChannelSource",
    "Model",
    "Prior",
    "Source",
    "by_key",
    "by_label",
    "of_field",
]

#: The free-inertial error models, one spelling each (the single channel, the 3D model).
Model = Literal["single-channel", "local-level"]
MODELS: tuple[Model, ...] = ("single-channel", "local-level")
#: The models a source can be carried by: the two free-inertial ones and the aided INS.
SINGLE, LOCAL, AIDED = "single-channel", "local-level", "aided"
_ALL = (SINGLE, LOCAL, AIDED)


class Source(NamedTuple):
    """One IMU error source (or, in :data:`PARAMETERS`, a datasheet parameter).

    Attributes:
        key: the budget's source name and ``IMUSpec.from_datasheet``'s argument (``"arw"``).
        triad: ``"gyro"`` or ``"accel"``.
        field: the SensorSpec field (``"random_walk"``).
        dimension: what ``inspro.units.parse`` reads its values as (``"angle random walk"``).
        unit: the datasheet unit it is shown in (``"deg/sqrt(h)"``); si_unit: its SI unit.
        label: its plain label, the name of its covariance source group (``"gyro random walk"``).
        models: the models that carry it (``"single-channel"``, ``"local-level"``, ``"aided"``).
        knob: its name as a filter-tuning knob (None: not a knob).
    """

    key: str  # budget source name, from_datasheet argument: "gyro_bias"
    triad: str  # "gyro" or "accel"
    field: str  # the SensorSpec field: "bias"
    dimension: str  # what inspro.units.parse reads its values as: "angular rate"
    unit: str  # the datasheet unit it is shown in: "deg/h"
    si_unit: str  # its SI unit: "rad/s"
    label: str  # plain label, the covariance's source group: "gyro turn-on bias"
    models: tuple[str, ...]  # the models that carry it
    knob: str | None  # its name as a filter-tuning knob (None: not a knob)


#: Every IMU error source, gyro then accelerometer, in the order tables list them.
IMU: tuple[Source, ...] = (
    Source("gyro_bias", "gyro", "bias", "angular rate", "deg/h", "rad/s",
           "gyro turn-on bias", _ALL, "gyro_bias"),
    Source("gyro_instability", "gyro", "instability", "angular rate", "deg/h", "rad/s",
           "gyro bias instability", _ALL, "gyro_instability"),
    Source("arw", "gyro", "random_walk", "angle random walk", "deg/sqrt(h)", "rad/s^0.5",
           "gyro random walk", _ALL, "arw"),
    Source("gyro_rrw", "gyro", "rate_random_walk", "rate random walk", "deg/h/sqrt(h)",
           "rad/s^1.5", "gyro rate random walk", _ALL, "gyro_rate_random_walk"),
    Source("gyro_scale_factor", "gyro", "scale_factor", "dimensionless", "ppm", "",
           "gyro scale factor", (LOCAL, AIDED), None),
    Source("gyro_misalignment", "gyro", "misalignment", "angle", "arcsec", "rad",
           "gyro misalignment", (LOCAL, AIDED), None),
    Source("gyro_g_sensitivity", "gyro", "g_sensitivity", "g-sensitivity", "deg/h/g",
           "rad/s/(m/s^2)", "gyro g-sensitivity", (LOCAL, AIDED), None),
    Source("gyro_g2_sensitivity", "gyro", "g2_sensitivity", "g2-sensitivity", "deg/h/g^2",
           "rad/s/(m/s^2)^2", "gyro g^2-sensitivity", (LOCAL, AIDED), None),
    Source("accel_bias", "accel", "bias", "acceleration", "ug", "m/s^2",
           "accel turn-on bias", _ALL, "accel_bias"),
    Source("accel_instability", "accel", "instability", "acceleration", "ug", "m/s^2",
           "accel bias instability", _ALL, "accel_instability"),
    Source("vrw", "accel", "random_walk", "velocity random walk", "m/s/sqrt(h)", "m/s^1.5",
           "accel random walk", _ALL, "vrw"),
    Source("accel_rrw", "accel", "rate_random_walk", "acceleration random walk",
           "ug/sqrt(h)", "m/s^2.5", "accel rate random walk", _ALL, "accel_rate_random_walk"),
    Source("accel_scale_factor", "accel", "scale_factor", "dimensionless", "ppm", "",
           "accel scale factor", (LOCAL, AIDED), None),
    Source("accel_misalignment", "accel", "misalignment", "angle", "arcsec", "rad",
           "accel misalignment", (LOCAL, AIDED), None),
)  # fmt: skip

#: Datasheet parameters of a triad that are not error sources (they shape one).
PARAMETERS: tuple[Source, ...] = tuple(
    Source(f"{t}_correlation_time", t, "correlation_time", "time", "s", "s",
           f"{t} correlation time", (), f"{t}_correlation_time")
    for t in ("gyro", "accel")
)  # fmt: skip

#: The SensorSpec fields, in the order a datasheet lists them.
FIELDS = (
    "bias", "instability", "correlation_time", "random_walk", "rate_random_walk",
    "scale_factor", "misalignment", "g_sensitivity", "g2_sensitivity",
)  # fmt: skip


class ChannelSource(NamedTuple):
    """One error source of the single-channel (Schuler) model and its 3D counterpart.

    Attributes:
        key: ``"eps_g"``; label: ``"level gyro drift"``.
        dimension, si_unit, unit: what its values are read as, its SI unit, the unit it is
            shown in (``"deg/h"``).
        field_3d, axes_3d: the ``inspro.local_level.INSErrors`` field and axes it is on the
            3D model (eps_g: gyro_bias x, y).
    """

    key: str  # "eps_g"
    label: str  # "level gyro drift"
    dimension: str  # "angular rate"
    si_unit: str  # "rad/s"
    unit: str  # the engineering unit it is shown in: "deg/h"
    field_3d: str  # the inspro.local_level.INSErrors field it is on the 3D model
    axes_3d: tuple[int, ...]  # and the axes of that field


#: The single-channel sources, in the order of :class:`inspro.schuler.ChannelErrors`.
CHANNEL: tuple[ChannelSource, ...] = (
    ChannelSource("psi0", "initial tilt", "angle", "rad", "arcsec", "attitude0", (0, 1)),
    ChannelSource("eps_a", "accelerometer bias", "acceleration", "m/s^2", "ug",
                  "accel_bias", (0, 1)),
    ChannelSource("eps_g", "level gyro drift", "angular rate", "rad/s", "deg/h",
                  "gyro_bias", (0, 1)),
    ChannelSource("eps_gz", "azimuth gyro drift", "angular rate", "rad/s", "deg/h",
                  "gyro_bias", (2,)),
    ChannelSource("v0", "initial velocity error", "velocity", "m/s", "m/s", "velocity0", (0, 1)),
    ChannelSource("psi_z0", "initial azimuth error", "angle", "rad", "arcmin", "attitude0",
                  (2,)),
)  # fmt: skip


class Prior(NamedTuple):
    """A filter's initial-uncertainty knob: some axes of an InitialUncertainty field.

    Attributes:
        key: ``"initial_tilt"``; field: the InitialUncertainty field (``"attitude"``);
            axes: its axes (0, 1).
        dimension, si_unit, unit: what its bounds are read as, its SI unit, the unit it is
            shown in.
    """

    key: str  # "initial_tilt"
    field: str  # the inspro.covariance.InitialUncertainty field: "attitude"
    axes: tuple[int, ...]
    dimension: str
    si_unit: str
    unit: str  # shown in


PRIORS: tuple[Prior, ...] = (
    Prior("initial_tilt", "attitude", (0, 1), "angle", "rad", "deg"),
    Prior("initial_heading", "attitude", (2,), "angle", "rad", "deg"),
    Prior("initial_velocity", "velocity", (0, 1, 2), "velocity", "m/s", "m/s"),
    Prior("initial_position", "position", (0, 1, 2), "length", "m", "m"),
)

_BY_KEY = {s.key: s for s in IMU + PARAMETERS}
_BY_LABEL = {s.label: s for s in IMU + PARAMETERS}
_BY_FIELD = {(s.triad, s.field): s for s in IMU + PARAMETERS}


def by_key(key: str) -> Source:
    """The IMU source (or datasheet parameter) of a key (``"arw"``, ``"gyro_bias"``)."""
    if key not in _BY_KEY:
        raise ValueError(
            f"{key!r} is not an IMU error source; expected one of {', '.join(_BY_KEY)}"
        )
    return _BY_KEY[key]


def by_label(label: str) -> Source:
    """The IMU source of a plain label / covariance group (``"gyro turn-on bias"``)."""
    if label not in _BY_LABEL:
        raise ValueError(f"{label!r} is not an IMU error source's label")
    return _BY_LABEL[label]


def of_field(triad: str, field: str) -> Source:
    """The source of a triad's SensorSpec field (``("gyro", "bias")``); a field the triad
    has no source for (the accelerometers' g-sensitivity) reads the gyro's entry (the same
    dimension and units)."""
    s = _BY_FIELD.get((triad, field)) or _BY_FIELD.get(("gyro", field))
    if s is None:
        raise ValueError(
            f"{field!r} is not a SensorSpec field; expected one of {', '.join(FIELDS)}"
        )
    return s
