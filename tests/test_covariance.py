"""Covariance analysis against analytic stochastic laws, limits and independent paths."""

import itertools
import json
import math

import numpy as np
import pytest

from inspro import WGS84, covariance, local_level, schuler, units
from inspro.covariance import InitialUncertainty
from inspro.sensors import IMUSpec, SensorSpec, allan_deviation, from_allan

R, G = WGS84.radius, WGS84.gravity
W0 = WGS84.schuler_frequency
LAT = 45 * units.DEG
T8 = np.arange(0.0, 8 * units.HOUR + 1, 60.0)


def level_gyro(correlation_time=3600.0, **kw):
    """A spec on the level (east, body y) gyro only."""
    axis_y = {k: np.array([0.0, v, 0.0]) for k, v in kw.items()}
    return IMUSpec(gyro=SensorSpec(correlation_time=correlation_time, **axis_y))


def test_single_channel_arw_law():
    n = 0.002 * units.DEG_PER_SQRT_HOUR
    c = covariance.covariance(level_gyro(random_walk=n), T8, LAT, model="single-channel")
    t = T8
    law = R**2 * n**2 * (1.5 * t - 2 * np.sin(W0 * t) / W0 + np.sin(2 * W0 * t) / (4 * W0))
    assert np.max(np.abs(c.P[:, 0, 0] - law)) < 1e-6 * np.max(law)


def test_single_channel_vrw_law_and_open_loop_short_term():
    n = 0.005 * units.M_PER_S_PER_SQRT_HOUR
    imu = IMUSpec(accel=SensorSpec(random_walk=np.array([n, 0.0, 0.0])))
    c = covariance.covariance(imu, T8, LAT, model="single-channel")
    law = n**2 / W0**2 * (T8 / 2 - np.sin(2 * W0 * T8) / (4 * W0))
    assert np.max(np.abs(c.P[:, 0, 0] - law)) < 1e-6 * np.max(law)
    short = np.array([10.0, 30.0, 60.0])
    cs = covariance.covariance(imu, short, LAT, model="single-channel")
    assert np.allclose(np.sqrt(cs.P[:, 0, 0]), n * short**1.5 / math.sqrt(3), rtol=2e-3)
    na = 0.002 * units.DEG_PER_SQRT_HOUR
    ca = covariance.covariance(level_gyro(random_walk=na), short, LAT, model="single-channel")
    assert np.allclose(np.sqrt(ca.P[:, 0, 0]), G * na * short**2.5 / math.sqrt(20), rtol=2e-3)


def test_gauss_markov_limits():
    sigma = 0.005 * units.DEG_PER_HOUR
    # tau -> infinity: a random constant
    long = covariance.covariance(
        level_gyro(instability=sigma, correlation_time=1e12), T8, LAT, model="single-channel"
    )
    const = covariance.covariance(level_gyro(bias=sigma), T8, LAT, model="single-channel")
    assert np.max(np.abs(long.P[:, 0, 0] - const.P[:, 0, 0])) < 1e-6 * np.max(const.P[:, 0, 0])
    # tau -> 0 with N^2 = 2 sigma^2 tau: white noise
    tau = 1.0
    short = covariance.covariance(
        level_gyro(instability=sigma, correlation_time=tau), T8, LAT, model="single-channel"
    )
    white = covariance.covariance(
        level_gyro(random_walk=math.sqrt(2 * tau) * sigma), T8, LAT, model="single-channel"
    )
    assert np.max(np.abs(short.P[:, 0, 0] - white.P[:, 0, 0])) < 2e-3 * np.max(white.P[:, 0, 0])


IMU = IMUSpec.from_datasheet(
    gyro_bias="0.01 deg/h", arw="0.002 deg/sqrt(h)", gyro_instability="0.005 deg/h",
    gyro_correlation_time="1 h", accel_bias="50 ug", vrw="0.005 m/s/sqrt(h)",
    gyro_scale_factor="5 ppm", accel_misalignment="5 arcsec",
)  # fmt: skip


