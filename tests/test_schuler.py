"""Physics checks of the single-channel Schuler model.

References used here come from outside the code under test: the state equations themselves
(the closed forms must satisfy them), SciPy's matrix exponential of the SI system, the
eigenvalues of the system matrix, short-term Taylor laws and linearity.
"""

import dataclasses
import math
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from jax.test_util import check_grads

from inspro import WGS84, Earth, schuler, units
from inspro.schuler import SOURCES, ChannelErrors

R, G, OMEGA = WGS84.radius, WGS84.gravity, WGS84.rate
W0 = math.sqrt(G / R)
DAY = 86400.0

# A typical navigation-grade magnitude for each source (SI).
TYPICAL = {
    "psi0": 10 * units.ARCSEC,
    "eps_a": 50 * units.MICRO_G,
    "eps_g": 0.01 * units.DEG_PER_HOUR,
    "eps_gz": 0.01 * units.DEG_PER_HOUR,
    "v0": 0.1,
    "psi_z0": 1 * units.ARCMIN,
}
FIELDS = ("position", "velocity", "tilt", "azimuth")


def one_source_each() -> ChannelErrors:
    """Batch of 6: row i has only source i, at its typical value."""
    return ChannelErrors(
        **{s: np.where(np.arange(6) == i, TYPICAL[s], 0.0) for i, s in enumerate(SOURCES)}
    )


def rel_err(a, b):
    a, b = np.asarray(a), np.asarray(b)
    scale = np.max(np.abs(b), axis=-1, keepdims=True)
    scale = np.where(scale == 0, 1.0, scale)
    return np.max(np.abs(a - b) / scale)


# --- closed form vs exact integrator --------------------------------------------------------


@pytest.mark.parametrize("step", [1.0, 60.0, 600.0])
def test_propagate_matches_closed_form_over_24h(step):
    t = np.arange(0.0, DAY + step / 2, step)
    errors = one_source_each()
    for lat_deg in (0.0, 45.0, 80.0):
        lat = math.radians(lat_deg)
        num = schuler.propagate(errors, t, lat)
        ref = schuler.closed_form(errors, t, lat)
        for f in FIELDS:
            assert rel_err(getattr(num, f), getattr(ref, f)) < 1e-9, (step, lat_deg, f)


def test_closed_form_satisfies_the_state_equations():
    """x' = A x + B u with the SI matrices, and the initial conditions, for every source."""
    lat = math.radians(37.0)
    a, b = (np.asarray(m) for m in schuler.system_matrices(lat))
    t = np.linspace(0.0, 6 * units.HOUR, 97)
    for i, s in enumerate(SOURCES):
        e = ChannelErrors(**{s: TYPICAL[s]})

        def state(tt, e=e):
            st_ = schuler.closed_form(e, tt, lat)
            return jnp.stack([st_.position, st_.velocity, st_.tilt, st_.azimuth])

        x = np.asarray(jax.vmap(state)(t))
        xdot = np.asarray(jax.vmap(jax.jacfwd(state))(t))
        u = np.array([e.eps_a, e.eps_g, e.eps_gz], dtype=float)
        rhs = x @ a.T + b @ u
        scale = np.max(np.abs(xdot), axis=0) + 1e-300
        assert np.max(np.abs(xdot - rhs) / scale) < 1e-9, s
        x0 = np.array([0.0, e.v0, e.psi0, e.psi_z0])
        assert np.allclose(x[0], x0, atol=1e-15, rtol=0), s
        assert i >= 0


def test_propagate_matches_scipy_matrix_exponential_reference():
    """Independent discretisation: SciPy expm of the SI augmented system [[A, B], [0, 0]]."""
    lat = math.radians(60.0)
    a, b = (np.asarray(m) for m in schuler.system_matrices(lat))
    aug = np.zeros((7, 7))
    aug[:4, :4], aug[:4, 4:] = a, b
    t = np.array([0.0, 7.0, 300.0, 2500.0, 9000.0, 40000.0])
    e = ChannelErrors(**TYPICAL)
    z0 = np.array([0, e.v0, e.psi0, e.psi_z0, e.eps_a, e.eps_g, e.eps_gz])
    ref = np.array([scipy.linalg.expm(aug * tk) @ z0 for tk in t])
    num = schuler.propagate(e, t, lat)
    for k, f in enumerate(FIELDS):
        assert rel_err(getattr(num, f), ref[:, k]) < 1e-8, f


