"""The private linear engine against references that do not come from it: SciPy's matrix
exponential and quadrature for Van Loan, the scalar discrete Riccati equation for the
measurement update, the textbook Kalman update for the Joseph form."""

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
