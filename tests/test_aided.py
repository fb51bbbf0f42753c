"""Linear covariance analysis of the filtered INS against checks that do not come from it:
the free-inertial covariance without aids, the filter's own covariance when its model is
the truth, superposition of sources with fixed gains, the observability of a stationary
position-aided INS (physics.md section 6), manoeuvres, and the Monte Carlo of the actual
filter within chi-square bounds."""

import dataclasses

import jax
import numpy as np
import pytest
from scipy import stats

from inspro import WGS84, aided, covariance, sensors, units
from inspro.local_level import Trajectory

LAT = 45 * units.DEG
G = 9.80665
TACTICAL = sensors.IMUSpec.from_datasheet(
    gyro_bias="0.75 deg/h", arw="0.1 deg/sqrt(h)", accel_bias="1 mg", vrw="0.05 m/s/sqrt(h)"
)
FULL = sensors.IMUSpec.from_datasheet(
    gyro_bias="0.75 deg/h", gyro_instability="0.3 deg/h", gyro_correlation_time="300 s",
    arw="0.1 deg/sqrt(h)", gyro_scale_factor="300 ppm", gyro_misalignment="50 arcsec",
    accel_bias="1 mg", accel_instability="0.1 mg", accel_correlation_time="120 s",
    vrw="0.05 m/s/sqrt(h)", accel_scale_factor="500 ppm", accel_misalignment="50 arcsec",
)  # fmt: skip
INIT = aided.InitialUncertainty(
    attitude=np.array([1e-3, 1e-3, 1 * units.DEG]), velocity=0.1, position=2.0
)
GNSS = aided.GNSSPosition(sigma=2.0, rate=1.0, outages=[(60.0, 120.0)])
VEL = aided.GNSSVelocity(sigma=0.1, rate=1.0, outages=[(60.0, 120.0)])


def _turning():
    """A car: north at 15 m/s, a 90 deg turn to the east, straight, a turn back north."""
    w = np.pi / 2 / 20.0
    return Trajectory.legs(LAT, [(30.0, 0.0, 0.0), (20.0, 0.0, w), (40.0, 0.0, 0.0),
                                 (20.0, 0.0, -w), (40.0, 0.0, 0.0)], speed=15.0)  # fmt: skip


