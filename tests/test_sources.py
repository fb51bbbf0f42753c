"""The source registry (inspro.sources) says what the models do: every key is a datasheet
argument landing in its field in its unit, and the models that carry a source (by the
registry) are those whose covariance budget has its group (by the physics)."""

import math

import numpy as np
import pytest

from inspro import covariance, sensors, sources, units


@pytest.mark.parametrize("s", sources.IMU + sources.PARAMETERS, ids=lambda s: s.key)
def test_each_key_is_a_datasheet_argument_in_its_unit(s):
    value = units.parse(f"2 {s.unit}", s.dimension)
    imu = sensors.IMUSpec.from_datasheet(**{s.key: f"2 {s.unit}"})
    np.testing.assert_allclose(getattr(imu, s.triad).axes(s.field), value, rtol=1e-12)
    if s.si_unit:  # the SI unit is SI: a value in it is itself
        assert math.isclose(units.parse(f"3 {s.si_unit}", s.dimension), 3.0, rel_tol=1e-12)
    assert sources.by_key(s.key) is s and sources.of_field(s.triad, s.field) is s


def test_the_models_carry_what_the_registry_says():
    spec = {s.key: f"1 {s.unit}" for s in sources.IMU}
    imu = sensors.IMUSpec.from_datasheet(**spec, gyro_correlation_time="600 s",
                                         accel_correlation_time="600 s")  # fmt: skip
    t = np.array([0.0, 600.0])
    for model, tag in (("local-level", sources.LOCAL), ("single-channel", sources.SINGLE)):
        groups = set(covariance.covariance(imu, t, 0.7, model=model).contributions)
        carried = {s.label for s in sources.IMU if tag in s.models}
        assert groups == carried, (model, groups ^ carried)


def test_lookups_refuse_what_is_not_registered():
    with pytest.raises(ValueError, match="'gyro_drift' is not an IMU error source"):
        sources.by_key("gyro_drift")
    with pytest.raises(ValueError, match="not a SensorSpec field"):
        sources.of_field("gyro", "drift")
    assert [c.key for c in sources.CHANNEL] == ["psi0", "eps_a", "eps_g", "eps_gz", "v0",
                                                "psi_z0"]  # fmt: skip


@pytest.mark.parametrize(
    ("given", "name"),
    [("R95", "r95"), ("95%", "r95"), ("r95", "r95"), ("DRMS", "drms"), ("1-sigma", "drms"),
     ("CEP50", "cep50"), (" cep50 ", "cep50")],
)  # fmt: skip
def test_one_spelling_per_statistic_and_the_faces_spellings_accepted(given, name):
    from inspro._uncertainty import statistic_name

    assert statistic_name(given) == name


def test_a_statistic_that_is_not_one_is_refused_with_its_argument_named():
    from inspro import aided
    from inspro._uncertainty import statistic_name

    with pytest.raises(ValueError, match=r"\[tune\].statistic = 'R99'; expected one of DRMS"):
        statistic_name("R99", "[tune].statistic")
    with pytest.raises(ValueError, match="statistic='cep50'; expected one of DRMS, R95"):
        statistic_name("cep50", allowed=("drms", "r95"))
    imu = sensors.IMUSpec.from_datasheet(gyro_bias="1 deg/h")
    cov = aided.aided_covariance(imu, 0.7, duration=10.0)
    assert cov.spec_sensitivity(statistic="R95") == cov.spec_sensitivity(statistic="r95")
