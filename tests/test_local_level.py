"""Physics checks of the 3D local-level model.

Independent references: a NumPy RK4 integration of the psi-angle equations written here,
the single-channel closed forms (reduction), eigen-frequencies derived by hand, the
long-term secular law and short-term Taylor laws."""

import math

import jax
import numpy as np
import pytest

from inspro import WGS84, Earth, compare_models, local_level, schuler, units
from inspro.local_level import INSErrors, Trajectory

R, G, OMEGA = WGS84.radius, WGS84.gravity, WGS84.rate
W0 = math.sqrt(G / R)
LAT = 45 * units.DEG
DEG_H = units.DEG_PER_HOUR


def e3(i, value):
    v = np.zeros(3)
    v[i] = value
    return v


def rel_err(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


# --- independent reference: RK4 of the psi-angle equations in NumPy --------------------------


def rk4_reference(errors: INSErrors, t_end, dt, lat, vel=None, heading=0.0, vertical_free=True):
    vel = np.zeros(3) if vel is None else vel
    r = R
    omega = OMEGA * np.array([math.cos(lat), 0.0, -math.sin(lat)])
    rho = np.array([vel[1] / r, -vel[0] / r, -vel[1] * math.tan(lat) / r])
    force = np.cross(2 * omega + rho, vel) - np.array([0.0, 0.0, G])
    ch, sh = math.cos(heading), math.sin(heading)
    c = np.array([[ch, -sh, 0.0], [sh, ch, 0.0], [0.0, 0.0, 1.0]])
    eps = c @ np.asarray(errors.gyro_bias)
    nab = c @ np.asarray(errors.accel_bias)

    def rhs(x):
        dr, dv, psi = x[0:3], x[3:6].copy(), x[6:9]
        if not vertical_free:  # altitude aided: true-frame dr_D = dv_D = 0
            dr = np.array([dr[0], dr[1], 0.0])
            dv[2] = (dr[0] * vel[0] + dr[1] * vel[1]) / r
        ddr = -np.cross(rho, dr) + dv
        ddv = (
            -np.cross(2 * omega + rho, dv)
            + np.cross(force, psi)
            + nab
            + (G / r) * np.array([-dr[0], -dr[1], 2 * dr[2]])
        )
        dpsi = -np.cross(omega + rho, psi) - eps
        out = np.concatenate([ddr, ddv, dpsi])
        if not vertical_free:
            out[[2, 5]] = 0.0
        return out

    x = np.concatenate(
        [np.asarray(errors.position0), np.asarray(errors.velocity0), np.asarray(errors.attitude0)]
    )
    n = round(t_end / dt)
    out = [x[:3].copy()]
    for _ in range(n):
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * dt * k1)
        k3 = rhs(x + 0.5 * dt * k2)
        k4 = rhs(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x[:3].copy())
    return np.arange(n + 1) * dt, np.array(out)


ALL = INSErrors(
    gyro_bias=np.array([0.01, -0.02, 0.015]) * DEG_H,
    accel_bias=np.array([40.0, -30.0, 20.0]) * units.MICRO_G,
    attitude0=np.array([5.0, -8.0, 60.0]) * units.ARCSEC,
    velocity0=np.array([0.05, -0.03, 0.0]),
)


def test_matches_independent_rk4_stationary():
    t, ref = rk4_reference(ALL, 2 * units.HOUR, 1.0, LAT, vertical_free=True)
    num = local_level.propagate(ALL, t[::60], LAT, vertical="free").position
    assert rel_err(num, ref[::60]) < 1e-8


def test_matches_independent_rk4_cruise_east():
    vel = np.array([0.0, 250.0, 0.0])
    t, ref = rk4_reference(
        ALL, 1 * units.HOUR, 1.0, LAT, vel=vel, heading=math.pi / 2, vertical_free=False
    )
    traj = Trajectory.constant_velocity(
        LAT, speed=250.0, track=math.pi / 2, duration=1 * units.HOUR
    )
    assert traj.constant
    num = local_level.propagate(ALL, t[::30], traj, vertical="none").position
    assert rel_err(num[:, :2], ref[::30, :2]) < 1e-8


# --- eigen-structure ------------------------------------------------------------------------


