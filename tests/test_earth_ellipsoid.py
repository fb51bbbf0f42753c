"""The WGS84 ellipsoid with normal gravity (issue 16, first part): the constants and formulas
against the standard's values and against Somigliana's closed form written differently; the
3D model on the ellipsoid against a nonlinear strapdown mechanisation on the same ellipsoid;
the sphere unchanged."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from inspro import WGS84, Earth, local_level, units
from inspro.earth import WGS84_ELLIPSOID
from inspro.local_level import INSErrors, Trajectory

A, F = 6378137.0, 1 / 298.257223563
B = A * (1 - F)


def test_wgs84_normal_gravity_and_radii_against_the_standard():
    e = WGS84_ELLIPSOID
    # NIMA TR8350.2: gamma_e = 9.7803253359, gamma_p = 9.8321849378 m/s^2
    assert float(e.gravity_at(0.0)) == pytest.approx(9.7803253359, abs=1e-10)
    assert float(e.gravity_at(math.pi / 2)) == pytest.approx(9.8321849378, abs=1e-10)
    # radii of curvature: b^2 / a (meridian, equator), a (prime vertical, equator), a^2 / b
    rn0, re0 = e.radii(0.0)
    rn90, re90 = e.radii(math.pi / 2)
    assert float(rn0) == pytest.approx(B * B / A, rel=1e-14)  # 6335439.327 m
    assert float(re0) == pytest.approx(A, rel=1e-15)
    assert float(rn90) == pytest.approx(A * A / B, rel=1e-14)  # 6399593.626 m
    assert float(re90) == pytest.approx(A * A / B, rel=1e-14)
    assert float(rn0) == pytest.approx(6335439.327, abs=1e-3)
    assert float(rn90) == pytest.approx(6399593.626, abs=1e-3)
    # the free-air gradient at the equator, -0.3086 mGal/m (TR8350.2), and the altitude
    h = 1000.0
    grad = (float(e.gravity_at(0.0, h)) - float(e.gravity_at(0.0))) / h
    assert grad == pytest.approx(-3.0877e-6, rel=2e-3)
    rn, re = e.radii(0.7, 250.0)
    assert float(rn) - float(e.radii(0.7)[0]) == pytest.approx(250.0, abs=1e-8)
    assert float(re) - float(e.radii(0.7)[1]) == pytest.approx(250.0, abs=1e-8)


@pytest.mark.parametrize("lat_deg", [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 89.0])
def test_somigliana_equals_its_other_closed_form(lat_deg):
    lat = math.radians(lat_deg)
    w = math.sqrt((A * math.cos(lat)) ** 2 + (B * math.sin(lat)) ** 2)
    gamma = (A * 9.7803253359 * math.cos(lat) ** 2 + B * 9.8321849378 * math.sin(lat) ** 2) / w
    assert float(WGS84_ELLIPSOID.gravity_at(lat)) == pytest.approx(gamma, rel=1e-13)
    rn, re = WGS84_ELLIPSOID.radii(lat)
    assert float(rn) == pytest.approx(A * A * B * B / w**3, rel=1e-13)
    assert float(re) == pytest.approx(A * A / w, rel=1e-13)


def test_the_sphere_is_unchanged_and_the_shape_is_static_through_jit():
    assert WGS84.radii(0.3, 10.0) == (6378147.0, 6378147.0)
    assert WGS84.gravity_at(0.3) == 9.80665 and WGS84.gradient_radius(0.3) == 6378137.0
    leaves, tree = jax.tree.flatten(WGS84_ELLIPSOID)
    assert len(leaves) == 4 and "ellipsoid" in str(tree)

    @jax.jit
    def g(earth, lat):
        return earth.gravity_at(lat)

    assert float(g(WGS84_ELLIPSOID, jnp.asarray(0.0))) == pytest.approx(9.7803253359)
    assert float(g(WGS84, jnp.asarray(0.0))) == 9.80665
    with pytest.raises(ValueError, match="shape='cube'"):
        Earth(shape="cube")
    with pytest.raises(ValueError, match="a sphere has none"):
        Earth(flattening=0.003)
    with pytest.raises(ValueError, match=r"flattening=0\.5"):
        Earth(flattening=0.5, shape="ellipsoid")
    assert "ellipsoid" in WGS84_ELLIPSOID.describe() and "298.257223563" in (
        WGS84_ELLIPSOID.describe()
    )


@pytest.mark.parametrize(
    ("speed", "track_deg"),
    [(0.0, 0.0), (250.0, 90.0), (200.0, 30.0)],
    ids=["stationary", "east-250", "north-east-200"],
)
def test_the_3d_model_on_the_ellipsoid_matches_a_nonlinear_ins_on_it(speed, track_deg):
    """2 h with biased sensors: the linear model on the ellipsoid against the nonlinear
    mechanisation on the same ellipsoid, to the linearisation error; and the sphere against
    the ellipsoid differs by more than that (so the test tells the two apart)."""
    from nonlinear_ins import mechanize

    lat0 = math.radians(45.0)
    eps = np.array([0.01, 0.005, -0.008]) * units.DEG_PER_HOUR
    nab = np.array([30.0, -20.0, 10.0]) * units.MICRO_G
    trk = math.radians(track_deg)
    vel = np.array([speed * math.cos(trk), speed * math.sin(trk), 0.0])
    t, ref = mechanize(lat0, vel, trk, eps, nab, 2 * units.HOUR, 2.0, flattening=F)
    errors = INSErrors(gyro_bias=eps, accel_bias=nab)

    def linear(earth):
        where = (
            Trajectory.constant_velocity(
                lat0, speed=speed, track=trk, duration=2 * units.HOUR, earth=earth
            )
            if speed
            else lat0
        )
        out = local_level.propagate(errors, t[::30], where, attitude=(0, 0, trk), earth=earth)
        return np.asarray(out.position)[:, :2]

    def rel(a, b):
        return float(np.max(np.linalg.norm(a - b, axis=1)) / np.max(np.linalg.norm(b, axis=1)))

    on_ellipsoid = rel(linear(WGS84_ELLIPSOID), ref[::30])
    on_sphere = rel(linear(WGS84), ref[::30])
    assert on_ellipsoid < 5e-4, on_ellipsoid  # 0.8-3.2e-4 (2026-12-14); the sphere 1.6-2.4e-3
    assert on_sphere > 3 * on_ellipsoid, (on_sphere, on_ellipsoid)


def test_without_earth_rate_the_channels_oscillate_at_their_own_radii():
    """Omega = 0 decouples north and east: the periods are 2 pi sqrt(R_N / g) and
    2 pi sqrt(R_E / g) at the latitude (the sphere's single Schuler period splits)."""
    lat = math.radians(50.0)
    still = Earth(radius=A, gravity=9.80665, rate=0.0, flattening=F, shape="ellipsoid")
    periods = sorted(local_level.modes(lat, earth=still).periods)
    rn, re = (float(x) for x in still.radii(lat))
    g = float(still.gravity_at(lat))
    expect = sorted([2 * math.pi * math.sqrt(rn / g), 2 * math.pi * math.sqrt(re / g)])
    np.testing.assert_allclose(periods[:2], expect, rtol=1e-9)


def test_the_cli_takes_the_ellipsoid_and_says_so(capsys):
    import json

    from inspro import cli

    args = ["covariance", "--grade", "tactical", "--duration", "10min", "--step", "10s", "--json"]
    assert cli.main(args) == 0
    sphere = json.loads(capsys.readouterr().out)
    assert cli.main([*args, "--earth", "wgs84-ellipsoid"]) == 0
    ellipsoid = json.loads(capsys.readouterr().out)
    assert sphere["earth"] == "sphere" and ellipsoid["earth"] == "wgs84-ellipsoid"
    # g at 45 deg is 9.8062 against 9.80665: 5e-5 apart after 10 min, not the same numbers
    ratio = ellipsoid["drms_m"][-1] / sphere["drms_m"][-1]
    assert 1e-5 < abs(ratio - 1) < 1e-2, ratio
    assert cli.main(["drift", "--earth", "wgs84-ellipsoid"]) == 2
    assert "single-channel model keeps" in capsys.readouterr().err


def test_a_study_budgets_on_the_ellipsoid_when_it_says_so(tmp_path):
    from inspro import budget

    text = budget.DEFAULT_STUDY.replace("points = 241", "points = 41")
    on_sphere = tmp_path / "sphere.toml"
    on_sphere.write_text(text)
    on_ellipsoid = tmp_path / "ellipsoid.toml"
    on_ellipsoid.write_text(text.replace("points = 41", 'points = 41\nearth = "wgs84-ellipsoid"'))
    s, e = budget.load_study(on_sphere), budget.load_study(on_ellipsoid)
    assert s.mission.earth.shape == "sphere" and e.mission.earth.shape == "ellipsoid"
    a, b = budget.run_study(s), budget.run_study(e)
    spec_s = a.allocation.specs["eps_g"]
    spec_e = b.allocation.specs["eps_g"]
    assert spec_s != spec_e and abs(spec_e / spec_s - 1) < 0.05  # the same answer to a few %
    bad = tmp_path / "bad.toml"
    bad.write_text(
        budget.DEFAULT_STUDY.replace('model = "local-level"', 'model = "single-channel"').replace(
            "points = 241", 'points = 41\nearth = "wgs84-ellipsoid"'
        )
    )
    with pytest.raises(ValueError, match='needs model = "local-level"'):
        budget.load_study(bad)
    bad.write_text(text.replace("points = 41", 'points = 41\nearth = "oblate"'))
    with pytest.raises(ValueError, match=r"mission\.earth = 'oblate'"):
        budget.load_study(bad)


# --- g-sensitive gyro bias (issue 16, second part) --------------------------------------
def test_g_sensitivity_on_an_accelerating_leg_follows_the_level_gyro_law():
    """Heading north, level, accelerating at a from rest: the north gyro errs by k_xx a +
    k_xz (-g), a constant level-gyro bias of variance sigma^2 (a^2 + g^2), whose east
    position error grows as g eps t^3 / 6 (physics.md, short-term laws)."""
    from inspro import covariance, sensors

    a, sigma, t_end = 1.0, 5.0 * units.DEG_PER_HOUR / units.G0, 30.0
    traj = Trajectory.profile(math.radians(45.0), [(t_end, a * t_end, 0.0)], speed=0.0)
    imu = sensors.IMUSpec(gyro=sensors.SensorSpec(g_sensitivity=np.array([sigma, 0.0, 0.0])))
    t = np.linspace(0.0, t_end, 31)
    cov = covariance.covariance(imu, t, traj)
    east = math.sqrt(float(cov.P[-1, 1, 1]))
    g = float(WGS84.gravity)
    law = g * sigma * math.sqrt(a**2 + g**2) * t_end**3 / 6
    assert east == pytest.approx(law, rel=5e-3), (east, law)
    assert [g for g, *_ in cov.budget_table()] == ["gyro g-sensitivity"]
    # at rest only the vertical specific force drives it: sigma g, a turn-on bias alike
    still = covariance.covariance(imu, t, math.radians(45.0))
    bias = sensors.IMUSpec(gyro=sensors.SensorSpec(bias=np.array([sigma * g, 0.0, 0.0])))
    like = covariance.covariance(bias, t, math.radians(45.0))
    np.testing.assert_allclose(still.P[:, :2, :2], like.P[:, :2, :2], rtol=1e-9, atol=1e-12)


def test_g_sensitivity_in_datasheet_units_and_formats(tmp_path):
    from inspro import formats, sensors

    imu = sensors.IMUSpec.from_datasheet(gyro_g_sensitivity="1 deg/h/g")  # STIM300's figure
    assert float(imu.gyro.g_sensitivity) == pytest.approx(units.DEG_PER_HOUR / units.G0)
    assert sensors.datasheet(imu) == {"gyro": {"g_sensitivity": "1 deg/h/g"}, "accel": {}}
    p = tmp_path / "imu.toml"
    formats.write_imu_toml(imu, p)
    assert sensors.load_imu(p).gyro.g_sensitivity == imu.gyro.g_sensitivity
    formats.write_matlab(imu, tmp_path / "m.json")
    assert formats.read_matlab(tmp_path / "m.json").gyro.g_sensitivity == imu.gyro.g_sensitivity
    with pytest.raises(ValueError, match="a g-sensitive bias is a gyro error"):
        sensors.IMUSpec(accel=sensors.SensorSpec(g_sensitivity=1e-6))


def test_g_sensitivity_monte_carlo_matches_the_covariance_on_a_turning_drive():
    import jax

    from inspro import covariance, montecarlo, sensors

    traj = Trajectory.profile(math.radians(45.0), [(60.0, 60.0, 0.0), (60.0, None, 1.5)])
    imu = sensors.IMUSpec.from_datasheet(gyro_g_sensitivity="50 deg/h/g")
    t = np.linspace(0.0, 120.0, 61)
    cov = covariance.covariance(imu, t, traj)
    n = 2000
    mc = montecarlo.monte_carlo(jax.random.PRNGKey(3), imu, t, traj, n_samples=n)
    # DRMS^2 is a mean of n squared radii: relative sd <= sqrt(2 / n) for the square
    assert abs(mc.drms[-1] ** 2 / cov.drms[-1] ** 2 - 1) < 4 * math.sqrt(2 / n)


# --- mounting misalignment (issue 16, second part) ------------------------------------
def test_a_yaw_mounting_misalignment_makes_an_nhc_aided_drive_crab():
    """A perfect IMU, mounted in the car with a yaw error of sigma mu, driving straight at v
    with only the non-holonomic constraint: the constraint sees v_y - v mu_z, so it cannot
    tell a lateral velocity error (prior sigma_v) from the mounting; the cross-track error
    grows at the posterior sigma of the velocity, t sigma_v v mu / sqrt(sigma_v^2 + (v mu)^2)
    (-> v mu t, the crab); without the mounting error it stays at the noise level."""
    from inspro import aided, sensors

    v, mu, t_end, sigma_v = 20.0, 1e-3, 60.0, 10.0
    traj = Trajectory.constant_velocity(math.radians(45), speed=v, track=0.0, duration=t_end)
    init = aided.InitialUncertainty(attitude=np.zeros(3), velocity=sigma_v, position=0.0)

    def cross_track(m):
        nhc = aided.NonHolonomic(sigma=0.01, rate=10.0, mounting_sigma=(0.0, 0.0, m))
        run = aided.aided_covariance(sensors.IMUSpec(), traj, measurements=[nhc],
                                     duration=t_end, step=0.1, initial=init)  # fmt: skip
        return math.sqrt(float(run.P[-1, 1, 1])), run

    east, run = cross_track(mu)
    law = t_end * sigma_v * v * mu / math.hypot(sigma_v, v * mu)
    assert east == pytest.approx(law, rel=2e-3)
    assert "vehicle mounting misalignment" in [g for g, *_ in run.budget_table()]
    assert cross_track(0.0)[0] < 0.05 * law


def test_an_aided_mission_file_runs_on_the_ellipsoid_when_it_says_so(tmp_path):
    from inspro import aided

    base = """
[mission]
step = "1 s"
{earth}
[trajectory]
latitude = "45 deg"
speed = "15 m/s"
legs = [{{ duration = "3 min" }}, {{ duration = "30 s", turn = "90 deg" }}, {{ duration = "2 min" }}]
[imu]
file = "stim300"
[[aid]]
type = "gnss-position"
sigma = "2 m"
outages = [["4 min", "5 min"]]
"""
    runs = {}
    for name, line in (("sphere", ""), ("ellipsoid", 'earth = "wgs84-ellipsoid"')):
        p = tmp_path / f"{name}.toml"
        p.write_text(base.format(earth=line))
        mission = aided.load_mission(p)
        runs[name] = (mission.earth.shape, mission.run(budget=False).outages[0].r95)
    assert runs["sphere"][0] == "sphere" and runs["ellipsoid"][0] == "ellipsoid"
    r_s, r_e = runs["sphere"][1], runs["ellipsoid"][1]
    assert r_s != r_e and abs(r_e / r_s - 1) < 0.02
    bad = tmp_path / "bad.toml"
    bad.write_text(base.format(earth='earth = "flat"'))
    with pytest.raises(ValueError, match=r"mission\.earth = 'flat'"):
        aided.load_mission(bad)
