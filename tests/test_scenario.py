"""The typed inputs: a Scenario and an Aiding are checked once, when they are built (every
bad field refused with its name), every analysis takes them, and the keyword front doors
build the same two objects (so both spellings run the same numbers)."""

import dataclasses

import numpy as np
import pytest

from inspro import Scenario, aided, sensors, units
from inspro.earth import WGS84_ELLIPSOID
from inspro.local_level import Legs

LAT = 45 * units.DEG
IMU = sensors.IMUSpec.from_datasheet(
    gyro_bias="0.75 deg/h", arw="0.1 deg/sqrt(h)", accel_bias="1 mg", vrw="0.05 m/s/sqrt(h)"
)
INIT = aided.InitialUncertainty(attitude=(1e-3, 1e-3, 0.02), velocity=0.1, position=2.0)
DRIVE = Legs.build(LAT, [(20.0, 10.0, 0.0), (20.0, None, 1.0), (20.0, None, 0.0)])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"imu": "tactical"}, "imu must be an inspro.sensors.IMUSpec"),
        ({"motion": "north"}, "motion='north': expected a latitude"),
        ({"motion": 2.0}, r"motion \(the latitude of a stationary vehicle\)=2.0 rad"),
        ({"duration": None}, r"duration \[s\] is needed for a stationary vehicle"),
        ({"duration": 61.5}, "must be a multiple of step=1.0 s"),
        ({"duration": 0.5}, r"duration=0.5 s must be a number >= step"),
        ({"step": 0.0}, "step=0.0 s must be a positive number"),
        ({"step": True}, "step=True s must be a positive number"),
        ({"vertical": "baro-ish"}, "vertical='baro-ish'; expected one of 'none', 'free', 'baro'"),
        ({"attitude": (0.0, 0.0)}, r"attitude=\(0.0, 0.0\) must be \(roll, pitch, heading\)"),
        ({"attitude": (0.0, 0.0, np.nan)}, "must be finite"),
        ({"baro_time_constant": -1.0}, "baro_time_constant=-1.0 s must be a positive"),
        ({"earth": "wgs84"}, "earth must be an inspro.Earth"),
        ({"initial": 0.1}, "initial must be an inspro.aided.InitialUncertainty"),
        ({"motion": DRIVE, "duration": 90.0}, r"duration=90.0 s goes beyond the motion \(60.0 s\)"),
        ({"motion": DRIVE, "vertical": "baro"}, "vertical='baro' .* stationary vehicle"),
        ({"motion": DRIVE, "attitude": (0.0, 0.0, 1.0)}, "the motion carries its own attitude"),
    ],
)
def test_a_bad_scenario_is_refused_when_it_is_built_naming_the_field(kwargs, match):
    base = {"imu": IMU, "motion": LAT, "duration": 60.0}
    with pytest.raises(ValueError, match=match):
        Scenario(**{**base, **kwargs})


def test_a_scenario_resolves_its_defaults_once():
    s = Scenario(IMU, DRIVE, step=0.5)
    assert s.duration == 60.0 and s.times.size == 121 and not s.stationary
    assert s.latitude == pytest.approx(LAT, abs=1e-15) and s.initial == aided.InitialUncertainty()
    assert s.attitude == (0.0, 0.0, 0.0) and isinstance(s.attitude[0], float)
    shorter = Legs.build(LAT, [(10.0, 10.0, 0.0)])
    assert s.replace(motion=shorter).duration == 10.0  # a new motion: its own span
    assert s.replace(duration=30.0).times[-1] == 30.0
    with pytest.raises(ValueError, match=r"duration=60.0 s goes beyond the motion"):
        s.replace(motion=shorter, duration=60.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.step = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: aided.Aiding([1.0]), "measurements: 1.0 is not an inspro.aided measurement"),
        (lambda: aided.Aiding(3), "measurements=3 must be a sequence"),
        (
            lambda: aided.Aiding([aided.GNSSPosition(), aided.GNSSPosition()]),
            "measurement names must differ",
        ),
        (
            lambda: aided.Aiding(
                [aided.GNSSPosition()], aided.FilterDesign(measurement_sigma={"gps": 3.0})
            ),
            r"filter.measurement_sigma names \['gps'\]",
        ),
        (lambda: aided.Aiding((), filter="ekf"), "filter must be an inspro.aided.FilterDesign"),
    ],
)
def test_a_bad_aiding_is_refused_when_it_is_built(build, match):
    with pytest.raises(ValueError, match=match):
        build()


def test_what_a_scenario_and_an_aiding_cannot_do_together_is_refused_by_each_analysis():
    fast = aided.Aiding([aided.GNSSPosition(rate=10.0)])
    for run in (
        lambda s, a: aided.aided_covariance(s, a),
        lambda s, a: aided.aided_monte_carlo(None, s, a, n_samples=2),
        lambda s, a: aided.tuning_sensitivity(s, a, time=10.0),
    ):
        with pytest.raises(ValueError, match=r"rate=10.0 Hz is faster than the step \(1.0 s\)"):
            run(Scenario(IMU, LAT, duration=20.0), fast)
        with pytest.raises(ValueError, match="vertical='baro': an aided analysis takes"):
            run(Scenario(IMU, LAT, duration=20.0, vertical="baro"), aided.Aiding())
    slow = aided.Aiding([aided.GNSSPosition(rate=0.01)])
    with pytest.raises(ValueError, match="measures first at 100 s, after the run's end"):
        aided.aided_covariance(Scenario(IMU, LAT, duration=20.0), slow)
    late = aided.Aiding([aided.GNSSPosition(outages=[(30.0, 40.0)])])
    with pytest.raises(ValueError, match="outages 30-40 s starts at or after the run's end"):
        aided.aided_covariance(Scenario(IMU, LAT, duration=20.0), late)