@pytest.mark.parametrize("lat_deg", [10.0, 45.0, 70.0])
def test_schuler_foucault_and_earth_periods(lat_deg):
    lat = math.radians(lat_deg)
    m = local_level.modes(lat)
    wf = OMEGA * math.sin(lat)
    ws = math.sqrt(W0**2 + wf**2)
    expected = sorted([2 * math.pi / (ws + wf), 2 * math.pi / (ws - wf), 2 * math.pi / OMEGA])
    assert np.allclose(m.periods, expected, rtol=1e-9)
    assert m.earth_period == pytest.approx(2 * math.pi / OMEGA, rel=1e-12)
    assert m.foucault_period == pytest.approx(2 * math.pi / wf, rel=1e-12)


def test_vertical_channel_modes():
    no_rate = Earth(rate=0.0)
    free = local_level.modes(LAT, vertical="free", earth=no_rate)
    assert np.allclose(free.time_constants, math.sqrt(R / (2 * G)), rtol=1e-9)
    real = free.eigenvalues[np.abs(free.eigenvalues.imag) < 1e-12].real
    assert np.isclose(real.max(), math.sqrt(2 * G / R), rtol=1e-9)  # the unstable root
    # with Earth rate the Coriolis coupling to the east channel moves it by ~0.1 %
    assert np.allclose(
        local_level.modes(LAT, vertical="free").time_constants, math.sqrt(R / (2 * G)), rtol=1e-2
    )
    tau = 120.0
    baro = local_level.modes(LAT, vertical="baro", baro_time_constant=tau, earth=no_rate)
    poles = baro.eigenvalues[np.abs(baro.eigenvalues + 1 / tau) < 0.2 / tau]
    assert poles.size == 3
    assert np.allclose(poles, -1 / tau, rtol=1e-4)  # a triple root: numerically ~eps^(1/3)
    assert np.max(baro.eigenvalues.real) <= 1e-12  # the loop is stable


def test_moving_vehicle_shifts_the_schuler_pair():
    v_e = 250.0
    m = local_level.modes(LAT, velocity=(0.0, v_e, 0.0))
    # Horizontal block written out by hand: r' = -rho_D k x r + v,
    # v' = -(2 W_D + rho_D) k x v - w0^2 r + (altitude-aided term) (2 W_N + rho_N) v_E / R dr_E e_E
    wd, rd = -OMEGA * math.sin(LAT), -v_e * math.tan(LAT) / R
    wn, rn = OMEGA * math.cos(LAT), v_e / R
    a = np.zeros((4, 4))  # (dr_N, dr_E, dv_N, dv_E)
    a[0, 1], a[1, 0] = rd, -rd
    a[0, 2] = a[1, 3] = 1.0
    a[2, 3], a[3, 2] = 2 * wd + rd, -(2 * wd + rd)
    a[2, 0] = a[3, 1] = -(W0**2)
    a[3, 1] += (2 * wn + rn) * v_e / R
    lam = np.linalg.eigvals(a)
    pair = np.sort(2 * math.pi / np.abs(lam[lam.imag > 0].imag))
    w_in = OMEGA * np.array([math.cos(LAT), 0, -math.sin(LAT)]) + np.array([rn, 0, rd])
    earth_mode = 2 * math.pi / np.linalg.norm(w_in)
    assert np.allclose(m.periods, sorted([*pair, earth_mode]), rtol=1e-9)
    # the isotropic estimate: |omega| = sqrt(w0^2 + W_D^2) +- |W_D + rho_D| (Foucault rate
    # plus the transport rate's vertical part), good to the v^2 / (g R) anisotropy
    ws = math.sqrt(W0**2 + wd**2)
    approx = sorted([2 * math.pi / (ws + abs(wd + rd)), 2 * math.pi / (ws - abs(wd + rd))])
    assert np.allclose(pair, approx, rtol=3e-3)
    assert np.allclose(m.schuler_periods, approx, rtol=1e-12)
    still = local_level.modes(LAT)
    assert m.periods[1] - m.periods[0] > still.periods[1] - still.periods[0]  # wider split


# --- reduction to the single channel ----------------------------------------------------------


def test_reduces_to_single_channel_without_earth_rate():
    earth = Earth(rate=0.0)
    t = np.arange(0.0, 24 * units.HOUR + 1, 60.0)
    for source, value in [("psi0", 1e-5), ("eps_a", 5e-4), ("eps_g", 5e-8), ("v0", 0.1)]:
        ce = schuler.ChannelErrors(**{source: value})
        x1 = schuler.closed_form(ce, t, LAT, earth).position
        x3 = local_level.propagate(local_level.to_ins_errors(ce), t, LAT, earth=earth).position
        assert rel_err(x3[:, 0], x1) < 1e-9, source
        assert np.max(np.abs(x3[:, 1])) < 1e-9 * np.max(np.abs(x1)), source


