"""Designing the manoeuvre before an outage (inspro.aided.design_motion) against checks
that do not come from the optimiser: a grid search over the same two parameters, the
physics of heading observability, a parameter the objective does not depend on."""

import dataclasses

import numpy as np
import pytest

from inspro import aided, sensors
from inspro.local_level import Legs

IMU = sensors.IMUSpec.from_datasheet(gyro_bias="1 deg/h", accel_bias="0.3 mg")
GNSS = aided.GNSSPosition(sigma=1.0, rate=0.5, outages=[(60.0, 90.0)])
KW = dict(
    measurements=[GNSS],
    initial=aided.InitialUncertainty(attitude=(1e-3, 1e-3, 0.1), velocity=0.1, position=1.0),
    step=2.0,
    duration=90.0,
)
# 10 m/s from the start, straight for a minute (no horizontal acceleration: the heading's
# 0.1 rad unseen), then the road turns 90 deg in the 30 s tunnel; a last leg past the end
STRAIGHT = Legs.build(
    0.7, [(30.0, 10.0, 0.0), (30.0, None, 0.0), (30.0, None, 1.5708), (30.0, None, 0.0)], speed=10.0
)
FREE = [("turn", 0, -1.0, 1.0), ("turn", 1, -1.0, 1.0)]


@pytest.fixture(scope="module")
def designed():
    return aided.design_motion(IMU, STRAIGHT, free=FREE, starts=2, **KW)


def test_a_grid_search_finds_nothing_better_than_the_design(designed):
    assert designed.converged, designed.message
    value = aided.motion_statistic(IMU, STRAIGHT, time=90.0, **KW)
    grid = np.linspace(-1.0, 1.0, 20)
    best = min(
        float(value(dataclasses.replace(STRAIGHT, turn=STRAIGHT.turn.at[:2].set([a, b]))))
        for a in grid
        for b in grid
    )
    assert designed.objective_after <= best * (1 + 1e-9)
    assert best <= designed.objective_after * 1.01  # the grid comes within 1 % of it
    # and the numbers are the aided covariance's own
    assert designed.objective_after == pytest.approx(designed.covariance_after.r95[-1], rel=1e-12)
    assert designed.objective_before == pytest.approx(designed.covariance_before.r95[-1], rel=1e-12)


def test_turning_before_the_outage_makes_the_heading_observable(designed):
    """Straight at constant speed the specific force is -g only: a heading error psi_D
    does not show in the position, so GNSS cannot correct it. In the tunnel the road turns:
    the horizontal force v w there turns a heading error into a velocity error psi_D v w
    growing the position error unseen. A turn before the tunnel shows psi_D to the GNSS
    (the same force, while it measures): the design turns, the heading sigma at the outage
    start falls, and R95 at the tunnel's end with it."""
    assert np.max(np.abs(designed.after)) > 0.3  # it turns (rad)
    heading = designed.learnt()["heading"]
    assert heading[1] < 0.5 * heading[0]
    assert heading[0] == pytest.approx(0.1, rel=0.1)  # nearly unseen straight: the initial 0.1
    assert designed.objective_after < 0.9 * designed.objective_before
    for name, side, price in designed.active:  # a bound pressed on pushes the right way
        assert (price > 0) == (side == "lower"), (name, side, price)
    interior = [i for i, n in enumerate(designed.free) if n not in {a[0] for a in designed.active}]
    assert np.all(np.abs(designed.gradient[interior]) < 1e-5)  # m/rad: stationary inside


def test_a_parameter_the_outage_does_not_depend_on_is_left_alone():
    """The last leg's duration, past the end of the analysis, changes nothing: the design
    returns the given legs, converged, with a zero gradient."""
    d = aided.design_motion(IMU, STRAIGHT, free=[("duration", 3, 10.0, 200.0)], starts=1, **KW)
    assert d.converged
    assert d.after[0] == d.before[0] == 30.0
    assert d.gradient[0] == 0.0 and d.objective_after == d.objective_before


@pytest.mark.parametrize(
    "free, match",
    [
        ([("speed", 0, 0.0, 1.0)], "field 'speed'"),
        ([("turn", 4, -1.0, 1.0)], "leg 4 of turn; expected 0 to 3"),
        ([("turn", 0, 1.0, -1.0)], r"turn\[0\] bounds"),
        ([("turn", 0, 0.5, 1.0)], r"turn\[0\] = 0.0 rad in the given legs lies outside"),
        ([("duration", 0, 0.0, 40.0)], "must be > 0"),
        ([("turn", 0, -1.0, 1.0), ("turn", 0, -1.0, 1.0)], "named twice"),
        ([], "free is empty"),
    ],
)
def test_bad_designs_are_refused_with_the_argument_named(free, match):
    with pytest.raises(ValueError, match=match):
        aided.design_motion(IMU, STRAIGHT, free=free, **KW)
