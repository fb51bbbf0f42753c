import math

import pytest

from inspro import units


@pytest.mark.parametrize(
    ("text", "expected", "si"),
    [
        ("0.01 deg/h", "angular rate", 0.01 * math.pi / 180 / 3600),
        ("100 ug", "acceleration", 100e-6 * 9.80665),
        ("1 mg", "acceleration", 1e-3 * 9.80665),
        ("10 arcsec", "angle", 10 * math.pi / 180 / 3600),
        ("0.002 deg/sqrt(h)", "angle random walk", 0.002 * math.pi / 180 / 60),
        ("0.1 deg/h/sqrt(Hz)", "angle random walk", 0.1 * math.pi / 180 / 3600),
        ("25 ug/sqrt(Hz)", "velocity random walk", 25e-6 * 9.80665),
        ("0.05 m/s/sqrt(h)", "velocity random walk", 0.05 / 60),
        ("2 nmi", "length", 3704.0),
        ("1 nmi/h", "velocity", 1852 / 3600),
        ("90 min", "time", 5400.0),
        ("1.5 day", "time", 1.5 * 86400),
        ("300 ppm", "dimensionless", 3e-4),
        ("9.80665 m/s^2", "acceleration", 9.80665),
        ("9.80665 m*s**-2", "acceleration", 9.80665),
        ("1e-3 rad/s", "deg/h", 1e-3),
        ("-5 deg", "angle", -5 * math.pi / 180),
        ("250 kn", "velocity", 250 * 1852 / 3600),
    ],
)
def test_parse_values(text, expected, si):
    assert units.parse(text, expected) == pytest.approx(si, rel=1e-14)


def test_constants_are_consistent_with_parse():
    assert units.parse("1 deg/h") == pytest.approx(units.DEG_PER_HOUR, rel=1e-15)
    assert units.parse("1 deg/sqrt(h)") == pytest.approx(units.DEG_PER_SQRT_HOUR, rel=1e-15)
    assert units.parse("1 ug") == pytest.approx(units.MICRO_G, rel=1e-15)
    assert units.to(units.parse("3.5 nmi"), "nmi") == pytest.approx(3.5, rel=1e-15)


def test_default_unit_for_bare_numbers():
    assert units.parse("45", "angle", default_unit="deg") == pytest.approx(math.pi / 4)
    assert units.parse("45 rad", "angle", default_unit="deg") == 45.0


def test_dimension_of():
    assert units.dimension_of("deg/h") == "angular rate"
    assert units.dimension_of("ug/sqrt(Hz)") == "velocity random walk"


@pytest.mark.parametrize(
    ("text", "expected", "match"),
    [
        ("0.01 furlong/h", "angular rate", r"unknown unit 'furlong'"),
        ("0.01 deg", "angular rate", r"has dimension angle, expected angular rate"),
        ("100 ug", "angle", r"has dimension acceleration, expected angle"),
        ("0.01", "angular rate", r"has no unit; expected a value of dimension angular rate"),
        ("deg/h", None, r"expected a number followed by a unit"),
        ("1 deg/(h", None, r"missing '\)'"),
        ("1 deg/", None, r"ends too early"),
        ("1 m^x", None, r"bad exponent"),
        ("1 deg", "speed of light", r"expected='speed of light' is neither a dimension"),
    ],
)
def test_parse_errors(text, expected, match):
    with pytest.raises(ValueError, match=match):
        units.parse(text, expected)


def test_parse_rejects_non_strings():
    with pytest.raises(ValueError, match=r"expected a string"):
        units.parse(0.01)


@pytest.mark.parametrize(
    ("text", "expected", "si"),
    [
        ("0.01 dph", "angular rate", 0.01 * units.DEG_PER_HOUR),
        ("0.01 deg/hr", "angular rate", 0.01 * units.DEG_PER_HOUR),
        ("1 mG", "acceleration", 1e-3 * units.G0),
        ("50 μg", "acceleration", 50 * units.MICRO_G),  # Greek mu
        ("50 µg", "acceleration", 50 * units.MICRO_G),  # micro sign
        ("5 μrad", "angle", 5e-6),
        ("10 minutes", "time", 600.0),
        ("3 mins", "time", 180.0),
        ("2 hrs", "time", 7200.0),
        ("30 seconds", "time", 30.0),
        ("300 %", "dimensionless", 3.0),
        ("0.1 deg/h/g", None, 0.1 * units.DEG_PER_HOUR / units.G0),  # a g-sensitivity
    ],
)
def test_what_datasheets_write(text, expected, si):
    assert units.parse(text, expected) == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize(
    ("text", "expected", "says"),
    [
        ("1 nm", "length", "'nm' is ambiguous: nanometre or nautical mile; write 'nmi'"),
        ("3 nm/h", "velocity", "'nm' is ambiguous"),
        ("2 mil", "angle", "'mil' is ambiguous"),
        ("0.5 G", "acceleration", "'G' is ambiguous: standard gravity or gauss; write 'g'"),
        ("5 min", "angle", "expected angle (for an angle write 'arcmin')"),
        ("10 sec", "angle", "(for an angle write 'arcsec')"),
    ],
)
def test_ambiguous_units_are_refused_with_what_to_write(text, expected, says):
    with pytest.raises(ValueError) as err:
        units.parse(text, expected)
    assert says in str(err.value)


def test_aviation_knots():
    assert units.parse("250 kt", "velocity") == pytest.approx(250 * 1852 / 3600, rel=1e-15)


def test_a_bare_number_gets_a_hint_in_a_unit_of_its_own_dimension():
    """The hint of a value without a unit is a value of the dimension wanted (a duration's
    hint said '300 a unit'); each hint parses as that dimension."""
    import re

    for name in units.DIMENSIONS:
        if name == "dimensionless":
            continue
        with pytest.raises(ValueError, match="has no unit") as err:
            units.parse("3", name)
        example = re.search(r"\(e\.g\. '(.+)'\)$", str(err.value)).group(1)
        assert units.parse(example, name) > 0, (name, example)