# --- growth laws ----------------------------------------------------------------------------

_C = OMEGA * math.cos(LAT)


@pytest.mark.parametrize(
    ("errors", "axis", "law"),
    [
        (
            INSErrors(attitude0=e3(1, 1e-4)),
            0,
            lambda t: G * 1e-4 * t**2 / 2 * (1 - (W0 * t) ** 2 / 12),
        ),
        (
            INSErrors(accel_bias=e3(0, 1e-3)),
            0,
            lambda t: 1e-3 * t**2 / 2 * (1 - (W0 * t) ** 2 / 12),
        ),
        (INSErrors(gyro_bias=e3(1, 1e-7)), 0, lambda t: -G * 1e-7 * t**3 / 6),
        (INSErrors(attitude0=e3(2, 1e-3)), 0, lambda t: G * _C * 1e-3 * t**3 / 6),
        (INSErrors(gyro_bias=e3(2, 1e-6)), 0, lambda t: -G * _C * 1e-6 * t**4 / 24),
    ],
    ids=["tilt", "accel", "level-gyro", "azimuth-error", "azimuth-gyro"],
)
def test_short_term_growth_laws_at_300_s(errors, axis, law):
    """Within 1 % at t = 300 s. The tilt and accelerometer laws g psi t^2/2, nabla t^2/2 carry
    their first Schuler correction (1 - (w0 t)^2 / 12): without it they are 1.15 % high at
    300 s by the loop's own arithmetic (w0 t = 0.37), not by any modelling error."""
    t = np.array([300.0])
    x = np.asarray(local_level.propagate(errors, t, LAT).position)[0, axis]
    assert x == pytest.approx(float(law(t)[0]), rel=1e-2)


def test_leading_order_laws_at_250_s():
    t = np.array([250.0])
    x = np.asarray(local_level.propagate(INSErrors(attitude0=e3(1, 1e-4)), t, LAT).position)[0, 0]
    assert x == pytest.approx(G * 1e-4 * 250.0**2 / 2, rel=1e-2)


def _secular_slope(t, x, lat):
    """Least-squares slope with the model's known oscillation frequencies in the basis."""
    wf = OMEGA * math.sin(lat)
    ws = math.sqrt(W0**2 + wf**2)
    cols = [np.ones_like(t), t]
    for w in (OMEGA, ws + wf, ws - wf):
        cols += [np.cos(w * t), np.sin(w * t)]
    coef, *_ = np.linalg.lstsq(np.stack(cols, 1), x, rcond=None)
    return coef[1]


@pytest.mark.parametrize("lat_deg", [30.0, 60.0])
def test_long_term_secular_east_error(lat_deg):
    lat = math.radians(lat_deg)
    t = np.arange(0.0, 48 * units.HOUR + 1, 120.0)
    eps = 0.01 * DEG_H
    batch = INSErrors(gyro_bias=np.array([[eps, 0, 0], [0, 0, eps], [0, eps, 0]]))
    pos = np.asarray(local_level.propagate(batch, t, lat).position)
    law = {0: R * eps * math.cos(lat) * math.cos(lat), 1: -R * eps * math.sin(lat) * math.cos(lat)}
    for i in (0, 1):  # north and down gyro: secular east error
        assert _secular_slope(t, pos[i, :, 1], lat) == pytest.approx(law[i], rel=1e-2)
    # east gyro: bounded (no secular part; amplitude of the order R eps / Omega)
    for axis in (0, 1):
        assert abs(_secular_slope(t, pos[2, :, axis], lat)) < 1e-3 * abs(law[0])
    assert np.max(np.abs(pos[2, :, :2])) < 3 * R * eps / OMEGA


def test_east_gyro_single_channel_linear_but_3d_bounded():
    t = np.arange(0.0, 48 * units.HOUR + 1, 600.0)
    cmp_ = compare_models(schuler.ChannelErrors(eps_g=0.01 * DEG_H), t, LAT, fraction=0.1)
    x1, x3 = cmp_.single["eps_g"], cmp_.full["eps_g"][:, 0]
    assert x1[-1] > 3 * np.max(np.abs(x3))  # linear vs bounded
    # percent level after 1 h, tens of percent after 4-8 h
    k1, k8 = np.searchsorted(t, 3600.0), np.searchsorted(t, 8 * 3600.0)
    assert abs(x3[k1] - x1[k1]) < 0.05 * abs(x1[k1])
    assert abs(x3[k8] - x1[k8]) > 0.1 * abs(x1[k8])
    assert 3600.0 < cmp_.divergence_time["eps_g"] < 8 * 3600.0


