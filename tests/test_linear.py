"""The private linear engine against references that do not come from it: SciPy's matrix
exponential and quadrature for Van Loan, the scalar discrete Riccati equation for the
measurement update, the textbook Kalman update for the Joseph form, the steady state of a
Gauss-Markov process for its noise rule."""

import jax.numpy as jnp
import numpy as np
import pytest
from scipy import integrate, linalg

from inspro import _linear


def test_van_loan_against_quadrature_and_expm():
    rng = np.random.default_rng(7)
    f = 0.3 * rng.standard_normal((4, 4))
    b = rng.standard_normal((4, 2))
    qc = b @ b.T
    dt = 1.7
    phi, qd = (np.asarray(x) for x in _linear.van_loan(jnp.asarray(f), jnp.asarray(qc), dt))
    assert np.allclose(phi, linalg.expm(f * dt), rtol=1e-12, atol=1e-14)
    ref = integrate.quad_vec(lambda s: linalg.expm(f * s) @ qc @ linalg.expm(f * s).T, 0, dt)[0]
    assert np.allclose(qd, ref, rtol=1e-9, atol=1e-12)
    # doubling gives the same answer
    phi2, qd2 = (np.asarray(x) for x in _linear.van_loan(jnp.asarray(f), jnp.asarray(qc), dt, 3))
    assert np.allclose(phi2, phi, rtol=1e-12) and np.allclose(qd2, qd, rtol=1e-10)


def test_doublings_bring_the_step_under_a_half():
    for norm, dt in ((0.1, 1.0), (3.0, 10.0), (1e3, 1.0)):
        k = _linear.doublings(norm, dt)
        assert norm * dt / 2**k <= 0.5 and (k == 0 or norm * dt / 2 ** (k - 1) > 0.5)


@pytest.mark.parametrize(("q", "r"), [(1.0, 1.0), (1e-4, 2.0), (5.0, 0.01)])
def test_update_recursion_converges_to_the_scalar_riccati_solution(q, r):
    """A random walk x_{k+1} = x_k + w (var q) measured directly, z = x + v (var r): the
    prior variance of the Kalman filter tends to p = (q + sqrt(q^2 + 4 q r)) / 2."""
    import jax

    h, rr = jnp.ones((1, 1)), jnp.full((1, 1), r)

    def step(p, _):
        k = _linear.kalman_gain(p, h, rr)
        return _linear.joseph_update(p, h, rr, k) + q, None  # update, then propagate

    p, _ = jax.lax.scan(step, jnp.full((1, 1), 100.0), None, length=5000)
    assert float(p[0, 0]) == pytest.approx((q + np.sqrt(q * q + 4 * q * r)) / 2, rel=1e-10)


def test_joseph_form_equals_the_textbook_update_for_the_optimal_gain_and_any_gain():
    rng = np.random.default_rng(3)
    a = rng.standard_normal((5, 5))
    p = jnp.asarray(a @ a.T + np.eye(5))
    h = jnp.asarray(rng.standard_normal((2, 5)))
    r = jnp.asarray(np.diag([0.5, 2.0]))
    k = _linear.kalman_gain(p, h, r)
    assert np.allclose(k, p @ h.T @ np.linalg.inv(h @ p @ h.T + r), rtol=1e-10)
    textbook = (np.eye(5) - k @ h) @ p
    assert np.allclose(_linear.joseph_update(p, h, r, k), textbook, rtol=1e-9, atol=1e-12)
    # a suboptimal gain: the Joseph form is the true covariance E[e e^T] of e+ = (I-KH)e - Kv
    k2 = 0.5 * k
    samples = rng.standard_normal((200_000, 5)) @ np.linalg.cholesky(np.asarray(p)).T
    v = rng.standard_normal((200_000, 2)) @ np.sqrt(np.asarray(r))
    e_plus = samples @ (np.eye(5) - k2 @ h).T - v @ np.asarray(k2).T
    emp = e_plus.T @ e_plus / len(e_plus)
    joseph = np.asarray(_linear.joseph_update(p, h, r, k2))
    assert np.allclose(emp, joseph, atol=0.03 * np.max(np.abs(joseph)))


def test_an_unmeasured_row_has_no_effect_on_the_filter_update():
    """filter_update with a row masked out equals the update on the other rows alone."""
    rng = np.random.default_rng(3)
    a = rng.standard_normal((4, 4))
    p = a @ a.T + np.eye(4)
    h = rng.standard_normal((2, 4))
    r = np.diag([0.5, 2.0])
    got, k, h_m, r_m = _linear.filter_update(p, h, r, jnp.array([1.0, 0.0]))
    k1 = _linear.kalman_gain(p, h[:1], r[:1, :1])
    ref = _linear.joseph_update(p, h[:1], r[:1, :1], k1)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(np.asarray(k)[:, 1], 0.0, atol=1e-15)
    assert np.all(np.asarray(h_m)[1] == 0) and float(r_m[1, 1]) == 1.0