def test_exact_discretisation_step_independent():
    coarse = np.arange(0.0, 8 * units.HOUR + 1, 600.0)
    a = covariance.covariance(IMU, T8, LAT)
    b = covariance.covariance(IMU, coarse, LAT)
    assert np.max(np.abs(a.P[::10] - b.P)) < 1e-9 * np.max(np.abs(b.P))
    # an irregular grid, and the same times with the coarse grid's interleaved: the steps
    # differ everywhere, the covariance at the shared times must not
    irregular = np.sort(np.random.default_rng(2).uniform(1.0, 8 * units.HOUR, 37))
    c = covariance.covariance(IMU, irregular, LAT)
    both = np.union1d(irregular, coarse)
    d = covariance.covariance(IMU, both, LAT)
    assert np.max(np.abs(d.P[np.searchsorted(both, irregular)] - c.P)) < 1e-9 * np.max(np.abs(c.P))


def test_constant_bias_contribution_equals_sensitivity_variance():
    """Independent path: sigma^2 (d position / d bias)^2 from the 3D autodiff sensitivities."""
    c = covariance.covariance(IMU, T8, LAT)
    sens = local_level.sensitivity(T8, LAT)
    sg = IMU.gyro.axes("bias")
    var = np.einsum("tij,j->ti", np.asarray(sens.gyro_bias) ** 2, sg**2)
    got = np.stack([c.contributions["gyro turn-on bias"][:, i, i] for i in range(2)], -1)
    assert np.max(np.abs(got - var[:, :2])) < 1e-9 * np.max(var)
    # and the budget adds up to the total
    total = sum(c.contributions.values())
    assert np.allclose(total, c.P, rtol=1e-12, atol=0)
    rows = c.budget_table()
    assert rows[0][0] == "gyro turn-on bias" and abs(sum(r[2] for r in rows) - 1) < 1e-9


def test_single_channel_equals_3d_north_without_earth_rate_couplings():
    """Constant level-gyro bias: single-channel variance = sigma^2 x the closed-form response."""
    sigma = 0.01 * units.DEG_PER_HOUR
    c = covariance.covariance(level_gyro(bias=sigma), T8, LAT, model="single-channel")
    x = schuler.closed_form(schuler.ChannelErrors(eps_g=sigma), T8, LAT).position
    assert np.max(np.abs(c.P[:, 0, 0] - np.asarray(x) ** 2)) < 1e-9 * np.max(np.asarray(x) ** 2)


def test_cep_and_r95_from_the_2d_distribution():
    c = covariance.covariance(IMU, T8, LAT)
    k = 60
    cov2 = c.P[k][:2, :2]
    rng = np.random.default_rng(7)
    x = rng.multivariate_normal([0.0, 0.0], cov2, 400_000)
    r = np.hypot(x[:, 0], x[:, 1])
    assert c.cep50[k] == pytest.approx(np.quantile(r, 0.5), rel=5e-3)
    assert c.r95[k] == pytest.approx(np.quantile(r, 0.95), rel=5e-3)
    circ = covariance.radial_quantile(np.eye(2) * 4.0, 0.95)
    assert float(circ) == pytest.approx(2.0 * math.sqrt(-2 * math.log(0.05)), rel=1e-9)


@pytest.mark.parametrize("ratio", [0.3, 1e-2, 1e-4, 0.0])
def test_radial_quantile_of_elongated_errors(ratio):
    """Down to a 1-D error (one principal sigma ~ 0, e.g. only north sources), against the
    cdf integrated by adaptive quadrature in the original angle theta (and, at 0, the 1-D
    normal: P(|x| <= r) = erf(r / (s sqrt 2))). A rotation must not matter."""
    from scipy import integrate, optimize, special

    s1, s2 = 30.0, 30.0 * ratio
    rot = np.array([[math.cos(0.4), -math.sin(0.4)], [math.sin(0.4), math.cos(0.4)]])
    cov2 = rot @ np.diag([s1**2, s2**2]) @ rot.T
    for p in (0.5, 0.95):
        if ratio == 0.0:
            ref = s1 * math.sqrt(2.0) * special.erfinv(p)
        else:

            def cdf(r):
                def f(th):
                    q = math.cos(th) ** 2 / s1**2 + math.sin(th) ** 2 / s2**2
                    return -math.expm1(-r * r * q / 2) / q

                pts = [0.0, min(1.0, 50 * ratio), math.pi / 2]
                val = sum(
                    integrate.quad(f, a, b, limit=400, epsabs=0)[0]
                    for a, b in itertools.pairwise(pts)
                )
                return 4 * val / (2 * math.pi * s1 * s2)

            ref = optimize.brentq(lambda r, p=p: cdf(r) - p, 1e-9 * s1, 10 * s1, xtol=1e-12 * s1)
        assert float(covariance.radial_quantile(cov2, p)) == pytest.approx(ref, rel=1e-6)


