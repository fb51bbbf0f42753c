"""The sensor terms of issue 16 beyond the biases: g- and g^2-sensitive gyro bias as
deterministic errors and as stochastic specs, the IMU's mounting misalignment in the vehicle
(against a nonlinear strapdown with a physically rotated IMU), and the lever arms of the
aided measurements (rows against finite differences of the measured quantity)."""

import math

import numpy as np
import pytest

from inspro import WGS84, covariance, local_level, sensors, units
from inspro.local_level import INSErrors, Trajectory

LAT = math.radians(45.0)
G = float(WGS84.gravity)


def accelerating_leg(a=1.0, t_end=30.0):
    """Heading north, level, from rest at a [m/s^2]: f_b = (a, 0, -g) (plus tiny Coriolis)."""
    return Trajectory.profile(LAT, [(t_end, a * t_end, 0.0)], speed=0.0), np.linspace(
        0.0, t_end, 31
    )


# --- g- and g^2-sensitivity, deterministic -----------------------------------------------
def test_a_g_sensitive_gyro_bias_follows_the_level_gyro_law_on_an_accelerating_leg():
    """The north gyro errs by K_xx a + K_xz (-g): a level-gyro bias eps, whose east position
    error grows as g eps t^3 / 6 (psi_N' = -eps, dv_E' = -g psi_N; physics.md, short-term
    laws); the cross terms K_yx, K_zx move nothing east at first order."""
    a, t_end = 1.0, 30.0
    traj, t = accelerating_leg(a, t_end)
    k = np.zeros((3, 3))
    k[0, 0], k[0, 2] = 5.0, 2.0  # deg/h/g
    k = k * units.DEG_PER_HOUR / units.G0
    out = local_level.propagate(INSErrors(gyro_g_sensitivity=k), t, traj)
    eps = k[0, 0] * a - k[0, 2] * G
    law = G * eps * t_end**3 / 6
    assert float(out.position[-1, 1]) == pytest.approx(law, rel=5e-3)
    # superposition: the same as a bias of that size
    bias = local_level.propagate(INSErrors(gyro_bias=np.array([eps, 0.0, 0.0])), t, traj)
    np.testing.assert_allclose(out.position[-1, 1], bias.position[-1, 1], rtol=2e-3)


def test_a_g2_sensitive_gyro_bias_goes_with_the_square_of_the_force_on_its_axis():
    a, t_end = 2.0, 30.0
    traj, t = accelerating_leg(a, t_end)
    k2 = np.array([3.0, 0.0, 0.0]) * units.DEG_PER_HOUR / units.G0**2
    out = local_level.propagate(INSErrors(gyro_g2_sensitivity=k2), t, traj)
    law = G * k2[0] * a**2 * t_end**3 / 6
    assert float(out.position[-1, 1]) == pytest.approx(law, rel=5e-3)
    # at rest, level: the down gyro errs by k_z g^2, a heading drift -k_z g^2 t
    kz = np.array([0.0, 0.0, 3.0]) * units.DEG_PER_HOUR / units.G0**2
    still = local_level.propagate(INSErrors(gyro_g2_sensitivity=kz), t, LAT)
    assert float(still.attitude[-1, 2]) == pytest.approx(-kz[2] * G**2 * t_end, rel=1e-3)


def test_self_alignment_sees_the_g_terms_as_gyro_bias_at_rest():
    k = np.zeros((3, 3))
    k[1, 2] = 4.0 * units.DEG_PER_HOUR / units.G0  # east gyro x down force
    a = local_level.align(INSErrors(gyro_g_sensitivity=k), LAT).attitude0
    b = local_level.align(INSErrors(gyro_bias=np.array([0.0, -k[1, 2] * G, 0.0])), LAT).attitude0
    np.testing.assert_allclose(a, b, rtol=1e-12)
    assert abs(float(a[2])) > 1e-4  # gyrocompassing turns it into a heading error