def test_the_single_channels_stated_range_is_the_3d_models_verdict():
    """What the docs and the CLI note say (SINGLE_CHANNEL_VALID, the physics page): within
    10 % of the 3D model for 2 h at 45 deg (the initial tilt parts first, at 2.0-2.2 h;
    every source by 4.9 h), within 1 % for the first 0.6 h."""
    from inspro.local_level.analysis import SINGLE_CHANNEL_VALID

    t = np.arange(0.0, 6 * units.HOUR + 1, 60.0)
    errors = schuler.ChannelErrors(eps_a=1e-3, eps_g=0.01 * DEG_H, eps_gz=0.01 * DEG_H,
                                   psi0=1e-5, v0=0.1)  # fmt: skip
    ten = compare_models(errors, t, LAT, fraction=0.1).divergence_time
    one = compare_models(errors, t, LAT, fraction=0.01).divergence_time
    assert SINGLE_CHANNEL_VALID == 2 * units.HOUR
    assert 2.0 * units.HOUR <= min(ten.values()) <= 2.2 * units.HOUR, ten
    assert min(ten, key=ten.get) == "psi0" and max(ten.values()) <= 4.9 * units.HOUR
    assert 0.6 * units.HOUR <= min(one.values()) <= 0.8 * units.HOUR, one


# --- trajectories ---------------------------------------------------------------------------


def test_piecewise_trajectory_equals_constant_velocity_where_they_coincide():
    speed, leg = 250.0, 3600.0
    straight = Trajectory.constant_velocity(LAT, speed=speed, track=math.pi / 2, duration=leg)
    turning = Trajectory.legs(
        LAT,
        [(leg, math.pi / 2, 0.0), (600.0, 0.0, math.radians(3.0)), (1800.0, 0.0, 0.0)],
        speed=speed,
    )
    assert not turning.constant
    t = np.arange(60.0, leg - 300.0, 60.0)  # the first leg, away from the turn
    a = local_level.propagate(ALL, t, straight).position
    b = local_level.propagate(ALL, t, turning).position
    assert rel_err(b, a) < 1e-9


def test_step_size_convergence_on_a_turning_trajectory():
    traj = Trajectory.legs(
        LAT,
        [(1200.0, 0.0, 0.0), (1200.0, 0.0, math.radians(1.5)), (1200.0, 0.0, 0.0)],
        speed=200.0,
        samples_per_second=2.0,
    )
    end = traj.duration
    ref = np.asarray(local_level.propagate(ALL, np.arange(0.5, end + 0.01, 0.5), traj).position[-1])
    errs = []
    for step in (120.0, 60.0, 30.0):
        x = np.asarray(
            local_level.propagate(ALL, np.arange(step, end + 0.01, step), traj).position[-1]
        )
        errs.append(np.linalg.norm(x - ref))
    assert errs[0] > errs[1] > errs[2]
    assert errs[0] / errs[1] > 3.0 and errs[1] / errs[2] > 3.0  # second order


# --- alignment, sensitivities, conversions --------------------------------------------------


def test_self_alignment_levels_out_the_accelerometer_and_gyrocompasses():
    e = INSErrors(
        accel_bias=np.array([50.0, 30.0, 0.0]) * units.MICRO_G, gyro_bias=e3(1, 0.01 * DEG_H)
    )
    aligned = local_level.align(e, LAT)
    phi = np.asarray(aligned.attitude0)
    assert phi[0] == pytest.approx(30e-6 * units.G0 / G)
    assert phi[1] == pytest.approx(-50e-6 * units.G0 / G)
    assert phi[2] == pytest.approx(0.01 * DEG_H / (OMEGA * math.cos(LAT)) - math.tan(LAT) * phi[0])
    t = np.array([300.0])
    acc_only = INSErrors(accel_bias=np.asarray(e.accel_bias))
    raw = np.asarray(local_level.propagate(acc_only, t, LAT).position)
    lev = np.asarray(local_level.propagate(acc_only, t, LAT, alignment="self").position)
    assert np.linalg.norm(lev) < 0.01 * np.linalg.norm(raw)