def test_initial_uncertainty_and_self_consistency():
    init = InitialUncertainty(attitude=np.array([10.0, 10.0, 60.0]) * units.ARCSEC, velocity=0.05)
    c = covariance.covariance(IMUSpec(), T8, LAT, initial=init)
    assert set(c.contributions) == {"initial attitude", "initial velocity"}
    sens = local_level.sensitivity(T8, LAT)
    var = np.einsum("tij,j->ti", np.asarray(sens.attitude0) ** 2, init.axes("attitude") ** 2)
    got = np.array([c.contributions["initial attitude"][:, i, i] for i in range(2)]).T
    assert np.max(np.abs(got - var[:, :2])) < 1e-9 * np.max(var)


def test_allan_deviation_matches_a_simulated_sequence():
    rng = np.random.default_rng(11)
    dt, n = 1.0, 400_000
    spec = SensorSpec(random_walk=1e-5, instability=2e-6, correlation_time=300.0)
    white = rng.normal(0.0, spec.random_walk / math.sqrt(dt), n)
    a = math.exp(-dt / spec.correlation_time)
    drive = rng.normal(0.0, spec.instability * math.sqrt(1 - a * a), n)
    gm = np.zeros(n)
    for i in range(1, n):
        gm[i] = a * gm[i - 1] + drive[i]
    y = white + gm
    theta = np.concatenate([[0.0], np.cumsum(y) * dt])
    for m in (1, 30, 300, 1000):
        tau = m * dt
        d = theta[2 * m :] - 2 * theta[m:-m] + theta[: -2 * m]
        avar = np.mean(d**2) / (2 * tau**2)
        # overlapping estimator: ~3 n / (2 m) equivalent degrees of freedom; a 4-sigma band
        # on the deviation (false alarm ~6e-5 per check; the seed is fixed)
        edf = 3 * n / (2 * m)
        tol = 4 * 0.5 * math.sqrt(2 / edf)
        assert math.sqrt(avar) == pytest.approx(float(allan_deviation(spec, tau)), rel=tol), m