def test_the_g_terms_batch_and_their_sensitivities_come_by_autodiff():
    traj, t = accelerating_leg()
    ks = np.zeros((4, 3, 3))
    ks[:, 0, 0] = np.arange(4) * units.DEG_PER_HOUR / units.G0
    batch = local_level.propagate(INSErrors(gyro_g_sensitivity=ks), t, traj).position
    one = local_level.propagate(INSErrors(gyro_g_sensitivity=ks[3]), t, traj).position
    np.testing.assert_allclose(batch[3], one, rtol=1e-12)
    np.testing.assert_allclose(batch[2], one * 2 / 3, rtol=1e-9)
    s = local_level.sensitivity(t, traj)
    assert s.gyro_g_sensitivity.shape == (31, 3, 3, 3)
    # linear in K: d east / d K_xx times K_xx is the response
    assert float(s.gyro_g_sensitivity[-1, 1, 0, 0]) * ks[3, 0, 0] == pytest.approx(
        float(one[-1, 1]), rel=1e-9
    )


def test_g2_sensitivity_as_a_stochastic_spec_in_datasheet_units():
    a, t_end = 2.0, 30.0
    traj, t = accelerating_leg(a, t_end)
    sigma = 3.0 * units.DEG_PER_HOUR / units.G0**2
    one = sensors.IMUSpec.from_datasheet(gyro_g2_sensitivity="3 deg/h/g^2")
    assert float(one.gyro.g2_sensitivity) == pytest.approx(sigma)
    imu = sensors.IMUSpec(gyro=sensors.SensorSpec(g2_sensitivity=np.array([sigma, 0.0, 0.0])))
    cov = covariance.covariance(imu, t, traj)
    east = math.sqrt(float(cov.P[-1, 1, 1]))
    assert east == pytest.approx(G * sigma * a**2 * t_end**3 / 6, rel=5e-3)
    assert [g for g, *_ in cov.budget_table()] == ["gyro g^2-sensitivity"]
    assert sensors.datasheet(imu)["gyro"] == {"g2_sensitivity": "[3, 0, 0] deg/h/g^2"}
    with pytest.raises(ValueError, match="accel g2_sensitivity"):
        sensors.IMUSpec(accel=sensors.SensorSpec(g2_sensitivity=1e-6))


def test_bad_g_and_mounting_shapes_are_refused_by_name():
    with pytest.raises(ValueError, match="gyro_g_sensitivity must end in a 3 x 3"):
        local_level.propagate(INSErrors(gyro_g_sensitivity=np.zeros(3)), 10.0, LAT)
    with pytest.raises(ValueError, match=r"errors\.mounting must have a last axis of length 3"):
        local_level.propagate(INSErrors(mounting=np.zeros(2)), 10.0, LAT)


# --- mounting misalignment, deterministic ------------------------------------------------
@pytest.mark.parametrize(("speed", "track_deg"), [(0.0, 0.0), (200.0, 60.0)])
def test_a_rotated_imu_matches_a_nonlinear_ins_with_the_imu_turned(speed, track_deg):
    """The IMU turned by mu in the vehicle (exact rotation), its sensors reporting in their
    own axes, the INS starting from the vehicle's true attitude: the nonlinear strapdown's
    position error against the linear model's mounting term, to the linearisation error."""
    from nonlinear_ins import mechanize

    mu = np.array([40.0, -25.0, 60.0]) * units.ARCSEC
    eps = np.array([0.01, 0.005, -0.008]) * units.DEG_PER_HOUR
    nab = np.array([30.0, -20.0, 10.0]) * units.MICRO_G
    trk = math.radians(track_deg)
    vel = np.array([speed * math.cos(trk), speed * math.sin(trk), 0.0])
    t, ref = mechanize(LAT, vel, trk, eps, nab, units.HOUR, 2.0, mounting=mu)
    where = Trajectory.constant_velocity(LAT, speed=speed, track=trk, duration=units.HOUR)
    errors = INSErrors(gyro_bias=eps, accel_bias=nab, mounting=mu)
    out = local_level.propagate(errors, t[::30], where if speed else LAT, attitude=(0, 0, trk))
    lin = np.asarray(out.position)[:, :2]
    scale = np.max(np.linalg.norm(ref[::30], axis=1))
    assert np.max(np.linalg.norm(lin - ref[::30], axis=1)) / scale < 1e-3  # 4.3-4.6e-4
    # without the mounting term the linear model is far off (the test tells them apart)
    plain = local_level.propagate(
        INSErrors(gyro_bias=eps, accel_bias=nab), t[::30], where if speed else LAT,
        attitude=(0, 0, trk),
    ).position  # fmt: skip
    assert np.max(np.linalg.norm(np.asarray(plain)[:, :2] - ref[::30], axis=1)) / scale > 0.3