def test_sensitivity_linearity_and_finite_differences():
    t = np.arange(0.0, 6 * units.HOUR + 1, 600.0)
    sens = local_level.sensitivity(t, LAT, vertical="free")
    pos = np.asarray(local_level.propagate(ALL, t, LAT, vertical="free").position)
    lin = sum(
        np.einsum("tij,j->ti", np.asarray(getattr(sens, f)), np.asarray(getattr(ALL, f)))
        for f in ("gyro_bias", "accel_bias", "attitude0", "velocity0", "position0")
    )
    assert rel_err(lin, pos) < 1e-9
    d_lat = np.asarray(local_level.latitude_sensitivity(ALL, t, LAT))
    h = 1e-5
    fd = (
        np.asarray(local_level.propagate(ALL, t, LAT + h).position)
        - np.asarray(local_level.propagate(ALL, t, LAT - h).position)
    ) / (2 * h)
    assert rel_err(d_lat, fd) < 1e-5
    d_head = np.asarray(local_level.heading_sensitivity(ALL, t, LAT, heading=0.3))
    fdh = (
        np.asarray(local_level.propagate(ALL, t, LAT, attitude=(0, 0, 0.3 + h)).position)
        - np.asarray(local_level.propagate(ALL, t, LAT, attitude=(0, 0, 0.3 - h)).position)
    ) / (2 * h)
    assert rel_err(d_head, fdh) < 1e-5


def test_euler_errors_against_direct_dcm_perturbation():
    rng = np.random.default_rng(3)
    euler = np.array([0.2, -0.1, 2.0])
    phi = rng.normal(0, 1e-6, 3)
    c = np.asarray(local_level.dcm(euler))
    skew = np.array([[0, -phi[2], phi[1]], [phi[2], 0, -phi[0]], [-phi[1], phi[0], 0]])
    c2 = (np.eye(3) - skew) @ c

    def euler_of(m):
        return np.array(
            [math.atan2(m[2, 1], m[2, 2]), -math.asin(m[2, 0]), math.atan2(m[1, 0], m[0, 0])]
        )

    direct = euler_of(c2) - euler_of(c)
    assert np.allclose(
        np.asarray(local_level.euler_errors(phi, euler)), direct, rtol=1e-4, atol=1e-13
    )


def test_batched_and_vmapped_errors_agree():
    rng = np.random.default_rng(5)
    n = 64
    batch = INSErrors(
        gyro_bias=rng.normal(0, 1e-7, (n, 3)),
        accel_bias=rng.normal(0, 1e-4, (n, 3)),
        attitude0=np.zeros((n, 3)),
        velocity0=np.zeros((n, 3)),
        position0=np.zeros((n, 3)),
        baro_bias=np.zeros(n),
    )
    t = np.arange(0.0, 3600.0 + 1, 300.0)
    native = local_level.propagate(batch, t, LAT).position
    vm = jax.vmap(lambda e: local_level.propagate(e, t, LAT).position)(batch)
    assert native.shape == vm.shape == (n, t.size, 3)
    assert rel_err(vm, native) < 1e-12