def test_non_uniform_grid_and_late_start():
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(100.0, 30000.0, 50))
    errors = one_source_each()
    lat = math.radians(-33.0)
    num, ref = schuler.propagate(errors, t, lat), schuler.closed_form(errors, t, lat)
    for f in FIELDS:
        assert rel_err(getattr(num, f), getattr(ref, f)) < 1e-9, f
    late = np.arange(3600.0, 7200.0 + 1, 60.0)  # uniform, starting after 0
    num, ref = schuler.propagate(errors, late, lat), schuler.closed_form(errors, late, lat)
    assert rel_err(num.position, ref.position) < 1e-9


def test_scalar_time():
    e = ChannelErrors(eps_g=TYPICAL["eps_g"])
    s = schuler.propagate(e, 5000.0, 0.3)
    assert np.shape(s.position) == ()
    assert float(s.position) == pytest.approx(
        R * e.eps_g * (5000.0 - math.sin(W0 * 5000.0) / W0), rel=1e-10
    )


def test_step_independence():
    """Exact discretisation: a 600 s grid gives the 1 s grid's numbers at the common times."""
    e = ChannelErrors(**TYPICAL)
    fine = schuler.propagate(e, np.arange(0.0, DAY + 0.5, 1.0), 0.7)
    coarse = schuler.propagate(e, np.arange(0.0, DAY + 1, 600.0), 0.7)
    assert rel_err(coarse.position, np.asarray(fine.position)[::600]) < 1e-9


# --- physics laws ---------------------------------------------------------------------------


def test_schuler_eigen_period():
    a, _ = schuler.system_matrices(math.radians(45.0))
    lam = np.linalg.eigvals(np.asarray(a))
    osc = lam[np.abs(lam) > 1e-6]
    assert np.allclose(osc.real, 0.0, atol=1e-12)
    period = 2 * math.pi / np.max(np.abs(osc.imag))
    assert period == pytest.approx(2 * math.pi * math.sqrt(R / G), rel=1e-9)
    assert 84.3 * 60 < period < 84.5 * 60


def test_tilt_oscillates_with_the_schuler_period():
    """Zero crossings of the psi0 tilt response are half a Schuler period apart."""
    t = np.arange(0.0, 8 * units.HOUR, 1.0)
    tilt = np.asarray(schuler.propagate(ChannelErrors(psi0=1e-4), t, 0.5).tilt)
    k = np.flatnonzero(np.sign(tilt[:-1]) != np.sign(tilt[1:]))
    crossings = t[k] - tilt[k] / (tilt[k + 1] - tilt[k]) * (t[k + 1] - t[k])
    half_periods = np.diff(crossings)
    assert np.allclose(half_periods, WGS84.schuler_period / 2, rtol=1e-6)


@pytest.mark.parametrize(
    ("source", "law"),
    [
        ("psi0", lambda e, t, c: G * e * t**2 / 2),
        ("eps_a", lambda e, t, c: e * t**2 / 2),
        ("eps_g", lambda e, t, c: G * e * t**3 / 6),
        ("psi_z0", lambda e, t, c: G * c * e * t**3 / 6),
        ("eps_gz", lambda e, t, c: G * c * e * t**4 / 24),
        ("v0", lambda e, t, c: e * t),
    ],
)
def test_short_term_growth_laws(source, law):
    """For t << 84 min the loop has no time to act: open-loop Taylor laws within 0.1 %."""
    lat = math.radians(45.0)
    c = OMEGA * math.cos(lat)
    t = np.array([20.0, 40.0, 60.0])  # w0 t <= 0.074: Taylor remainder < 5e-4
    x = np.asarray(schuler.propagate(ChannelErrors(**{source: TYPICAL[source]}), t, lat).position)
    assert np.allclose(x, law(TYPICAL[source], t, c), rtol=1e-3)


def test_rule_of_thumb_one_hundredth_deg_per_hour_is_0_6_nmi_per_hour():
    """R * 0.01 deg/h ~ 1.1 km/h ~ 0.6 nmi/h: the mean slope of the eps_g response."""
    eps = 0.01 * units.DEG_PER_HOUR
    t = np.array([0.0, 10 * WGS84.schuler_period])  # whole periods: the oscillation vanishes
    x = np.asarray(schuler.propagate(ChannelErrors(eps_g=eps), t, 0.0).position)
    rate = (x[1] - x[0]) / (t[1] - t[0]) * units.HOUR / units.NMI
    assert rate == pytest.approx(R * eps * units.HOUR / units.NMI, rel=1e-9)
    assert 0.59 < rate < 0.61


# --- linearity, batching, vmap --------------------------------------------------------------

_T_PROP = np.arange(0.0, 6 * units.HOUR + 1, 300.0)
_scaled = st.floats(min_value=-3.0, max_value=3.0, allow_nan=False)


