"""An independent reference for the linear error models: a nonlinear strapdown INS.

Spherical Earth (or the WGS84 ellipsoid with normal gravity), NED mechanisation, RK4: the INS integrates latitude, longitude, NED velocity
and the body-to-NED DCM from biased sensors, alongside the true straight constant-velocity,
constant-altitude path whose ideal sensor outputs it perturbs. The vertical channel is held at
the truth (an altitude aid), as in the linear model's ``vertical="none"``. Position errors are
read as (dL R, dlon R cos L). With small sensor errors the difference to the linear model is
the linearisation error only.
"""

import math

import numpy as np


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _rotation(mu):
    """Rodrigues: the rotation matrix exp([mu x])."""
    mu = np.asarray(mu, dtype=float)
    angle = float(np.linalg.norm(mu))
    if angle == 0.0:
        return np.eye(3)
    k = _skew(mu / angle)
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def mechanize(
    lat0,
    v_true,
    heading,
    eps_b,
    nab_b,
    duration,
    dt,
    *,
    radius=6378137.0,
    gravity=9.80665,
    rate=7.292115e-5,
    flattening=None,
    mounting=None,
):
    """Returns times (n,) and the INS's (north, east) position error (n, 2) [m].

    ``mounting``: a rotation vector mu [rad] of the IMU's axes from the vehicle's (the IMU
    frame is the vehicle's turned by the exact rotation exp([mu x])); the sensors report in
    the IMU's axes and the INS, which takes them for the vehicle's, starts from the vehicle's
    true attitude.

    ``flattening``: an ellipsoid of semi-major axis ``radius`` instead of the sphere, with
    the WGS84 normal gravity at each latitude, in the closed forms R_N = a^2 b^2 / W^3, R_E =
    a^2 / W, W = sqrt(a^2 cos^2 L + b^2 sin^2 L) and gamma = (a gamma_e cos^2 L + b gamma_p
    sin^2 L) / W (Somigliana's own form; written here apart from inspro's)."""
    ch, sh = math.cos(heading), math.sin(heading)
    c_body = np.array([[ch, -sh, 0.0], [sh, ch, 0.0], [0.0, 0.0, 1.0]])
    c_true = c_body @ _rotation(mounting) if mounting is not None else c_body

    def geometry(lat):
        """(R_N, R_E, g) at latitude ``lat``."""
        if flattening is None:
            return radius, radius, gravity
        a, b = radius, radius * (1 - flattening)
        w = math.sqrt((a * math.cos(lat)) ** 2 + (b * math.sin(lat)) ** 2)
        g = (a * 9.7803253359 * math.cos(lat) ** 2 + b * 9.8321849378 * math.sin(lat) ** 2) / w
        return a * a * b * b / w**3, a * a / w, g

    def rates(lat, v):
        rn, re, _ = geometry(lat)
        w_ie = rate * np.array([math.cos(lat), 0.0, -math.sin(lat)])
        rho = np.array([v[1] / re, -v[0] / rn, -v[1] * math.tan(lat) / re])
        return w_ie, rho

    def sensors(lat_true):
        """Biased IMU outputs on the true path (attitude fixed w.r.t. the local NED frame)."""
        w_ie, rho = rates(lat_true, v_true)
        g_n = np.array([0.0, 0.0, geometry(lat_true)[2]])
        f_n = np.cross(2 * w_ie + rho, v_true) - g_n
        return c_true.T @ f_n + nab_b, c_true.T @ (w_ie + rho) + eps_b

    def ins_rate(x, f_b, w_b):
        lat, v, c = x[0], x[2:5], x[5:].reshape(3, 3)
        rn, re, g = geometry(lat)
        w_ie, rho = rates(lat, v)
        dc = c @ _skew(w_b) - _skew(w_ie + rho) @ c
        dv = c @ f_b - np.cross(2 * w_ie + rho, v) + np.array([0.0, 0.0, g])
        dv[2] = 0.0  # altitude aided
        return np.concatenate([[v[0] / rn, v[1] / (re * math.cos(lat))], dv, dc.ravel()])

    def true_rate(y):
        rn, re, _ = geometry(y[0])
        return np.array([v_true[0] / rn, v_true[1] / (re * math.cos(y[0]))])

    x = np.concatenate([[lat0, 0.0], v_true, c_body.ravel()])
    y = np.array([lat0, 0.0])
    n = round(duration / dt)
    out = np.zeros((n + 1, 2))
    for k in range(n):
        y2 = y + 0.5 * dt * true_rate(y)
        y4 = y + dt * true_rate(y2)
        s1, s2, s4 = sensors(y[0]), sensors(y2[0]), sensors(y4[0])
        k1 = ins_rate(x, *s1)
        k2 = ins_rate(x + 0.5 * dt * k1, *s2)
        k3 = ins_rate(x + 0.5 * dt * k2, *s2)
        k4 = ins_rate(x + dt * k3, *s4)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ky1 = true_rate(y)
        ky2 = true_rate(y + 0.5 * dt * ky1)
        ky3 = true_rate(y + 0.5 * dt * ky2)
        ky4 = true_rate(y + dt * ky3)
        y = y + dt / 6 * (ky1 + 2 * ky2 + 2 * ky3 + ky4)
        rn, re, _ = geometry(y[0])
        out[k + 1] = [(x[0] - y[0]) * rn, (x[1] - y[1]) * re * math.cos(y[0])]
    return np.arange(n + 1) * dt, out
