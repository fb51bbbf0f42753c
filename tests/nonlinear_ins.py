"""An independent reference for the linear error models: a nonlinear strapdown INS.

Spherical Earth, NED mechanisation, RK4: the INS integrates latitude, longitude, NED velocity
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
):
    """Returns times (n,) and the INS's (north, east) position error (n, 2) [m]."""
    ch, sh = math.cos(heading), math.sin(heading)
    c_true = np.array([[ch, -sh, 0.0], [sh, ch, 0.0], [0.0, 0.0, 1.0]])
    g_n = np.array([0.0, 0.0, gravity])

    def rates(lat, v):
        w_ie = rate * np.array([math.cos(lat), 0.0, -math.sin(lat)])
        rho = np.array([v[1] / radius, -v[0] / radius, -v[1] * math.tan(lat) / radius])
        return w_ie, rho

    def sensors(lat_true):
        """Biased IMU outputs on the true path (attitude fixed w.r.t. the local NED frame)."""
        w_ie, rho = rates(lat_true, v_true)
        f_n = np.cross(2 * w_ie + rho, v_true) - g_n
        return c_true.T @ f_n + nab_b, c_true.T @ (w_ie + rho) + eps_b

    def ins_rate(x, f_b, w_b):
        lat, v, c = x[0], x[2:5], x[5:].reshape(3, 3)
        w_ie, rho = rates(lat, v)
        dc = c @ _skew(w_b) - _skew(w_ie + rho) @ c
        dv = c @ f_b - np.cross(2 * w_ie + rho, v) + g_n
        dv[2] = 0.0  # altitude aided
        return np.concatenate([[v[0] / radius, v[1] / (radius * math.cos(lat))], dv, dc.ravel()])

    def true_rate(y):
        return np.array([v_true[0] / radius, v_true[1] / (radius * math.cos(y[0]))])

    x = np.concatenate([[lat0, 0.0], v_true, c_true.ravel()])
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
        out[k + 1] = [(x[0] - y[0]) * radius, (x[1] - y[1]) * radius * math.cos(y[0])]
    return np.arange(n + 1) * dt, out
