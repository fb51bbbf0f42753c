"""The closed-form motion (inspro.local_level.Legs) against physics that does not come from
it: quadrature of the velocity, a coordinated turn's forces and rates, finite differences of
the attitude, the sampled path converging to it, and the gradient of an aided statistic
against finite differences of the whole analysis."""

import dataclasses
import math

import jax
import numpy as np
import pytest

from inspro import aided, sensors
from inspro.earth import WGS84, Earth
from inspro.local_level import Legs, Trajectory, dcm, rotation_vector

SPHERE = Earth()  # R, g, Omega of the seed
# A path through every kind of leg: speed-up, a turn under the Taylor switch (|w s| < 0.1) and
# one above it, a slowing turn, a climb, a stop.
LEGS = [
    (40.0, 15.0, 0.0),
    (20.0, None, 0.0999),
    (20.0, None, 0.1001),
    (30.0, 8.0, -2.0),
    (25.0, None, 0.4, 30.0),
    (15.0, 0.0, 0.0),
]
START = dict(speed=3.0, heading=0.4, altitude=120.0, longitude=0.2)


def _reference(latitude, legs, t, earth, speed, heading, altitude, longitude):
    """Latitude, longitude and altitude by integrating dlat = v_N / (R_N + h) dt,
    dlon = v_E / ((R_E + h) cos lat) dt, dh = c dt with a fine classical RK4 on the legs'
    own definition (speed ramps, uniform turns and climbs, a weave A sin(2 pi s / P) added
    to the heading), written here independently."""

    def rates_at(tt, y, mid):  # the leg is the one that holds the step's middle ``mid``
        t0, v0, psi0 = 0.0, speed, heading
        for k, (d, v_end, turn, *more) in enumerate(legs):
            v1 = v0 if v_end is None else v_end
            climb, weave, period = (*more, *(0.0, 0.0, 1.0)[len(more) :])
            if mid < t0 + d or k == len(legs) - 1:
                s = tt - t0
                v = v0 + (v1 - v0) * s / d
                psi = psi0 + turn * s / d + weave * math.sin(2 * math.pi * s / period)
                c = climb / d
                break
            t0, v0 = t0 + d, v1
            psi0 += turn + weave * math.sin(2 * math.pi * d / period)
        rn, re = (float(x) for x in earth.radii(y[0], y[2]))
        return np.array([v * math.cos(psi) / rn, v * math.sin(psi) / (re * math.cos(y[0])), c])

    bounds = np.cumsum([leg[0] for leg in legs])
    stops = np.unique(np.concatenate([t, bounds[bounds < t.max()]]))
    y, tt, out = np.array([latitude, longitude, altitude]), 0.0, {}
    for stop in stops:  # RK4 steps of <= 0.05 s that never straddle a leg's end
        n = max(1, math.ceil((stop - tt) / 0.05))
        hh = (stop - tt) / n
        for _ in range(n):
            mid = tt + hh / 2
            k1 = rates_at(tt, y, mid)
            k2 = rates_at(tt + hh / 2, y + hh / 2 * k1, mid)
            k3 = rates_at(tt + hh / 2, y + hh / 2 * k2, mid)
            k4 = rates_at(tt + hh, y + hh * k3, mid)
            y, tt = y + hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4), tt + hh
        out[float(stop)] = y.copy()
    return np.array([out[float(x)] for x in t])


@pytest.mark.parametrize("earth", [SPHERE, WGS84], ids=["sphere", "ellipsoid"])
def test_the_position_is_the_integral_of_the_velocity(earth):
    m = Legs.build(0.7, LEGS, **START)
    t = np.array([20.0, 55.0, 65.0, 80.0, 95.0, 130.0, 150.0])
    env = m.environment(t, earth)
    ref = _reference(0.7, LEGS, t, earth, **START)
    level = t <= 110.0  # before the climb: exact on the sphere, the midpoint rule's third order
    lat = np.asarray(env["lat"])  # on the ellipsoid (a 2 km path: nothing)
    assert np.max(np.abs(lat[level] - ref[level, 0])) < 1e-14
    # the climb: the radius at the path's mean altitude, h / R^2 of the distance (~3 mm)
    assert np.max(np.abs(lat - ref[:, 0])) < 1e-9
    # the longitude at the midpoint's latitude: first order in the path's bend (~5 cm here;
    # the error dynamics do not depend on it)
    assert np.max(np.abs(np.asarray(env["lon"]) - ref[:, 1])) < 2e-8
    assert np.max(np.abs(np.asarray(env["alt"]) - ref[:, 2])) < 1e-9  # m