def test_from_allan_conversions():
    s = from_allan(
        sigma_at_1s=0.1 * units.DEG_PER_HOUR,
        floor=0.664 * 0.01 * units.DEG_PER_HOUR,
        rrw_sigma=1e-6,
        rrw_tau=3.0,
    )
    assert s.random_walk == pytest.approx(0.1 * units.DEG_PER_HOUR)
    assert s.instability == pytest.approx(0.01 * units.DEG_PER_HOUR)
    assert s.rate_random_walk == pytest.approx(1e-6)
    imu = IMUSpec.from_datasheet(arw="0.1 deg/h/sqrt(Hz)", vrw="25 ug/sqrt(Hz)")
    assert imu.gyro.random_walk == pytest.approx(0.1 * units.DEG_PER_HOUR)
    assert imu.accel.random_walk == pytest.approx(25 * units.MICRO_G)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: SensorSpec(bias=-1.0), r"bias=-1.0 must be finite and >= 0"),
        (lambda: SensorSpec(bias=np.ones(2)), r"bias must be a scalar or a \(3,\) array"),
        (lambda: SensorSpec(correlation_time=0.0), r"correlation_time=0.0 s must be > 0"),
        (
            lambda: IMUSpec.from_datasheet(gyro_bias="0.01 ug"),
            r"has dimension acceleration, expected angular rate",
        ),
        (lambda: covariance.covariance(IMUSpec(), T8, LAT), r"all zero: nothing to propagate"),
        (lambda: covariance.covariance(IMU, T8, LAT, model="kalman"), r"model='kalman'"),
        (lambda: covariance.covariance("imu", T8, LAT), r"imu must be an inspro.sensors.IMUSpec"),
        (lambda: covariance.covariance(IMU, np.array([5.0, 1.0]), LAT), r"strictly increasing"),
        (lambda: covariance.radial_quantile(np.eye(2), 1.5), r"p=1.5 must be in \(0, 1\)"),
    ],
)
def test_bad_inputs(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_budget_table_refuses_a_time_not_analysed():
    imu = IMUSpec.from_datasheet(gyro_bias="0.01 deg/h", accel_bias="50 ug")
    cov = covariance.covariance(imu, np.arange(0.0, 3601.0, 600.0), LAT)
    assert cov.budget_table(1200.0) == cov.budget_table(1200.0 + 1e-12)
    with pytest.raises(ValueError, match=r"time=1300\.0 s is not a time of the analysis"):
        cov.budget_table(1300.0)
    with pytest.raises(ValueError, match="not a time of the analysis"):
        cov.budget_table(7200.0)  # beyond the grid: no longer clamped to the last time


def test_the_grade_table_is_each_grade_alone_and_its_crossing_time_is_where_r95_meets_the_radius(
    capsys,
):
    """Every row is the covariance of that grade's spec (from_grade) at those times, computed
    here on a grid of its own; the time to the radius is where that covariance's R95 equals
    the radius; better grades take longer; cells past the linear regime are not printed as
    numbers."""
    from inspro import catalog, cli, sensors

    lat = math.radians(45.0)
    table = covariance.grade_table(lat, times=(60.0, 600.0), horizon=2 * 3600.0, points=300)
    cat = catalog.load()
    assert table.grades == tuple(cat.grades)
    for i, g in enumerate(table.grades):
        own = covariance.covariance(sensors.from_grade(g), np.array([0.0, 60.0, 600.0]), lat)
        np.testing.assert_allclose(table.r95[i], own.r95[1:], rtol=1e-6)
        reach = table.time_to_radius[i]
        if math.isfinite(reach):
            at = covariance.covariance(sensors.from_grade(g), np.array([0.0, reach]), lat)
            assert at.r95[-1] == pytest.approx(units.NMI, rel=2e-3), g
    finite = table.time_to_radius[np.isfinite(table.time_to_radius)]
    assert np.all(np.diff(finite) > 0)  # consumer first ... navigation last
    assert not math.isfinite(table.time_to_radius[-1])  # strategic: not within 2 h
    assert not table.linear[0, 1] and table.linear[-1].all()  # consumer at 10 min: > 64 km
    text = table.text("nmi")
    assert "nonlinear*" in text and "no longer holds" in text and "> 2 h" in text
    with pytest.raises(ValueError, match="horizon"):
        covariance.grade_table(lat, times=(7200.0,), horizon=3600.0)
    assert cli.main(["covariance", "--grades", "--marks", "1 min", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [g["grade"] for g in data["grades"]] == list(cat.grades)
    assert data["grades"][2]["r95_m"][0] == pytest.approx(table.r95[2, 0], rel=1e-6)
    assert cli.main(["covariance", "--grades", "--grade", "tactical"]) == 2


def test_a_covariance_sweep_row_is_that_covariance():
    from inspro import sensors

    imu = sensors.from_grade("tactical")
    s = covariance.sweep(imu, latitude=[0.0, math.radians(60.0)], duration=[300.0, 600.0],
                         model=["single-channel", "local-level"])  # fmt: skip
    assert len(s) == 8 and list(s.columns["model"][:4]) == ["single-channel"] * 4
    for i in (1, 7):
        lat = math.radians(s.columns["latitude [deg]"][i])
        dur = s.columns["duration [h]"][i] * 3600.0
        own = covariance.covariance(imu, np.array([0.0, dur]), lat, model=s.columns["model"][i])
        assert s.columns["R95 [m]"][i] == pytest.approx(own.r95[-1], rel=1e-9)
        assert s.columns["DRMS [m]"][i] == pytest.approx(own.drms[-1], rel=1e-9)
    assert s.columns["linear"].all() and "R95 [m]" in s.text().splitlines()[0]
    with pytest.raises(ValueError, match="model='flat'"):
        covariance.sweep(imu, model=["flat"])
    with pytest.raises(ValueError, match=r"duration=-1\.0 s"):
        covariance.sweep(imu, duration=[-1.0])