@settings(max_examples=25, deadline=None)
@given(
    alpha=_scaled,
    beta=_scaled,
    c1=st.lists(_scaled, min_size=6, max_size=6),
    c2=st.lists(_scaled, min_size=6, max_size=6),
)
def test_superposition_and_linearity(alpha, beta, c1, c2):
    e1 = ChannelErrors(**{s: k * TYPICAL[s] for s, k in zip(SOURCES, c1, strict=True)})
    e2 = ChannelErrors(**{s: k * TYPICAL[s] for s, k in zip(SOURCES, c2, strict=True)})
    combo = jax.tree.map(lambda a, b: alpha * a + beta * b, e1, e2)
    lat = 0.8
    p1, p2 = (np.asarray(schuler.propagate(e, _T_PROP, lat).position) for e in (e1, e2))
    p12 = np.asarray(schuler.propagate(combo, _T_PROP, lat).position)
    scale = max(np.max(np.abs(alpha * p1)), np.max(np.abs(beta * p2)), 1e-9)
    assert np.max(np.abs(p12 - (alpha * p1 + beta * p2))) < 1e-10 * scale


def test_vmap_over_thousands_of_bias_sets(rng):
    n = 2000
    batch = ChannelErrors(**{s: rng.normal(0.0, TYPICAL[s], n) for s in SOURCES})
    t = np.arange(0.0, 8 * units.HOUR + 1, 600.0)
    lat = math.radians(50.0)
    vm = jax.vmap(lambda e: schuler.propagate(e, t, lat).position)(batch)
    native = schuler.propagate(batch, t, lat).position
    ref = schuler.closed_form(batch, t, lat).position
    assert vm.shape == native.shape == (n, t.size)
    assert rel_err(vm, ref) < 1e-9
    assert np.array_equal(np.asarray(vm), np.asarray(native)) or rel_err(native, ref) < 1e-9
    # linearity: the batch is the sensitivity matrix times the biases
    sens = schuler.sensitivity(t, lat)
    s_mat = np.stack([np.asarray(getattr(sens, s)) for s in SOURCES])  # (6, T)
    b_mat = np.stack([np.asarray(getattr(batch, s)) for s in SOURCES], axis=1)  # (n, 6)
    assert rel_err(b_mat @ s_mat, ref) < 1e-9


def test_broadcasting_batch_shapes():
    e = ChannelErrors(eps_g=np.ones((3, 1)) * 1e-7, eps_a=np.linspace(0, 1e-3, 4))
    s = schuler.propagate(e, np.array([0.0, 100.0, 200.0]), 0.1)
    assert s.position.shape == (3, 4, 3)


# --- sensitivities --------------------------------------------------------------------------


def _analytic_position_sensitivity(t, lat):
    c = OMEGA * math.cos(lat)
    x = W0 * t
    return {
        "psi0": R * (1 - np.cos(x)),
        "eps_a": (1 - np.cos(x)) / W0**2,
        "eps_g": R * (t - np.sin(x) / W0),
        "eps_gz": R * c * (t**2 / 2 - (1 - np.cos(x)) / W0**2),
        "v0": np.sin(x) / W0,
        "psi_z0": R * c * (t - np.sin(x) / W0),
    }


def test_sensitivity_matches_analytic_and_finite_differences():
    t = np.arange(0.0, 12 * units.HOUR + 1, 120.0)
    lat = math.radians(45.0)
    sens = schuler.sensitivity(t, lat)
    analytic = _analytic_position_sensitivity(t, lat)
    base = ChannelErrors(**TYPICAL)
    for s in SOURCES:
        assert rel_err(getattr(sens, s), analytic[s]) < 1e-9, s
        h = TYPICAL[s] * 1e-3
        plus = dataclasses.replace(base, **{s: TYPICAL[s] + h})
        minus = dataclasses.replace(base, **{s: TYPICAL[s] - h})
        fd = (
            np.asarray(schuler.propagate(plus, t, lat).position)
            - np.asarray(schuler.propagate(minus, t, lat).position)
        ) / (2 * h)
        assert rel_err(fd, analytic[s]) < 1e-6, s


def test_sensitivity_of_other_outputs():
    t = np.array([0.0, 1000.0, 5000.0])
    vel = schuler.sensitivity(t, 0.2, output="velocity")
    assert np.allclose(vel.eps_g, R * (1 - np.cos(W0 * t)), rtol=1e-9, atol=1e-9)
    az = schuler.sensitivity(t, 0.2, output="azimuth")
    assert np.allclose(az.eps_gz, t, rtol=1e-12) and np.allclose(az.psi_z0, 1.0)