# S-turns: a weave on a straight leg (a whole number of periods), one on a slowing turn that
# ends mid-period, and the widest amplitude the closed form takes (90 deg).
WEAVES = [
    (30.0, 12.0, 0.0, 0.0, 0.3, 10.0),
    (25.0, 6.0, 0.8, 0.0, 0.5, 7.3),
    (20.0, None, 0.0, 0.0, math.pi / 2, 20.0),
    (10.0, None, 0.0),
]


def test_a_weave_is_the_integral_of_its_velocity_and_the_heading_weaves():
    """The Jacobi-Anger closed form of a weave against the RK4 integral of its definition
    (a 90 deg amplitude too), and the heading A sin(2 pi s / P) about the leg's."""
    m = Legs.build(0.7, WEAVES, speed=8.0, heading=0.2)
    t = np.array([4.0, 17.5, 30.0, 41.0, 55.0, 63.0, 75.0, 85.0])
    env = m.environment(t, SPHERE)
    ref = _reference(0.7, WEAVES, t, SPHERE, 8.0, 0.2, 0.0, 0.0)
    assert np.max(np.abs(np.asarray(env["lat"]) - ref[:, 0])) < 1e-14  # rad: 6e-8 m
    assert np.max(np.abs(np.asarray(env["lon"]) - ref[:, 1])) < 2e-8  # first order, as above
    psi = np.asarray(env["euler"])[:, 2]
    assert psi[0] == pytest.approx(0.2 + 0.3 * math.sin(2 * math.pi * 4.0 / 10.0), abs=1e-15)
    # the slowing weaving turn ends mid-period: the third leg starts where it left the heading
    start3 = 0.2 + 0.8 + 0.5 * math.sin(2 * math.pi * 25.0 / 7.3)
    assert psi[5] == pytest.approx(start3 + math.pi / 2 * math.sin(2 * math.pi * 8.0 / 20.0))
    # coordinated: no lateral force in body axes while weaving, on a non-rotating flat Earth
    flat = Earth(radius=1e13, rate=0.0)
    e = m.environment(t, flat)
    f_body = np.einsum("kji,kj->ki", np.asarray(dcm(e["euler"])), np.asarray(e["force"]))
    np.testing.assert_allclose(f_body[:, 1], 0.0, atol=1e-9)
    # the turn rate is the derivative of the attitude (central differences inside the legs:
    # the bank changes at once where a leg's turn rate does)
    t, h = np.array([4.0, 17.5, 41.0, 63.0, 80.0]), 1e-4
    c = lambda tt: np.asarray(dcm(m.environment(tt, WGS84)["euler"]))  # noqa: E731
    w = np.einsum("kij,klj->kil", (c(t + h) - c(t - h)) / (2 * h), c(t))
    fd = np.stack([w[:, 2, 1], w[:, 0, 2], w[:, 1, 0]], -1)
    np.testing.assert_allclose(m.turn_rate(t, WGS84), fd, atol=1e-8)


def test_a_coordinated_turn_has_no_lateral_force_and_the_gyros_sense_the_turn():
    """Level turn at constant speed on a non-rotating Earth too big to curve the path:
    the specific force in body axes is (0, 0, -sqrt(g^2 + (v w)^2)), the body rate
    w (0, sin(roll), cos(roll)), the NED turn rate (0, 0, w)."""
    flat = Earth(radius=1e13, rate=0.0)
    v, w = 60.0, 0.08
    m = Legs.build(0.5, [(10.0, v, 0.0), (30.0, None, 30.0 * w)], speed=v)
    t = np.array([15.0, 25.0, 38.0])
    env = m.environment(t, flat)
    c = np.asarray(dcm(env["euler"]))
    f_body = np.einsum("kji,kj->ki", c, np.asarray(env["force"]))
    g = flat.gravity
    roll = math.atan(v * w / g)
    np.testing.assert_allclose(np.asarray(env["euler"])[:, 0], roll, rtol=1e-14)
    np.testing.assert_allclose(f_body[:, :2], 0.0, atol=1e-9)
    # the transport rate v / R = 6e-12 rad/s of the big Earth leaves ~4e-10 m/s^2
    np.testing.assert_allclose(f_body[:, 2], -math.hypot(g, v * w), rtol=1e-10)
    np.testing.assert_allclose(m.turn_rate(t, flat), np.tile([0, 0, w], (3, 1)), atol=1e-15)
    expect = w * np.array([0.0, math.sin(roll), math.cos(roll)])
    np.testing.assert_allclose(m.body_rate(t, flat), np.tile(expect, (3, 1)), atol=1e-12)
    # along a straight speed ramp: the force along the body's x axis is the acceleration
    ramp = Legs.build(0.5, [(20.0, 10.0, 0.0)], speed=2.0)
    f = ramp.environment(np.array([5.0]), flat)
    f_b = np.einsum("kji,kj->ki", np.asarray(dcm(f["euler"])), np.asarray(f["force"]))
    np.testing.assert_allclose(f_b[0], [8.0 / 20.0, 0.0, -g], atol=1e-12)