def test_baro_loop_bounds_the_vertical_error():
    t = np.arange(0.0, 4 * units.HOUR + 1, 60.0)
    e = INSErrors(accel_bias=e3(2, 100 * units.MICRO_G))
    free = np.asarray(local_level.propagate(e, t, LAT, vertical="free").position)[:, 2]
    baro = np.asarray(
        local_level.propagate(e, t, LAT, vertical="baro", baro_time_constant=100.0).position
    )[:, 2]
    assert np.max(np.abs(free)) > 1e6  # exponential divergence, time constant ~570 s
    # the third-order loop rejects a constant accel bias: a transient of order nabla tau^2,
    # then zero steady-state error
    scale = 100 * units.MICRO_G * 100.0**2
    assert np.max(np.abs(baro)) < scale
    assert abs(baro[-1]) < 1e-3 * scale
    b = local_level.propagate(INSErrors(baro_bias=10.0), t, LAT, vertical="baro").position
    assert float(b[-1, 2]) == pytest.approx(-10.0, rel=1e-3)  # follows the barometer's error


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (
            lambda: local_level.propagate(INSErrors(), [0.0, 1.0], LAT, vertical="up"),
            r"vertical='up'; expected one of none",
        ),
        (
            lambda: local_level.propagate(INSErrors(gyro_bias=np.zeros(2)), [0.0, 1.0], LAT),
            r"errors.gyro_bias must have a last axis of length 3",
        ),
        (
            lambda: local_level.propagate(INSErrors(), [0.0, 1.0], 2.0),
            r"latitude=2.0 rad .* outside \[-90, 90\] deg",
        ),
        (
            lambda: local_level.propagate(
                INSErrors(accel_bias=np.array([np.nan, 0, 0])), [0.0, 1.0], LAT
            ),
            r"errors.accel_bias=.* must be finite",
        ),
        (
            lambda: local_level.propagate({"a": 1}, [0.0, 1.0], LAT),
            r"errors must be an inspro.local_level.INSErrors",
        ),
        (
            lambda: local_level.propagate(
                INSErrors(),
                [0.0, 5000.0],
                Trajectory.constant_velocity(LAT, speed=10.0, duration=100.0),
            ),
            r"go beyond the trajectory's end",
        ),
        (
            lambda: Trajectory(
                np.array([0.0, 1.0]),
                np.zeros(2),
                np.zeros(2),
                np.zeros(2),
                np.zeros((2, 2)),
                np.zeros((2, 3)),
            ),
            r"trajectory velocity must have shape \(2, 3\)",
        ),
        (lambda: local_level.align(INSErrors(), math.pi / 2), r"impossible at the poles"),
        (
            lambda: local_level.propagate(INSErrors(), [0.0, 1.0], LAT, alignment="best"),
            r"alignment='best'",
        ),
    ],
)
def test_bad_inputs(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.mark.parametrize(
    ("speed", "track_deg"),
    [(0.0, 0.0), (250.0, 90.0), (200.0, 30.0)],
    ids=["stationary", "east-250", "north-east-200"],
)
def test_matches_a_nonlinear_strapdown_ins(speed, track_deg):
    """The linear model against a nonlinear mechanisation with biased sensors (2 h). Before
    the altitude-aided coupling dv_D = (dr . v) / r was kept, the moving cases were off by
    0.6 % (250 m/s) and 1.6 % (500 m/s); the linearisation error is ~1e-4."""
    from nonlinear_ins import mechanize

    eps = np.array([0.01, 0.005, -0.008]) * DEG_H
    nab = np.array([30.0, -20.0, 10.0]) * units.MICRO_G
    trk = math.radians(track_deg)
    vel = np.array([speed * math.cos(trk), speed * math.sin(trk), 0.0])
    t, x = mechanize(LAT, vel, trk, eps, nab, 2 * units.HOUR, 2.0)
    where = (
        Trajectory.constant_velocity(LAT, speed=speed, track=trk, duration=2 * units.HOUR)
        if speed
        else LAT
    )
    lin = np.asarray(
        local_level.propagate(
            INSErrors(gyro_bias=eps, accel_bias=nab), t[::30], where, attitude=(0, 0, trk)
        ).position
    )
    assert rel_err(lin[:, :2], x[::30]) < 1e-3


def test_both_models_name_their_answers_alike():
    """growth takes a source name or an errors object in both models; both drift tables
    share error / max_error / total_error; both results have a horizontal error."""
    from inspro import schuler

    lat = 45 * units.DEG
    e = schuler.ChannelErrors(eps_g=0.01 * units.DEG_PER_HOUR)
    assert schuler.growth("eps_g", lat) == schuler.growth(e, lat)  # linear in 1-D
    assert local_level.growth("eps_g", lat) == local_level.growth(local_level.to_ins_errors(e), lat)
    assert local_level.growth_kinds(lat)["eps_g"].label == "bounded"  # bounded in 3D
    assert schuler.growth_kinds(lat)["eps_g"].label == "linear"
    both = schuler.ChannelErrors(eps_g=0.01 * units.DEG_PER_HOUR, eps_gz=0.01 * units.DEG_PER_HOUR)
    assert schuler.growth(both, lat).label == "quadratic"  # the azimuth gyro dominates
    t1 = schuler.drift_table(e, 2 * units.HOUR, lat, step=60.0)
    t3 = local_level.drift_table(e, 2 * units.HOUR, lat, step=60.0)
    for t in (t1, t3):
        assert t.error.shape == (1, len(t.marks)) and t.max_error.shape == (1,)
        assert t.total_error.shape == (len(t.marks),) and t.total_max_error > 0
    # at short times the two models agree (the single channel's range of validity)
    assert t3.error[0, 0] == pytest.approx(abs(t1.error[0, 0]), rel=2e-3)
    s1 = schuler.propagate(e, t1.marks, lat)
    assert np.allclose(s1.horizontal, np.abs(s1.position))
