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


def _spd(rng, n, scale=1.0):
    a = rng.standard_normal((n, n))
    return scale * (a @ a.T + np.eye(n))


@pytest.mark.parametrize("restrict", [False, True])
def test_one_filtered_step_on_its_blocks_is_the_dense_step_of_truth_and_error(restrict):
    """advance (the blocks (xx, ex, ee), products side by side, the carry-free ones from
    step_products) against one step of y = [x; e], e = T x - x^, written densely in NumPy
    from its definition: y <- [[Phi, 0], [T Phi - Phi_f T, Phi_f]] y + [I; T] w, then
    e <- e - K (H x + v - H_f x^) with x^ = T x - e and the filter's gain from its own
    Riccati step on the measured rows (a masked row: no gain, no noise). Three source
    groups (an initial error, a process noise, a measurement noise), each its own y."""
    rng = np.random.default_rng(11)
    n, m, rows = 5, 3, 2
    phi = np.eye(n) + 0.1 * rng.standard_normal((n, n))
    phi[3:, :3] = 0.0  # states 3 and 4 driven by 3 and 4 alone,
    phi[4, :4] = 0.0  # and 4 by itself: each group's support below is exact
    phi_f = np.eye(m) + 0.1 * rng.standard_normal((m, m))
    tmap = rng.standard_normal((m, n))
    h, h_f = rng.standard_normal((rows, n)), rng.standard_normal((rows, m))
    r_f = np.diag([0.4, 0.9])
    q_f, pf0 = _spd(rng, m, 0.1), _spd(rng, m)
    mask = np.array([1.0, 0.0])
    p0 = np.zeros((3, n, n))
    p0[0] = _spd(rng, n)
    q = np.zeros((1, n, n))
    q[0, :4, :4] = _spd(rng, 4, 0.05)  # group 1's noise reaches states 0-3
    r = np.zeros((3, rows, rows))
    r[2] = np.diag([0.3, 0.7])
    # the reference, dense
    k = np.zeros((m, rows))
    pf = phi_f @ pf0 @ phi_f.T + q_f
    hm = h_f[:1]
    k[:, :1] = pf @ hm.T @ np.linalg.inv(hm @ pf @ hm.T + r_f[:1, :1])
    a = np.block([[phi, np.zeros((n, m))], [tmap @ phi - phi_f @ tmap, phi_f]])
    b = np.block([[np.eye(n), np.zeros((n, m))], [-k @ (h - h_f @ tmap), np.eye(m) - k @ h_f]])
    gw, gv = np.vstack([np.eye(n), tmap]), np.vstack([np.zeros((n, rows)), -k])
    qs = [np.zeros((n, n)), q[0], np.zeros((n, n))]
    ref = []
    for g in range(3):
        py0 = np.vstack([np.eye(n), tmap]) @ p0[g] @ np.vstack([np.eye(n), tmap]).T
        py = b @ (a @ py0 @ a.T + gw @ qs[g] @ gw.T) @ b.T
        ref.append(py + gv @ (r[g] * np.outer(mask, mask)) @ gv.T)
    # the engine, on the blocks
    step = _linear.FilteredSteps(
        jnp.asarray(phi), jnp.asarray(q), jnp.asarray(phi_f), jnp.asarray(q_f), jnp.asarray(h),
        jnp.asarray(h_f), jnp.asarray(r), jnp.asarray(r_f), jnp.asarray(mask),
    )  # fmt: skip
    p0s, tm = jnp.asarray(p0), jnp.asarray(tmap)
    if restrict:  # each group on the states it reaches (padded with n)
        support = ((0, 1, 2, 3, 4), (0, 1, 2, 3, n), (0, 1, 2, n, n))
        step = _linear.restricted(step, support)
        step = step._replace(qd=_linear.restricted_covariance(step.qd, support[1:2]))
        tm = _linear.restricted_map(tm, support)
        p0s = _linear.restricted_covariance(p0s, support)
    carry = _linear.initial(p0s, jnp.asarray(pf0), tm)
    runs = [
        _linear.advance(carry, step, tm, (1,)),
        _linear.advance(carry, step, tm, (1,), _linear.step_products(step, tm, (1,))),
    ]
    for ((pxx, pex, pee), pf_new), k_new in runs:
        np.testing.assert_allclose(k_new, k, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(pf_new, _joseph(pf, hm, r_f[:1, :1], k[:, :1]), rtol=1e-12)
        for g in range(3):
            idx = support[g] if restrict else tuple(range(n))
            own = [i for i in idx if i < n]
            got = np.zeros((n + m, n + m))
            kk = len(own)
            got[np.ix_(own, own)] = np.asarray(pxx[g])[:kk, :kk]
            got[np.ix_(range(n, n + m), own)] = np.asarray(pex[g])[:, :kk]
            got[np.ix_(own, range(n, n + m))] = np.asarray(pex[g])[:, :kk].T
            got[n:, n:] = pee[g]
            scale = np.max(np.abs(ref[g]))
            np.testing.assert_allclose(got, ref[g], rtol=0, atol=1e-12 * scale)


def _joseph(p, h, r, k):
    a = np.eye(p.shape[0]) - k @ h
    return a @ p @ a.T + k @ r @ k.T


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