def test_without_aids_it_is_the_free_inertial_covariance():
    att = (0.02, -0.01, 0.7)
    c = aided.aided_covariance(FULL, LAT, duration=120.0, initial=INIT, attitude=att)
    ref = covariance.covariance(FULL, c.t, LAT, initial=INIT, attitude=att)
    assert list(c.contributions) == list(ref.contributions)
    scale = np.max(np.abs(ref.P), axis=(1, 2))[:, None, None] + 1e-300
    assert np.max(np.abs(c.P - ref.P) / scale) < 1e-9
    for g, p in ref.contributions.items():
        assert np.max(np.abs(c.contributions[g] - p) / scale) < 1e-9, g
    assert np.allclose(c.r95, ref.r95, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("where", ["stationary", "turning"])
def test_a_filter_whose_model_is_the_truth_reports_the_true_covariance(where):
    place = LAT if where == "stationary" else _turning()
    c = aided.aided_covariance(
        TACTICAL, place, measurements=[GNSS, VEL], duration=150.0, initial=INIT
    )
    assert np.allclose(c.P, c.P_filter, rtol=1e-8, atol=1e-12)
    assert np.allclose(c.consistency[1:], 1.0, rtol=1e-8)
    # and the aids do something: the error stays near the GNSS noise, grows in the outage
    assert c.drms[c.index(60.0)] < 3.0 < c.drms[c.index(120.0)]


def test_sources_superpose_with_the_filters_gains_fixed():
    """Fixed design, truth with one source only: the total is that source's contribution in
    the full run (the recursion is linear in each source's covariance for fixed gains)."""
    design = aided.FilterDesign(imu=FULL, initial=INIT)
    kw = dict(measurements=[GNSS], duration=150.0, filter=design)
    full = aided.aided_covariance(FULL, LAT, initial=INIT, **kw)
    arw = sensors.IMUSpec(gyro=sensors.SensorSpec(random_walk=FULL.gyro.random_walk))
    only = aided.aided_covariance(arw, LAT, **kw)
    noise = full.contributions["GNSS position noise"]
    assert np.allclose(
        only.P, full.contributions["gyro random walk"] + noise, rtol=1e-8, atol=1e-14
    )
    none = aided.aided_covariance(sensors.IMUSpec(), LAT, **kw)
    assert np.allclose(none.P, noise, rtol=1e-8, atol=1e-14)
    assert np.allclose(none.gains, full.gains, rtol=1e-12, atol=1e-15)  # the same filter
    assert np.allclose(sum(full.contributions.values()), full.P, rtol=1e-12)


@pytest.fixture(scope="module")
def stationary_4h():
    init = aided.InitialUncertainty(
        attitude=np.array([1e-3, 1e-3, 1 * units.DEG]), velocity=0.1, position=1.0
    )
    gnss = aided.GNSSPosition(sigma=0.1, rate=0.1)
    return aided.aided_covariance(
        TACTICAL, LAT, measurements=[gnss], duration=4 * 3600.0, step=10.0, initial=init
    )


def test_stationary_position_aided_observability(stationary_4h):
    """physics.md section 6: each of tilt and accelerometer bias drops only to the floor of
    splitting the priors; the heading prior of 1 deg does not improve (gyrocompassing can
    only reach ~4 deg with a 0.75 deg/h gyro); the vertical gyro bias is nearly unchanged
    after 30 min and estimated slowly over hours (0.75 -> ~0.23 deg/h in 4 h)."""
    c = stationary_4h
    s_a, s_psi = 1e-3 * G, 1e-3
    floor_ba = s_a * G * s_psi / np.hypot(s_a, G * s_psi)
    floor_psi = s_psi * s_a / np.hypot(s_a, G * s_psi)
    k = c.index(1800.0)
    for axis in (3, 4):  # accel x (north), y (east)
        assert c.bias_sigma[k, axis] == pytest.approx(floor_ba, rel=0.01)
    for state in (4, 5):  # psi_N, psi_E
        assert np.sqrt(c.P[k, state, state]) == pytest.approx(floor_psi, rel=0.03)
    assert c.bias_sigma[-1, 5] == pytest.approx(s_a, rel=1e-9)  # down accelerometer: unobservable
    heading = np.sqrt(c.P[k, 6, 6])
    assert heading >= 0.99 * units.DEG
    gyro_d = c.bias_sigma[:, 2] / units.DEG_PER_HOUR
    assert gyro_d[k] > 0.97 * 0.75
    assert 0.15 < gyro_d[-1] < 0.3


def test_a_manoeuvre_makes_the_heading_observable():
    kw = dict(measurements=[aided.GNSSPosition(sigma=0.5, rate=1.0)], duration=150.0, initial=INIT)
    still = aided.aided_covariance(TACTICAL, LAT, **kw)
    moving = aided.aided_covariance(TACTICAL, _turning(), **kw)
    h_still, h_moving = np.sqrt(still.P[-1, 6, 6]), np.sqrt(moving.P[-1, 6, 6])
    assert h_still > 0.95 * units.DEG
    assert h_moving < 0.2 * h_still


def test_an_outage_after_convergence_drifts_less_than_from_turn_on():
    gnss = aided.GNSSPosition(sigma=2.0, rate=1.0, outages=[(600.0, 660.0)])
    c = aided.aided_covariance(TACTICAL, LAT, measurements=[gnss], duration=660.0, initial=INIT)
    (o,) = c.outages
    free = covariance.covariance(TACTICAL, np.array([0.0, 60.0]), LAT, initial=INIT)
    assert o.r95 < 0.5 * free.r95[-1]
    assert o.max_r95 == pytest.approx(o.r95)  # the error grows through the outage
    assert o.bias_sigma[3] < 0.8 * 1e-3 * G  # the filter had learnt part of the accel bias
    assert np.isfinite(c.time_to_exceed(5.0, o)) and c.time_to_exceed(1e6, o) == np.inf
    assert c.budget_table()[0][0] in c.contributions


def _chi2_band(n, dof=1, p=1e-6):
    return stats.chi2.ppf(p / 2, n * dof) / (n * dof), stats.chi2.ppf(1 - p / 2, n * dof) / (
        n * dof
    )


def test_monte_carlo_of_the_actual_filter_matches_the_linear_covariance():
    """A mismatched filter (the truth has instability, scale factors, misalignments): the
    sample variances of the north and east estimation errors at several times, in
    chi-square bounds (false alarm 1e-6 each)."""
    n = 1000
    mc = aided.aided_monte_carlo(
        jax.random.PRNGKey(3), FULL, _turning(), n_samples=n, chunk=500,
        measurements=[GNSS, VEL], duration=150.0, initial=INIT,
    )  # fmt: skip
    lo, hi = _chi2_band(n)
    for t in (30.0, 60.0, 90.0, 120.0, 150.0):
        k = mc.covariance.index(t)
        for i in (0, 1):
            ratio = mc.P[k, i, i] / mc.covariance.P[k, i, i]
            assert lo < ratio < hi, (t, i, ratio)


def test_the_nees_of_a_consistent_filter_is_chi_square():
    n = 1000
    mc = aided.aided_monte_carlo(
        jax.random.PRNGKey(4), TACTICAL, LAT, n_samples=n, chunk=500,
        measurements=[GNSS], duration=150.0, initial=INIT,
    )  # fmt: skip
    m = mc.n_filter_states
    lo, hi = _chi2_band(n, m)
    for t in (10.0, 60.0, 120.0):
        k = mc.covariance.index(t)
        assert lo < mc.nees[k] / m < hi, (t, mc.nees[k])


def test_measurement_schedule_and_bad_inputs():
    c = aided.aided_covariance(
        TACTICAL, LAT, measurements=[aided.GNSSPosition(sigma=1.0, rate=0.5)], duration=10.0,
        initial=INIT,
    )  # fmt: skip
    used = np.any(np.abs(c.gains) > 0, axis=(1, 2))
    assert list(used) == [False, True] * 5  # every other 1 s step
    with pytest.raises(ValueError, match=r"rate=2\.0 Hz is faster than the step"):
        aided.aided_covariance(
            TACTICAL, LAT, measurements=[aided.GNSSPosition(rate=2.0)], duration=10.0
        )
    with pytest.raises(ValueError, match="must be a multiple of step"):
        aided.aided_covariance(TACTICAL, LAT, duration=10.5)
    with pytest.raises(ValueError, match="measurement names must differ"):
        aided.aided_covariance(TACTICAL, LAT, measurements=[GNSS, GNSS], duration=10.0)
    with pytest.raises(ValueError, match=r"sigma=-1\.0 must be positive"):
        aided.GNSSPosition(sigma=-1.0)
    with pytest.raises(ValueError, match=r"outages: \(5.0, 1.0\) s must satisfy"):
        aided.GNSSPosition(outages=[(5.0, 1.0)])


KW = dict(measurements=[GNSS], duration=120.0, initial=INIT)


def test_spec_sensitivity_against_finite_differences():
    """d R95 / d ln sigma of a source with the filter fixed, by autodiff through the
    contributions, against re-running the analysis with that sigma changed by +-h."""
    design = aided.FilterDesign(imu=TACTICAL, initial=INIT)
    c = aided.aided_covariance(TACTICAL, LAT, filter=design, **KW)
    got = c.spec_sensitivity()["gyro random walk"]
    h = 1e-3

    def r95(scale):
        imu = sensors.IMUSpec(
            gyro=sensors.SensorSpec(
                bias=TACTICAL.gyro.bias, random_walk=TACTICAL.gyro.random_walk * scale
            ),
            accel=TACTICAL.accel,
        )
        run = aided.aided_covariance(imu, LAT, filter=design, **KW)
        return run.r95[run.index(120.0)]

    fd = (r95(np.exp(h)) - r95(np.exp(-h))) / (2 * h)
    assert got == pytest.approx(fd, rel=1e-5)
    assert got > 0 and sum(c.spec_sensitivity().values()) == pytest.approx(c.r95[-1], rel=1e-6)


def test_tuning_sensitivity_vanishes_for_the_optimal_filter_and_matches_differences():
    """The Kalman gain minimises the true covariance when the filter's model is the truth, so
    every tuning derivative is zero there (to round-off); a mistuned filter's derivative
    through the Riccati recursion equals finite differences."""
    opt = aided.tuning_sensitivity(TACTICAL, LAT, time=120.0, **KW)
    c = aided.aided_covariance(TACTICAL, LAT, **KW)
    assert max(abs(v) for v in opt.values()) < 1e-9 * c.r95[-1]
    wrong = aided.FilterDesign(measurement_sigma={"GNSS position noise": 8.0})
    got = aided.tuning_sensitivity(TACTICAL, LAT, time=120.0, filter=wrong, **KW)
    h = 1e-4

    def r95(log_s):
        f = aided.FilterDesign(measurement_sigma={"GNSS position noise": 8.0 * np.exp(log_s)})
        return aided.aided_covariance(TACTICAL, LAT, filter=f, **KW).r95[-1]

    fd = (r95(h) - r95(-h)) / (2 * h)
    assert got["GNSS position noise"] == pytest.approx(fd, rel=1e-5)
    assert (
        got["GNSS position noise"] > 0
    )  # trusting GNSS less than 2 m... costs: sigma 8 m is too pessimistic


def test_covariance_on_a_trajectory_converges_with_the_step():
    """covariance.covariance takes a Trajectory: the turning car's free-inertial DRMS at 0.5 s
    and 1 s steps agree (midpoint discretisation, second order), and constant-velocity flight
    due east (constant dynamics) equals the stationary-style exact answer at any step."""
    traj = _turning()
    fine = covariance.covariance(FULL, np.arange(0.0, 150.5, 0.5), traj, initial=INIT)
    coarse = covariance.covariance(FULL, np.arange(0.0, 151.0, 1.0), traj, initial=INIT)
    assert np.allclose(fine.drms[::2], coarse.drms, rtol=2e-4)
    east = Trajectory.constant_velocity(LAT, speed=200.0, duration=600.0)
    a = covariance.covariance(FULL, np.arange(0.0, 601.0, 1.0), east, initial=INIT)
    b = covariance.covariance(FULL, np.arange(0.0, 601.0, 10.0), east, initial=INIT)
    assert np.allclose(a.drms[::10], b.drms, rtol=1e-9)
    with pytest.raises(ValueError, match="uniform grid starting at 0"):
        covariance.covariance(FULL, np.array([0.0, 1.0, 3.0]), traj)


def test_the_lever_arm_rows_are_the_swing_of_the_antenna():
    """With an attitude error phi the computed antenna sits at (I - [phi x]) C l instead of
    C l: the rows on the attitude are that difference, to first order, for any attitude."""
    from inspro.local_level import dcm

    arm = (1.2, -0.4, -1.5)
    g = aided.GNSSPosition(lever_arm=arm)
    euler = np.array([0.1, -0.2, 2.0])
    env = {"lat": LAT, "alt": 0.0, "vel": np.zeros(3), "euler": euler}
    h = np.asarray(g.rows(env, WGS84, "free"))
    phi = np.array([2e-4, -1e-4, 3e-4])
    c = np.asarray(dcm(euler))
    swing = -np.cross(phi, c @ np.array(arm))  # (C~ - C) l = -[phi x] C l
    assert np.allclose(h[:, 6:9] @ phi, swing, rtol=1e-12, atol=1e-18)


def test_land_vehicle_aids_and_their_own_states():
    """A 90 s GNSS outage on the turning car: the non-holonomic constraint and an odometer
    (whose scale factor the filter learns while driving) cut the drift; a filter that
    models the aids' states exactly is consistent; a barometer bounds the height."""
    g = aided.GNSSPosition(
        sigma=2.0,
        rate=1.0,
        outages=[(60.0, 150.0)],
        lever_arm=(1.0, 0.0, -1.5),
        lever_arm_sigma=0.1,
    )
    nhc = aided.NonHolonomic(sigma=0.05, rate=1.0)
    odo = aided.Odometer(sigma=0.05, rate=1.0, scale_factor=0.01)
    kw = dict(duration=150.0, initial=INIT)
    alone = aided.aided_covariance(TACTICAL, _turning(), measurements=[g], **kw)
    both = aided.aided_covariance(TACTICAL, _turning(), measurements=[g, nhc, odo], **kw)
    assert both.outages[0].r95 < 0.1 * alone.outages[0].r95
    assert np.allclose(both.consistency[1:], 1.0, rtol=1e-8)
    assert both.aid_sigma["odometer scale factor"][-1] < 0.5 * 0.01
    assert set(both.aid_sigma) >= {"GNSS lever arm x", "GNSS lever arm y", "GNSS lever arm z"}
    assert {"odometer scale factor", "GNSS lever arm"} <= set(both.contributions)
    baro = aided.BaroAltitude(sigma=1.0, rate=1.0, bias=5.0, bias_time=600.0)
    free = aided.aided_covariance(TACTICAL, _turning(), measurements=[g], vertical="free", **kw)
    held = aided.aided_covariance(
        TACTICAL, _turning(), measurements=[g, baro], vertical="free", **kw
    )
    assert np.sqrt(held.P[-1, 2, 2]) < 0.5 * np.sqrt(free.P[-1, 2, 2])
    with pytest.raises(ValueError, match="BaroAltitude needs vertical='free'"):
        aided.aided_covariance(TACTICAL, LAT, measurements=[baro], **kw)


def test_monte_carlo_on_a_trajectory_matches_the_covariance():
    """montecarlo.monte_carlo takes a Trajectory: the free-inertial errors of the turning car
    sampled step by step, against covariance.covariance on it (chi-square, 1e-6 each)."""
    from inspro import montecarlo

    n = 2000
    t = np.arange(0.0, 151.0, 1.0)
    mc = montecarlo.monte_carlo(
        jax.random.PRNGKey(5), FULL, t, _turning(), n_samples=n, initial=INIT
    )
    assert mc.path == "trajectory" and mc.covariance.P.shape[0] == t.size
    lo, hi = _chi2_band(n)
    for k in (20, 80, 150):
        for i in (0, 1):
            ratio = mc.rms[k, i] ** 2 / mc.covariance.P[k, i, i]
            assert lo < ratio < hi, (k, i, ratio)
    assert mc.r95[150] == pytest.approx(mc.covariance.r95[150], rel=0.1)


def test_the_filters_monte_carlo_does_not_depend_on_the_device_count(on_four_host_devices):
    import textwrap

    code = textwrap.dedent(
        """
        import json, jax, numpy as np
        from inspro import aided, sensors, units
        assert len(jax.devices()) == 4, jax.devices()
        imu = sensors.IMUSpec.from_datasheet(gyro_bias="0.75 deg/h", arw="0.1 deg/sqrt(h)",
                                             accel_bias="1 mg", vrw="0.05 m/s/sqrt(h)")
        gnss = aided.GNSSPosition(sigma=2.0, rate=1.0, outages=[(20.0, 40.0)])
        kw = dict(n_samples=400, chunk=200, measurements=[gnss], duration=40.0,
                  initial=aided.InitialUncertainty(attitude=1e-3, velocity=0.1))
        one = aided.aided_monte_carlo(jax.random.PRNGKey(2), imu, 0.7, devices=jax.devices()[:1], **kw)
        four = aided.aided_monte_carlo(jax.random.PRNGKey(2), imu, 0.7, **kw)
        print(json.dumps({"p": float(np.max(np.abs(one.P - four.P)) / np.max(one.P)),
                          "nees": float(np.max(np.abs(one.nees - four.nees)) / np.max(one.nees))}))
        """
    )
    res = on_four_host_devices(code)
    assert res["p"] < 1e-12 and res["nees"] < 1e-12


def test_each_group_on_its_own_states_gives_the_dense_recursions_numbers():
    """The per-source budget carries each source group's truth covariance on the states that
    group reaches (the navigation errors and its own sensor or aid states): against the same
    run on every truth state (the dense recursion), the same contributions, filter and gains
    to round-off, on a turning car with every IMU source, aid states (lever arms, odometer
    scale factor, a barometer's Gauss-Markov bias) and the vertical channel free."""
    from inspro import _assembly
    from inspro.aided import lincov
    from inspro.aided.aiding import scenario_and_aiding

    imu = dataclasses.replace(
        FULL,
        gyro=dataclasses.replace(FULL.gyro, rate_random_walk=1e-8),
        accel=dataclasses.replace(FULL.accel, rate_random_walk=1e-6),
    )
    g = aided.GNSSPosition(
        sigma=2.0, rate=1.0, outages=[(60.0, 150.0)], lever_arm=(1.0, 0.0, -1.5),
        lever_arm_sigma=0.1,
    )  # fmt: skip
    odo = aided.Odometer(sigma=0.05, rate=1.0, scale_factor=0.01)
    baro = aided.BaroAltitude(sigma=1.0, rate=1.0, bias=5.0, bias_time=600.0)
    scenario, aiding = scenario_and_aiding(
        imu, _turning(), dict(measurements=[g, odo, baro], duration=150.0, initial=INIT,
                              vertical="free"), "test",
    )  # fmt: skip
    run = lincov.prepare_run(scenario, aiding)
    lay = run.layout
    support = np.asarray(run.spec.support)
    assert support.shape[0] == len(run.groups) + 3 and support.shape[1] < lay.n / 2
    dense = run.spec._replace(support=())
    own = _assembly.run_jit(run.spec, run.xs, run.arrays, n_keep=lay.n_nav)
    ref = _assembly.run_jit(dense, run.xs, run.arrays, n_keep=lay.n_nav)
    for a, b in zip(own, ref, strict=True):
        a, b = np.asarray(a), np.asarray(b)
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b))
