"""Monte Carlo against covariance with statistical bounds, linearity, sharding."""

import math
import textwrap

import jax
import numpy as np
import pytest
from scipy import special, stats

from inspro import _linear, _rng, covariance, local_level, montecarlo, units
from inspro.sensors import IMUSpec

LAT = 45 * units.DEG
CONST = IMUSpec.from_datasheet(
    gyro_bias="0.01 deg/h",
    accel_bias="50 ug",
    gyro_scale_factor="5 ppm",
    accel_misalignment="5 arcsec",
)
NOISY = IMUSpec.from_datasheet(
    gyro_bias="0.01 deg/h",
    arw="0.003 deg/sqrt(h)",
    vrw="0.01 m/s/sqrt(h)",
    gyro_instability="0.005 deg/h",
    gyro_correlation_time="30 min",
)
FALSE_ALARM = 1e-6  # per test, split over the checked times (Bonferroni)


def chi2_ok(sample_var, true_var, n, checks):
    """(n-1) s^2 / sigma^2 ~ chi2(n-1) for normal errors; two-sided band at FALSE_ALARM."""
    a = FALSE_ALARM / checks
    lo, hi = stats.chi2.ppf(a / 2, n - 1), stats.chi2.ppf(1 - a / 2, n - 1)
    x = (n - 1) * sample_var / true_var
    return bool(np.all((x > lo) & (x < hi)))


def test_linear_path_matches_covariance():
    t = np.arange(0.0, 8 * units.HOUR + 1, 600.0)
    n = 20_000
    mc = montecarlo.monte_carlo(jax.random.PRNGKey(0), CONST, t, LAT, n_samples=n, progress=False)
    cov = covariance.covariance(CONST, t, LAT)
    assert mc.path == "linear"
    k = slice(1, None)  # t = 0 has zero variance
    var = mc.rms[k] ** 2  # zero-mean: the raw second moment (n dof)
    true = np.stack([cov.P[k, 0, 0], cov.P[k, 1, 1]], -1)
    assert chi2_ok(var * n / (n - 1), true, n, true.size)
    # quantiles of the radial error against the 2-D distribution: the standard error of a
    # sample p-quantile is sqrt(p (1 - p) / n) / pdf; with n = 20000 about 0.6 % here, and the
    # histogram adds at most 6 DRMS / 1024; a 5 % band is > 5 standard errors
    assert np.allclose(mc.cep50[k], cov.cep50[k], rtol=0.05)
    assert np.allclose(mc.r95[k], cov.r95[k], rtol=0.05)


def test_simulation_path_matches_covariance_3d_and_single_channel():
    t = np.arange(0.0, 2 * units.HOUR + 1, 10.0)
    n = 2000
    for model, generator in (
        ("local-level", "splitmix"),
        ("single-channel", "splitmix"),
        ("local-level", "threefry"),
    ):
        mc = montecarlo.monte_carlo(
            jax.random.PRNGKey(3),
            NOISY,
            t,
            LAT,
            n_samples=n,
            model=model,
            generator=generator,
            progress=False,
        )
        cov = covariance.covariance(NOISY, t, LAT, model=model)
        assert mc.path == "simulation"
        idx = [120, 360, 720]
        axes = (0, 1) if model == "local-level" else (0,)
        for i in axes:
            var = mc.rms[idx, i] ** 2 * n / (n - 1)
            assert chi2_ok(var, cov.P[idx, i, i], n, len(idx) * len(axes)), (model, generator, i)


def test_linear_path_is_the_sensitivity_product():
    """A user sampler with +-1 on one source: the RMS is that source's response, which must
    equal the 3D propagator's response to the source at one sigma (to 1e-9)."""
    t = np.arange(0.0, 4 * units.HOUR + 1, 600.0)
    imu = IMUSpec.from_datasheet(gyro_bias="0.01 deg/h")

    def plus_minus_first(key, shape):
        u = np.zeros(shape)
        u[0::2, 0], u[1::2, 0] = 1.0, -1.0
        return u

    mc = montecarlo.monte_carlo(
        jax.random.PRNGKey(0),
        imu,
        t,
        LAT,
        n_samples=2,
        chunk=2,
        sampler=plus_minus_first,
        progress=False,
    )
    x = np.asarray(
        local_level.propagate(
            local_level.INSErrors(gyro_bias=np.array([0.01 * units.DEG_PER_HOUR, 0, 0])), t, LAT
        ).position
    )
    assert np.allclose(mc.mean, 0.0, atol=1e-9)
    assert np.max(np.abs(mc.rms - np.abs(x[:, :2]))) < 1e-9 * np.max(np.abs(x))


def test_chunking_does_not_change_the_statistics():
    t = np.arange(0.0, 3600.0 + 1, 600.0)
    a = montecarlo.monte_carlo(
        jax.random.PRNGKey(5), CONST, t, LAT, n_samples=4000, chunk=4000, progress=False
    )
    b = montecarlo.monte_carlo(
        jax.random.PRNGKey(5), CONST, t, LAT, n_samples=4000, chunk=1000, progress=False
    )
    # different draws, same distribution: RMS within sampling error, not bitwise
    assert np.allclose(a.rms[1:], b.rms[1:], rtol=0.1)
    assert a.n_samples == b.n_samples == 4000