def test_a_mounting_error_is_an_initial_attitude_error_of_the_imu_frame():
    """Equivalence: mounting mu == an initial IMU attitude error C mu (positions, velocities
    and psi alike); the vehicle's attitude error differs by C mu at every time (zero at the
    start: the INS took the vehicle's attitude); a self-aligned INS does not see it."""
    heading = math.radians(30.0)
    mu = np.array([1e-4, -2e-4, 3e-4])
    c = np.asarray(local_level.dcm(np.array([0.0, 0.0, heading])))
    t = np.linspace(0.0, 2 * units.HOUR, 25)
    kw = {"attitude": (0.0, 0.0, heading)}
    m = local_level.propagate(INSErrors(mounting=mu), t, LAT, **kw)
    a = local_level.propagate(INSErrors(attitude0=c @ mu), t, LAT, **kw)
    np.testing.assert_allclose(m.position, a.position, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(m.psi, a.psi, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(m.attitude, a.attitude - c @ mu, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(m.attitude[0], 0.0, atol=1e-18)
    bias = {"gyro_bias": np.array([0.01, 0.02, 0.0]) * units.DEG_PER_HOUR}
    s = local_level.propagate(INSErrors(mounting=mu, **bias), t, LAT, alignment="self", **kw)
    p = local_level.propagate(INSErrors(**bias), t, LAT, alignment="self", **kw)
    np.testing.assert_allclose(s.position, p.position, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(s.attitude, p.attitude - c @ mu, rtol=1e-9, atol=1e-15)


# --- lever arms of the aided measurements ------------------------------------------------
def _turning_env(heading=0.4, yaw_rate=0.05, bank=0.1):
    """One step's environment: a banked, turning, moving vehicle (body rate with Earth rate)."""
    import jax.numpy as jnp

    euler = np.array([bank, 0.02, heading])
    c = np.asarray(local_level.dcm(euler))
    omega = float(WGS84.rate) * np.array([math.cos(LAT), 0.0, -math.sin(LAT)])
    turn = np.array([0.0, 0.0, yaw_rate])  # body relative to NED, in NED
    vel = np.array([15.0, -4.0, 0.3])
    env = {"lat": LAT, "alt": 100.0, "vel": vel, "euler": euler, "force": np.zeros(3)}
    rho_free = local_level.body_rate(env, WGS84)  # C^T (Omega + rho)
    env["rate"] = rho_free + c.T @ turn
    return {k: jnp.asarray(v) for k, v in env.items()}, c, omega


def _antenna_velocity_error(x, env, c, omega, arm, d_arm):
    """The INS's antenna velocity minus the true one, written from the definitions: the true
    antenna moves at v + C (w_eb x l); the INS has v + dv_n, C~ = exp(-[phi x]) C, l + dl, with
    phi = psi + delta theta, dv_n = dv - delta theta x v, delta theta = (dr_E / R_E, -dr_N /
    R_N, -dr_E tan L / R_E) (radii of curvature plus altitude)."""
    from nonlinear_ins import _rotation

    dr, dv, psi = x[0:3], x[3:6], x[6:9]
    rn, re = (float(r) for r in WGS84.radii(LAT, 100.0))
    dth = np.array([dr[1] / re, -dr[0] / rn, -dr[1] * math.tan(LAT) / re])
    phi = psi + dth
    v = np.asarray(env["vel"])
    w_eb = np.asarray(env["rate"]) - c.T @ omega
    true = v + c @ np.cross(w_eb, arm)
    ins = v + dv - np.cross(dth, v) + _rotation(-phi) @ c @ np.cross(w_eb, arm + d_arm)
    return ins - true


def test_the_gnss_velocity_lever_arm_rows_are_the_derivative_of_the_antenna_velocity():
    from inspro import aided

    env, c, omega = _turning_env()
    arm = np.array([1.5, -0.4, -1.2])
    m = aided.GNSSVelocity(sigma=0.1, lever_arm=tuple(arm), lever_arm_sigma=0.05)
    h = np.asarray(m.rows(env, WGS84, "free"))[:, :9]
    h_arm = np.asarray(m.state_rows(env, WGS84, "free"))
    step = np.array([1.0] * 3 + [1e-3] * 3 + [1e-4] * 3)
    num = np.zeros((3, 9))
    for i in range(9):
        e = np.zeros(9)
        e[i] = step[i]
        up = _antenna_velocity_error(e, env, c, omega, arm, np.zeros(3))
        down = _antenna_velocity_error(-e, env, c, omega, arm, np.zeros(3))
        num[:, i] = (up - down) / (2 * step[i])
    np.testing.assert_allclose(h, num, rtol=1e-6, atol=1e-12)
    num_arm = np.stack(
        [_antenna_velocity_error(np.zeros(9), env, c, omega, arm, 1e-3 * np.eye(3)[i]) / 1e-3
         for i in range(3)], axis=1,
    )  # fmt: skip
    np.testing.assert_allclose(h_arm, num_arm, rtol=1e-9, atol=1e-12)
    # the swing is what the lever arm adds: without it the rows are the plain velocity's
    plain = np.asarray(aided.GNSSVelocity(sigma=0.1).rows(env, WGS84, "free"))[:, :9]
    assert np.max(np.abs(h - plain)) > 0.01  # w l ~ 0.05 rad/s x 1.5 m


@pytest.mark.parametrize("aid", ["gnss-velocity", "odometer"])
def test_a_lever_arm_is_learnt_in_a_turn_at_the_rate_bayes_gives(aid):
    """A vehicle turning on the spot at r (no translation, perfect IMU, known start): each
    velocity measurement sees w x dl = r (-dl_y, dl_x, 0) plus noise sigma, so the posterior
    variance of an observed axis is 1 / (1 / s^2 + N r^2 / sigma^2) after N measurements:
    GNSS velocity (two horizontal rows) learns x and y, the odometer (forward row) only y;
    the vertical arm stays at its prior."""
    from inspro import aided

    t_end, r, s, sigma = 120.0, 2 * math.pi / 120.0, 0.5, 0.02
    traj = Trajectory.profile(LAT, [(t_end, None, 2 * math.pi)], speed=0.0)
    if aid == "gnss-velocity":
        m = aided.GNSSVelocity(sigma=sigma, rate=1.0, lever_arm_sigma=s)
        seen = (0, 1)
    else:
        m = aided.Odometer(sigma=sigma, rate=1.0, lever_arm_sigma=s)
        seen = (1,)
    init = aided.InitialUncertainty(attitude=np.zeros(3), velocity=0.0, position=0.0)
    run = aided.aided_covariance(sensors.IMUSpec(), traj, measurements=[m], duration=t_end,
                                 step=1.0, initial=init)  # fmt: skip
    names = [k for k in run.aid_sigma if "lever arm" in k]
    assert len(names) == 3
    n = t_end  # one measurement per second, at t = 1 ... 120 s
    for axis, name in enumerate(names):
        want = 1 / math.sqrt(1 / s**2 + n * r**2 / sigma**2) if axis in seen else s
        assert float(run.aid_sigma[name][-1]) == pytest.approx(want, rel=2e-3), name


def test_lever_arms_in_a_mission_file_and_bad_values(tmp_path):
    from inspro import aided

    with pytest.raises(ValueError, match=r"Odometer\.lever_arm_sigma=-1"):
        aided.Odometer(lever_arm_sigma=-1.0)
    with pytest.raises(ValueError, match=r"GNSSVelocity\.lever_arm=\(1, 2\)"):
        aided.GNSSVelocity(lever_arm=(1, 2))
    p = tmp_path / "m.toml"
    p.write_text(
        """
[mission]
step = "1 s"
duration = "60 s"
[trajectory]
latitude = "45 deg"
[imu]
grade = "tactical"
[[aid]]
type = "gnss-velocity"
sigma = "0.05 m/s"
lever_arm = ["1 m", "0 m", "-1 m"]
lever_arm_sigma = "2 cm"
[[aid]]
type = "odometer"
sigma = "0.1 m/s"
lever_arm = ["-2 m", "0.5 m", "0.3 m"]
lever_arm_sigma = "5 cm"
"""
    )
    mission = aided.load_mission(p)
    vel, odo = mission.aids
    assert vel.lever_arm == (1.0, 0.0, -1.0) and odo.lever_arm == (-2.0, 0.5, 0.3)
    assert odo.lever_arm_sigma == pytest.approx(0.05)