def test_the_gauss_markov_rule_gives_its_steady_state_variance():
    """x' = -x / tau + w with q_c = gauss_markov_psd(sigma, tau): after many correlation
    times the variance (Van Loan, exact) is sigma^2, and the Allan-style short-term growth
    q_c t equals 2 sigma^2 t / tau."""
    sigma, tau = 3e-5, 300.0
    q = _linear.gauss_markov_psd(sigma, tau)
    _phi, qd = _linear.van_loan(jnp.array([[-1.0 / tau]]), jnp.array([[q]]), 50 * tau)
    assert float(qd[0, 0]) == pytest.approx(sigma**2, rel=1e-12)
    _phi, short = _linear.van_loan(jnp.array([[-1.0 / tau]]), jnp.array([[q]]), 1e-3 * tau)
    assert float(short[0, 0]) == pytest.approx(2 * sigma**2 * 1e-3, rel=1e-3)


def test_blocked_and_per_interval_propagation_agree():
    rng = np.random.default_rng(1)
    m = jnp.asarray(0.2 * rng.standard_normal((5, 5)))
    z0 = jnp.asarray(rng.standard_normal((3, 5)))
    t = np.arange(0.0, 40.0, 0.5)
    grid, tp = _linear.grid_for(t, t.shape)
    assert grid.uniform
    a = _linear.propagate_outputs(m, z0, tp, grid, 2)
    g2 = _linear.Grid(False, grid.n, 0, False)
    b = _linear.propagate_outputs(m, z0, (jnp.asarray(t),), g2, 2)
    ref = np.stack([np.asarray(z0) @ linalg.expm(np.asarray(m) * tk).T for tk in t])[..., :2]
    assert np.allclose(a, ref, rtol=1e-11, atol=1e-12) and np.allclose(
        b, ref, rtol=1e-11, atol=1e-12
    )


@pytest.mark.parametrize("scale", [1e-8, 1e-2, 1.0, 30.0, 2e3])
def test_expm_against_scipy_on_random_and_oscillatory_matrices(scale):
    """The engine's LAPACK-free exponential (Taylor + squaring) matches SciPy's Pade to float64
    round-off, from tiny norms to the ~1e3 of an 8-day Schuler / Earth-rate propagation, for
    one matrix and a batch."""
    rng = np.random.default_rng(11)
    a = scale * rng.standard_normal((3, 6, 6)) / 6
    got = np.asarray(_linear.expm(jnp.asarray(a)))
    for k in range(3):
        ref = linalg.expm(a[k])
        # Squaring loses ~ ||A|| eps (relative to the result's size): SciPy's Pade does too.
        tol = 1e-14 * max(1.0, float(np.linalg.norm(a[k], 1))) * 50
        assert np.max(np.abs(got[k] - ref)) <= tol * np.max(np.abs(ref))
        assert np.allclose(np.asarray(_linear.expm(jnp.asarray(a[k]))), got[k], rtol=0, atol=0)
    w = 2 * np.pi / 5064.0  # a Schuler rotation over 3 days: exp of [[0, w], [-w, 0]] t
    t = 3 * 86400.0
    rot = np.asarray(_linear.expm(jnp.array([[0.0, w * t], [-w * t, 0.0]])))
    ref = np.array([[np.cos(w * t), np.sin(w * t)], [-np.sin(w * t), np.cos(w * t)]])
    assert np.max(np.abs(rot - ref)) < 1e-12


def test_expm_is_differentiable_forward_and_in_reverse():
    """d/dx exp(x J)[0, 1] = cos x for the rotation generator J, by grad and jacfwd."""
    import jax

    gen = jnp.array([[0.0, 1.0], [-1.0, 0.0]])

    def f(x):
        return _linear.expm(x * gen)[0, 1]

    for x in (1e-3, 2.0, 40.0):
        assert abs(float(jax.grad(f)(x)) - np.cos(x)) < 1e-12 * max(1.0, x)
        assert abs(float(jax.jacfwd(f)(x)) - np.cos(x)) < 1e-12 * max(1.0, x)


def test_grid_indices_reads_times_off_a_grid_or_says_none():
    t = np.arange(0.0, 3601.0, 10.0)
    assert list(_linear.grid_indices(t, np.array([600.0, 1800.0, 3600.0]))) == [60, 180, 360]
    assert _linear.grid_indices(t, np.array([600.0, 605.0])) is None
    assert _linear.grid_indices(t, np.array([3600.0 + 1e-7])) is not None  # round-off