def test_the_turn_rate_is_the_derivative_of_the_attitude():
    """(dC/dt) C^T by a central difference of the attitude (slowing turn, climb)."""
    m = Legs.build(0.7, LEGS, **START)
    t, h = np.array([70.0, 100.0, 120.0]), 1e-4
    c = lambda tt: np.asarray(dcm(m.environment(tt, WGS84)["euler"]))  # noqa: E731
    w = np.einsum("kij,klj->kil", (c(t + h) - c(t - h)) / (2 * h), c(t))
    fd = np.stack([w[:, 2, 1], w[:, 0, 2], w[:, 1, 0]], -1)
    np.testing.assert_allclose(m.turn_rate(t, WGS84), fd, atol=1e-9)


def test_the_sampled_profile_converges_to_the_closed_form():
    """Trajectory.profile's force comes from differences of samples: its error against the
    closed form falls with the square of the sample spacing; position, velocity and attitude
    agree."""
    level = [leg[:3] for leg in LEGS[:4]]
    m = Legs.build(0.7, level, speed=3.0, heading=0.4)
    t = np.array([50.0, 75.0, 95.0])  # inside legs, away from their ends
    exact = m.sample(t, WGS84)
    errors = []
    for rate in (4.0, 8.0):
        s = Trajectory.profile(0.7, level, speed=3.0, heading=0.4, samples_per_second=rate)
        got = s.sample(t, WGS84)
        np.testing.assert_allclose(got["vel"], exact["vel"], atol=1e-12)
        np.testing.assert_allclose(got["euler"], exact["euler"], atol=1e-12)
        np.testing.assert_allclose(got["lat"], exact["lat"], atol=1e-10)
        errors.append(np.max(np.abs(got["force"] - exact["force"])))
    assert 3.6 < errors[0] / errors[1] < 4.4  # second order


@pytest.fixture(scope="module")
def drive_statistic():
    imu = sensors.IMUSpec.from_datasheet(
        gyro_bias="10 deg/h", accel_bias="1 mg", arw="0.1 deg/sqrt(h)"
    )
    gnss = aided.GNSSPosition(sigma=2.0, rate=1.0, outages=[(60.0, 90.0)])
    kw = dict(measurements=[gnss], initial=aided.InitialUncertainty(attitude=1e-2), duration=90.0)
    # a weaving turn, a climbing turn, a straight leg into the outage
    drive = Legs.build(
        0.7, [(30.0, 10.0, 0.3, 0.0, 0.2, 12.0), (30.0, None, 0.5, 20.0), (31.0, None, 0.0)]
    )
    return imu, kw, drive, aided.motion_statistic(imu, drive, **kw)


def test_the_statistic_is_the_aided_covariance(drive_statistic):
    imu, kw, drive, r95 = drive_statistic
    c = aided.aided_covariance(imu, drive, **kw)
    assert float(r95(drive)) == pytest.approx(c.r95[-1], rel=1e-12)
    # and the closed-form motion is the sampled one to what the samples' force is off by
    sampled = drive.to_trajectory(samples_per_second=20.0, earth=WGS84)
    assert aided.aided_covariance(imu, sampled, **kw).r95[-1] == pytest.approx(c.r95[-1], rel=1e-4)


def test_the_gradient_with_respect_to_the_legs_matches_finite_differences(drive_statistic):
    imu, kw, drive, r95 = drive_statistic
    grad = jax.grad(r95)(drive)

    def fd(base, field, j, h):
        def at(sign):
            leaf = getattr(base, field)
            moved = dataclasses.replace(base, **{field: leaf.at[j].add(sign * h)})
            return aided.aided_covariance(imu, moved, **kw).r95[-1]

        return (at(1) - at(-1)) / (2 * h)

    for field, j, h in (("turn", 0, 1e-4), ("turn", 1, 1e-4), ("end_speed", 0, 1e-3),
                        ("climb", 1, 1e-2), ("weave", 0, 1e-4), ("weave_period", 0, 1e-3)):  # fmt: skip
        d = float(getattr(grad, field)[j])
        assert d == pytest.approx(fd(drive, field, j, h), rel=2e-5, abs=1e-9), (field, j)
    # a duration moves a leg's end through the grid: the statistic is continuous in it, with
    # kinks where the end crosses a grid time (the roll-in changes steps); off the grid its
    # derivative is the central difference, on it the derivative from below
    off = dataclasses.replace(drive, duration=drive.duration.at[0].set(30.4))
    d = float(jax.grad(r95)(off).duration[0])
    assert d == pytest.approx(fd(off, "duration", 0, 1e-3), rel=2e-5)
    on = aided.aided_covariance(imu, drive, **kw).r95[-1]
    shorter = dataclasses.replace(drive, duration=drive.duration.at[0].add(-1e-5))
    below = (on - aided.aided_covariance(imu, shorter, **kw).r95[-1]) / 1e-5
    assert float(grad.duration[0]) == pytest.approx(below, rel=1e-3)
    assert abs(float(grad.turn[0])) > 0.1  # the turn before the outage matters
    # one derivative by forward mode is the reverse pass's
    value, (d,) = r95.value_and_partials(drive, [("turn", 0)])
    assert d == pytest.approx(float(grad.turn[0]), rel=1e-10)
    assert float(value) == pytest.approx(float(r95(drive)), rel=1e-13)
    assert abs(float(grad.weave[0])) > 0.1  # and so does the weave on it