def test_latitude_sensitivity():
    t = np.arange(0.0, 10 * units.HOUR + 1, 600.0)
    lat = math.radians(52.0)
    e = ChannelErrors(**TYPICAL)
    d = np.asarray(schuler.latitude_sensitivity(e, t, lat))
    x = W0 * t
    ref = (
        -OMEGA
        * math.sin(lat)
        * R
        * (e.eps_gz * (t**2 / 2 - (1 - np.cos(x)) / W0**2) + e.psi_z0 * (t - np.sin(x) / W0))
    )
    assert rel_err(d, ref) < 1e-9
    f = lambda la: schuler.propagate(e, t, la).position  # noqa: E731
    check_grads(f, (lat,), order=1, modes=("fwd", "rev"), atol=1e-6, rtol=1e-6)


def test_duration_sensitivity_is_the_velocity_error():
    e = ChannelErrors(**TYPICAL)
    for duration in (600.0, 3 * units.HOUR, 20 * units.HOUR):
        d = float(schuler.duration_sensitivity(e, duration, 0.6))
        v = float(schuler.closed_form(e, duration, 0.6).velocity)
        assert d == pytest.approx(v, rel=1e-9)


def test_gradient_with_respect_to_earth_constants():
    """d/dR of the eps_g response, autodiff vs central finite difference."""
    t = np.array([3000.0, 20000.0])
    e = ChannelErrors(eps_g=TYPICAL["eps_g"])
    f = lambda r: schuler.closed_form(e, t, 0.3, Earth(radius=r)).position  # noqa: E731
    g = lambda r: schuler.propagate(e, t, 0.3, Earth(radius=r)).position  # noqa: E731
    d_closed = np.asarray(jax.jacfwd(f)(R))
    d_prop = np.asarray(jax.jacfwd(g)(R))
    fd = (np.asarray(f(R + 10.0)) - np.asarray(f(R - 10.0))) / 20.0
    assert rel_err(d_prop, d_closed) < 1e-8
    assert rel_err(d_closed, fd) < 1e-5


# --- growth classification ------------------------------------------------------------------


def test_growth_kinds_follow_the_lecture_notes():
    kinds = schuler.growth_kinds(math.radians(45.0))
    assert {s: kinds[s].label for s in SOURCES} == {
        "psi0": "bounded",
        "eps_a": "bounded",
        "eps_g": "linear",
        "eps_gz": "quadratic",
        "v0": "bounded",
        "psi_z0": "linear",
    }
    assert kinds["psi0"].kind == "first kind" and kinds["eps_g"].kind == "second kind"
    assert kinds["eps_gz"].kind == "third kind"
    # the notes: the azimuth gyro's *velocity* error is of the second kind
    assert schuler.growth("eps_gz", 0.7, output="velocity").label == "linear"
    assert schuler.growth("eps_gz", 0.7, output="azimuth").label == "linear"


def test_growth_kind_at_the_pole_loses_the_earth_rate_coupling():
    """At the pole Omega cos(lat) = 0: the azimuth gyro no longer drives the tilt."""
    kinds = schuler.growth_kinds(math.pi / 2, Earth())
    assert kinds["eps_gz"].label in ("bounded",) and kinds["eps_gz"].degree == -1
    assert schuler.growth_kinds(0.3, Earth(rate=0.0))["psi_z0"].degree == -1


def test_growth_degree_matches_fitted_secular_slope():
    """The classification agrees with the response: x(t)/t^k tends to a non-zero constant."""
    t = np.array([20.0, 40.0]) * WGS84.schuler_period  # whole periods: oscillation at zero phase
    sens = schuler.sensitivity(t, 0.4)
    for s in SOURCES:
        deg = schuler.growth(s, 0.4).degree
        x = np.asarray(getattr(sens, s))
        if deg >= 1:
            assert x[1] / x[0] == pytest.approx(2.0**deg, rel=0.06), s
        else:
            assert abs(x[1]) <= abs(x[0]) * 1.0001 + 1e-6, s


# --- float64, compilation, bad input --------------------------------------------------------