def test_sharded_run_equals_single_device_run(on_four_host_devices):
    code = textwrap.dedent(
        """
        import json, jax, numpy as np
        from inspro import montecarlo, units
        from inspro.sensors import IMUSpec
        assert len(jax.devices()) == 4, jax.devices()
        imu = IMUSpec.from_datasheet(gyro_bias="0.01 deg/h", accel_bias="50 ug", arw="0.003 deg/sqrt(h)")
        t = np.arange(0.0, 1800.0 + 1, 60.0)
        kw = dict(n_samples=400, chunk=200, progress=False)
        one = montecarlo.monte_carlo(jax.random.PRNGKey(9), imu, t, 0.7, devices=jax.devices()[:1], **kw)
        four = montecarlo.monte_carlo(jax.random.PRNGKey(9), imu, t, 0.7, **kw)
        print(json.dumps({"devices": four.devices, "diff": float(np.max(np.abs(one.rms - four.rms)) / np.max(one.rms)),
                          "qdiff": float(np.max(np.abs(one.cep50 - four.cep50)) / np.max(one.cep50))}))
        """
    )
    res = on_four_host_devices(code)
    assert res["devices"] == 4
    assert res["diff"] < 1e-12 and res["qdiff"] < 1e-12


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_samples": 1}, r"n_samples=1 must be an integer >= 2"),
        ({"n_samples": 10, "sampler": "cauchy"}, r"sampler='cauchy'"),
        ({"n_samples": 10, "quantiles": (1.5,)}, r"quantiles=\(1.5,\) must lie in \(0, 1\)"),
        ({"n_samples": 10, "chunk": 0}, r"chunk=0 must be a positive integer"),
        ({"n_samples": 10, "generator": "mt"}, r"generator='mt'; expected 'splitmix'"),
    ],
)
def test_bad_inputs(kwargs, match):
    with pytest.raises(ValueError, match=match):
        montecarlo.monte_carlo(jax.random.PRNGKey(0), CONST, np.array([0.0, 60.0]), LAT, **kwargs)


def test_noise_needs_a_uniform_grid():
    with pytest.raises(ValueError, match=r"needs a uniform time grid"):
        montecarlo.monte_carlo(
            jax.random.PRNGKey(0), NOISY, np.array([0.0, 60.0, 200.0]), LAT, n_samples=10
        )


def test_uniform_sampler_same_variance():
    t = np.arange(0.0, 3600.0 + 1, 900.0)
    n = 20_000
    mc = montecarlo.monte_carlo(
        jax.random.PRNGKey(1), CONST, t, LAT, n_samples=n, sampler="uniform", progress=False
    )
    cov = covariance.covariance(CONST, t, LAT)
    # uniform draws: the sample variance's spread differs from chi2; use the CLT band for the
    # mean of squares instead (kurtosis of a sum of uniforms < 3): 6 sigma with var(x^2) <= 2 s^4
    for i in (0, 1):
        rel = mc.rms[1:, i] ** 2 / cov.P[1:, i, i] - 1
        assert np.all(np.abs(rel) < 6 * math.sqrt(2 / n))


def test_fast_normals_are_standard_normal():
    """The counter-based generator: KS against the normal cdf, mean and variance within
    their sampling bands (FALSE_ALARM), the documented tail bound, and independent streams
    for different keys and neighbouring counters."""
    n = 1_000_001  # odd: the last pair is cut
    x = np.asarray(_rng.normal(jax.random.PRNGKey(11), (n,)))
    assert x.dtype == np.float64 and x.shape == (n,)
    assert stats.kstest(x, "norm").pvalue > FALSE_ALARM
    z = stats.norm.isf(FALSE_ALARM / 2)
    assert abs(x.mean()) < z / math.sqrt(n)
    assert abs(x.var() - 1.0) < z * math.sqrt(2.0 / n)
    assert np.max(np.abs(x)) <= math.sqrt(2.0) * special.erfinv(1 - 2.0**-24) + 1e-6
    y = np.asarray(_rng.normal(jax.random.PRNGKey(12), (n,)))
    for a, b in ((x, y), (x[:-1], x[1:]), (x[0:-1:2], x[1::2])):
        assert abs(np.corrcoef(a, b)[0, 1]) < z / math.sqrt(a.size)
    # a 2-D request is the same stream, reshaped
    assert np.array_equal(np.asarray(_rng.normal(jax.random.PRNGKey(11), (3, 5))).ravel(), x[:15])


def test_block_matrix_is_k_sequential_steps():
    """One product with the block matrix equals K steps z <- Phi z + L w (same w)."""
    rng = np.random.default_rng(3)
    n, m, k, horiz = 6, 4, 7, 2
    phi = np.eye(n) + 0.05 * rng.standard_normal((n, n))
    lq = rng.standard_normal((n, m))
    z0 = rng.standard_normal((5, n))
    w = rng.standard_normal((5, k, m))
    got = np.concatenate([z0, w.reshape(5, k * m)], 1) @ _linear.block_matrix(phi, lq, horiz, k)
    z, outs = z0, []
    for j in range(k):
        z = z @ phi.T + w[:, j] @ lq.T
        outs.append(z[:, :horiz])
    want_e = np.stack(outs, axis=2)  # (5, horiz, K)
    assert np.allclose(got[:, : horiz * k].reshape(5, horiz, k), want_e, rtol=0, atol=1e-12)
    assert np.allclose(got[:, horiz * k :], z, rtol=0, atol=1e-12)


def test_noise_factor_on_the_numerical_rank_is_exact():
    """Q_d = L L^T with L on Q_d's numerical rank (random-constant states get no noise)."""
    system = covariance.augmented_system(NOISY, LAT, vertical="baro")
    d = np.asarray(system.scale)
    qc = d[:, None] * sum(g[1] for g in system.groups.values()) * d[None, :]
    _, qd = _linear.van_loan(jax.numpy.asarray(d[:, None] * system.F / d[None, :]), qc, 1.0)
    qd = np.asarray(qd)
    lq = _linear.psd_factor(qd, reduced=True)
    assert lq.shape[1] < len(d)  # the constant states are not driven
    assert np.max(np.abs(lq @ lq.T - qd)) < 1e-14 * np.max(np.abs(qd))