def test_the_front_door_refuses_a_mixture_and_a_misspelt_keyword():
    s = Scenario(IMU, LAT, duration=20.0)
    with pytest.raises(ValueError, match="step belong in the Scenario or the Aiding"):
        aided.aided_covariance(s, None, step=2.0)
    with pytest.raises(ValueError, match=r"aiding must be an inspro.aided.Aiding, got list"):
        aided.aided_covariance(s, [aided.GNSSPosition()])
    with pytest.raises(ValueError, match=r"unexpected keyword 'measurement' .*'measurements'"):
        aided.aided_covariance(IMU, LAT, duration=20.0, measurement=[aided.GNSSPosition()])
    with pytest.raises(ValueError, match=r"the motion .* is missing"):
        aided.aided_covariance(IMU, duration=20.0)


def test_both_spellings_give_the_same_numbers_and_a_mission_loads_into_the_two():
    """The front door builds the Scenario and Aiding: the two calls run one program."""
    gnss = aided.GNSSPosition(sigma=2.0, outages=[(30.0, 50.0)])
    s = Scenario(IMU, DRIVE, initial=INIT, earth=WGS84_ELLIPSOID)
    a = aided.Aiding([gnss])
    typed = aided.aided_covariance(s, a)
    keywords = aided.aided_covariance(
        IMU, DRIVE, measurements=[gnss], initial=INIT, earth=WGS84_ELLIPSOID
    )
    np.testing.assert_array_equal(typed.P, keywords.P)
    np.testing.assert_array_equal(typed.P_filter, keywords.P_filter)
    mission = aided.AidedMission(
        DRIVE, IMU, (gnss,), aided.FilterDesign(), INIT, 60.0, earth=WGS84_ELLIPSOID
    )
    assert mission.scenario == s and mission.aiding == a
    np.testing.assert_array_equal(mission.run().P, typed.P)


def test_the_tuning_of_a_filter_with_aid_states_matches_differences():
    """An aid with its own states (a GNSS lever arm the filter estimates): d R95 / d ln
    sigma_assumed through the re-tuned filter equals central differences of the analysis."""
    arm = dict(sigma=2.0, outages=[(40.0, 60.0)], lever_arm=(1.0, 0.5, -1.5), lever_arm_sigma=0.3)
    s = Scenario(IMU, DRIVE, initial=INIT)
    name = aided.GNSSPosition(**arm).name

    def aiding(sigma):
        return aided.Aiding(
            [aided.GNSSPosition(**arm)], aided.FilterDesign(measurement_sigma={name: sigma})
        )

    got = aided.tuning_sensitivity(s, aiding(6.0), time=60.0)
    h = 1e-4
    up, down = (aided.aided_covariance(s, aiding(6.0 * np.exp(e))).r95[-1] for e in (h, -h))
    assert got[name] == pytest.approx((up - down) / (2 * h), rel=1e-5)
    assert got[name] > 0  # 6 m assumed for 2 m true: trusting it more would help


def test_the_free_inertial_analyses_take_a_scenario_too():
    """covariance(scenario) and monte_carlo(key, scenario) are the keyword calls on the
    scenario's grid, stationary (baro loop with its own time constant) and moving; a
    front-door argument beside a Scenario is refused."""
    import jax

    from inspro import covariance, montecarlo

    s = Scenario(IMU, LAT, duration=600.0, step=60.0, initial=INIT, vertical="baro",
                 attitude=(0.0, 0.0, 0.5), baro_time_constant=30.0)  # fmt: skip
    typed = covariance.covariance(s)
    keywords = covariance.covariance(
        IMU, s.times, LAT, initial=INIT, vertical="baro", attitude=(0.0, 0.0, 0.5),
        baro_time_constant=30.0,
    )  # fmt: skip
    np.testing.assert_array_equal(typed.P, keywords.P)
    assert not np.array_equal(typed.P, covariance.covariance(s.replace(baro_time_constant=100.0)).P)
    moving = Scenario(IMU, DRIVE, initial=INIT)
    np.testing.assert_array_equal(
        covariance.covariance(moving).P,
        covariance.covariance(IMU, moving.times, DRIVE, initial=INIT).P,
    )
    key = jax.random.PRNGKey(1)
    still = s.replace(vertical="none", imu=sensors.IMUSpec.from_datasheet(gyro_bias="1 deg/h"))
    a = montecarlo.monte_carlo(key, still, n_samples=1000)
    b = montecarlo.monte_carlo(key, still.imu, still.times, LAT, n_samples=1000, initial=INIT,
                               attitude=(0.0, 0.0, 0.5))  # fmt: skip
    np.testing.assert_array_equal(a.rms, b.rms)
    with pytest.raises(ValueError, match=r"covariance\(scenario, ...\): vertical belong in"):
        covariance.covariance(s, vertical="free")
    with pytest.raises(ValueError, match=r"monte_carlo\(scenario, ...\): latitude, earth belong"):
        montecarlo.monte_carlo(key, s, latitude=0.1, earth=WGS84_ELLIPSOID, n_samples=10)
    with pytest.raises(ValueError, match=r"the output times t and the latitude"):
        covariance.covariance(IMU, s.times)