def test_float64_even_when_the_caller_left_x64_off():
    code = textwrap.dedent(
        """
        import os, jax, numpy as np
        assert not jax.config.read("jax_enable_x64")
        import inspro
        from inspro import schuler
        t = np.arange(0.0, 86401.0, 60.0)
        e = schuler.ChannelErrors(eps_g=4.8e-8, psi0=4.8e-5)
        s = schuler.propagate(e, t, 0.7)
        c = schuler.closed_form(e, t, 0.7)
        assert s.position.dtype == np.float64, s.position.dtype
        err = float(np.max(np.abs(np.asarray(s.position) - np.asarray(c.position))))
        # metres on a 6.4e6 m Earth: float32 would be off by ~1 m here
        assert err < 1e-5, err
        print("ok", s.position.dtype, err)
        """
    )
    env = {"JAX_ENABLE_X64": "0", "JAX_PLATFORMS": "cpu", "PATH": "/usr/bin:/bin"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("ok float64")


def test_no_recompilation_on_second_call():
    t = np.arange(0.0, 3600.0 + 1, 30.0)
    e1 = ChannelErrors(**TYPICAL)
    e2 = ChannelErrors(**{s: 2 * v for s, v in TYPICAL.items()})
    schuler.propagate(e1, t, 0.1)
    before = schuler.channel._propagate_jit._cache_size()
    schuler.propagate(e2, t, 0.9)
    schuler.propagate(e1, t + 0.0, np.float64(0.2), Earth(radius=6.4e6))
    assert schuler.channel._propagate_jit._cache_size() == before


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (
            {"latitude": math.radians(95.0)},
            r"latitude=1.658.* rad \(95 deg\) is outside \[-90, 90\] deg",
        ),
        (
            {"latitude": 45.0},
            r"latitude=45.0 rad .* outside \[-90, 90\] deg; latitude is in radians",
        ),
        ({"latitude": float("nan")}, r"latitude=nan must be a finite number"),
        (
            {"t": np.array([0.0, 20.0, 10.0])},
            r"t must be strictly increasing; t\[2\]=10.0 s follows t\[1\]=20.0 s",
        ),
        ({"t": np.array([0.0, np.nan])}, r"t contains a non-finite value at index 1"),
        ({"t": np.array([-5.0, 0.0])}, r"t starts at -5.0 s; the grid must start at or after 0 s"),
        ({"t": np.zeros((2, 2))}, r"t must be a scalar or a 1-d grid"),
        ({"t": np.array([])}, r"t is empty"),
        ({"errors": ChannelErrors(eps_g=float("nan"))}, r"errors.eps_g=nan must be finite"),
        (
            {"errors": ChannelErrors(eps_a=np.array([1.0, np.inf]))},
            r"errors.eps_a=.* must be finite",
        ),
        ({"errors": {"eps_g": 1.0}}, r"errors must be an inspro.schuler.ChannelErrors, got dict"),
        ({"earth": "WGS84"}, r"earth must be an inspro.Earth, got str"),
    ],
)
def test_bad_input_messages(kwargs, match):
    args = {
        "errors": ChannelErrors(eps_g=1e-7),
        "t": np.array([0.0, 10.0]),
        "latitude": 0.5,
        "earth": WGS84,
    }
    args.update(kwargs)
    for fn in (schuler.propagate, schuler.closed_form):
        with pytest.raises(ValueError, match=match):
            fn(args["errors"], args["t"], args["latitude"], args["earth"])


def test_bad_arguments_of_the_helpers():
    with pytest.raises(ValueError, match=r"output='speed'; expected one of position"):
        schuler.sensitivity(np.array([1.0]), 0.1, output="speed")
    with pytest.raises(ValueError, match=r"source='eps_x'; expected one of psi0"):
        schuler.growth("eps_x", 0.1)
    with pytest.raises(ValueError, match=r"duration must be a scalar"):
        schuler.duration_sensitivity(ChannelErrors(), np.array([1.0, 2.0]), 0.1)
    with pytest.raises(ValueError, match=r"step=0.0 s must be positive"):
        schuler.drift_table(ChannelErrors(eps_g=1e-7), 3600.0, 0.1, step=0.0)
    with pytest.raises(ValueError, match=r"contributions needs scalar error sources"):
        schuler.contributions(ChannelErrors(eps_g=np.ones(3)), np.array([1.0]), 0.1)


# --- the table behind `inspro drift` ----------------------------------------------------------


def test_drift_table_adds_up():
    e = ChannelErrors(**TYPICAL)
    table = schuler.drift_table(e, 8 * units.HOUR, 0.6, step=60.0)
    assert table.sources == SOURCES
    assert table.marks[-1] == 8 * units.HOUR
    assert np.allclose(table.position.sum(axis=0), table.total, rtol=1e-10, atol=1e-6)
    assert np.allclose(table.rss, np.sqrt((table.position**2).sum(axis=0)))
    ref = schuler.closed_form(e, table.marks, 0.6).position
    assert rel_err(table.total, ref) < 1e-9
    assert np.all(table.max_abs >= np.abs(table.position).max(axis=1) - 1e-9)