def test_bad_motions_are_refused_with_the_argument_named(drive_statistic):
    imu, kw, drive, r95 = drive_statistic
    with pytest.raises(ValueError, match=r"legs\[1\] has duration"):
        Legs.build(0.7, [(10.0, 1.0, 0.0), (0.0, None, 0.0)])
    with pytest.raises(ValueError, match="latitude"):
        Legs.build(2.0, [(10.0, 1.0, 0.0)])
    with pytest.raises(ValueError, match="legs is empty"):
        Legs.build(0.7, [])
    with pytest.raises(ValueError, match=r"legs\[0\].*expected \(duration"):
        Legs.build(0.7, [(10.0, 1.0)])
    with pytest.raises(ValueError, match=r"legs\[0\] has weave 2.*within \+-pi/2"):
        Legs.build(0.7, [(10.0, 1.0, 0.0, 0.0, 2.0, 5.0)])
    with pytest.raises(ValueError, match=r"legs\[0\] has weave period 0.0 s"):
        Legs.build(0.7, [(10.0, 1.0, 0.0, 0.0, 0.1, 0.0)])
    with pytest.raises(ValueError, match="leave the motion"):
        drive.sample(np.array([95.0]))
    with pytest.raises(ValueError, match="a Legs of 3 legs"):
        r95(Legs.build(0.7, [(90.0, 10.0, 0.0)]))
    with pytest.raises(ValueError, match="cannot be differentiated"):
        aided.motion_statistic(imu, drive.to_trajectory(), **kw)
    with pytest.raises(ValueError, match="not on the grid"):
        aided.motion_statistic(imu, drive, time=10.5, **kw)


def test_the_rotation_vector_inverts_rodrigues_formula():
    rng = np.random.default_rng(7)
    axes = rng.normal(size=(6, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.array([0.0, 1e-9, 1e-5, 0.3, 2.0, 3.1])
    theta = axes * angles[:, None]
    k = np.zeros((6, 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axes[:, 2], axes[:, 1], -axes[:, 0]
    k -= np.swapaxes(k, 1, 2)
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    r = np.eye(3) + s * k + (1 - c) * k @ k  # Rodrigues
    np.testing.assert_allclose(np.asarray(rotation_vector(r)), theta, atol=1e-13)
    g = jax.jacfwd(lambda x: rotation_vector(x[None])[0])(np.eye(3))
    assert np.all(np.isfinite(np.asarray(g)))  # differentiable through theta = 0


def test_a_bank_entered_between_samples_counts_whole_at_any_sample_rate():
    """A gyro scale-factor error integrates to S times the angle rolled into a bank, however
    fast the roll: each step takes its mean turn rate (its rotation / dt), so sampled paths
    converge to the closed form at second order in the spacing, not by where samples fall
    (before, 10 Hz and 50 Hz samples of the same flight gave R95 0.6 % apart)."""
    imu = sensors.IMUSpec.from_datasheet(gyro_scale_factor="3000 ppm")
    kw = dict(initial=aided.InitialUncertainty(position=1.0), step=0.2, duration=60.0)
    flight = Legs.build(0.7, [(10.0, 30.0, 0.0), (20.0, None, math.pi), (30.0, None, 0.0)],
                        speed=30.0)  # fmt: skip
    exact = aided.aided_covariance(imu, flight, **kw).drms[-1]
    off = [
        abs(aided.aided_covariance(imu, flight.to_trajectory(rate, WGS84), **kw).drms[-1] - exact)
        for rate in (10.0, 50.0)
    ]
    assert off[1] < 1e-5 * exact and 15 < off[0] / off[1] < 35  # ~25 = (50 / 10)^2
