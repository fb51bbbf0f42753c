"""Allan deviation, EDF and intervals, the IEEE 952 fit, and the Gauss-Markov spec, checked
against allantools (the field's reference library), brute-force definitions, closed forms
and Monte Carlo over many seeds with binomial / chi-square bounds."""

import dataclasses
import math

import allantools
import numpy as np
import pytest

from inspro import allan, sensors, units
from inspro.allan import correlation as corr
from inspro.allan import spec as allan_spec

NAMES = [t[0] for t in allan.TERMS]


def _binomial_floor(p: float, n: int, z: float = 3.0) -> float:
    return p - z * math.sqrt(p * (1 - p) / n)


def _binomial_ceiling(p: float, n: int, z: float = 3.0) -> float:
    return p + z * math.sqrt(p * (1 - p) / n)


@pytest.mark.parametrize(
    ("kind", "rate", "per_octave"),
    [("white", 100.0, 1), ("walk", 10.0, 1), ("white", 1.0, 3), ("walk", 400.0, 2)],
)
def test_deviation_equals_allantools_oadev(kind, rate, per_octave):
    rng = np.random.default_rng(7)
    y = rng.standard_normal(20_001) * 1e-4 + 3e-3  # a bias does not change an ADEV
    if kind == "walk":
        y = np.cumsum(y) * 1e-2
    ours = allan.deviation(y, rate, per_octave=per_octave)
    taus, dev, _, n = allantools.oadev(y, rate=rate, data_type="freq", taus=ours.tau)
    np.testing.assert_array_equal(np.round(taus * rate), ours.m)
    np.testing.assert_allclose(ours.deviation[0], dev, rtol=1e-10, atol=0)
    np.testing.assert_array_equal(ours.terms[0], n)


def test_deviation_with_gaps_is_the_definition_over_the_windows_without_one():
    rng = np.random.default_rng(3)
    y = rng.standard_normal(3000)
    y[700:730] = np.nan
    y[2000] = np.nan
    ad = allan.deviation(y, 2.0, m=np.array([1, 3, 10, 50]))
    x = np.concatenate([[0.0], np.cumsum(np.nan_to_num(y - np.nanmean(y)))])
    for k, m in enumerate(ad.m):
        terms = [
            (x[i + 2 * m] - 2 * x[i + m] + x[i]) ** 2
            for i in range(len(y) + 1 - 2 * m)
            if not np.any(np.isnan(y[i : i + 2 * m]))
        ]
        assert ad.terms[0, k] == len(terms)
        assert ad.deviation[0, k] == pytest.approx(math.sqrt(np.mean(terms) / (2 * m * m)), 1e-12)
    assert ad.gaps == (31,)


def test_edf_formulas_are_nist_table_5_as_allantools_writes_them():
    for alpha in (2, 1, 0, -1, -2):
        for m in (1, 2, 7, 64, 400):
            ref = allantools.edf_simple(1001, m, alpha)
            assert float(allan.edf(1001, m, alpha)) == pytest.approx(max(ref, 1.0), rel=1e-12)


@pytest.mark.parametrize(("noise", "alpha"), [("white", 0), ("walk", -2), ("flicker", -1)])
def test_edf_gives_the_spread_of_the_estimates_over_many_logs(noise, alpha):
    """Var(AVAR estimate) = 2 AVAR^2 / edf (chi-square), over 400 simulated logs: the sample
    variance is checked with the chi-square bound of a variance estimate from 400 values."""
    n, seeds = 4096, 400
    m = np.array([4, 32, 256])
    kw = {
        "white": {"random_walk": 1.0},
        "walk": {"rate_random_walk": 1.0},
        "flicker": {"bias_instability": 1.0},
    }[noise]
    est = np.empty((seeds, len(m)))
    for s in range(seeds):
        y = allan.simulate(n, 1.0, seed=1000 + s, **kw)[:, 0]
        est[s] = allan.deviation(y, 1.0, m=m, alpha=alpha).deviation[0] ** 2
    e = allan.edf(n + 1, m, alpha)
    ratio = est.var(axis=0, ddof=1) / (2 * est.mean(axis=0) ** 2 / e)
    # the sample variance of 400 non-Gaussian values: allow 4 standard errors (kurtosis of a
    # chi-square with edf dof: se of the variance ratio ~ sqrt(2/399 + 12/(edf 399)))
    se = np.sqrt(2 / (seeds - 1) + 12 / (e * (seeds - 1)))
    assert np.all(np.abs(ratio - 1) < 4 * se + 0.15), (ratio, e)


def test_deviation_intervals_cover_the_true_value_at_their_confidence():
    """White rate noise of known N: the 68.3 % and 95 % intervals contain N / sqrt(tau) at
    their rate over 300 logs, every tau (binomial 3-sigma bounds)."""
    seeds, hits68, hits95 = 300, 0, 0
    total = 0
    for s in range(seeds):
        y = allan.simulate(2048, 1.0, random_walk=2.0, seed=s)[:, 0]
        ad = allan.deviation(y, 1.0, alpha=0)
        truth = 2.0 / np.sqrt(ad.tau)
        lo, hi = ad.interval(0.683)
        hits68 += int(np.sum((lo <= truth) & (truth <= hi)))
        lo, hi = ad.interval(0.95)
        hits95 += int(np.sum((lo <= truth) & (truth <= hi)))
        total += len(truth)
    # the taus of one log are correlated: use the number of logs, not of points, as n
    assert _binomial_floor(0.683, seeds) <= hits68 / total <= _binomial_ceiling(0.683, seeds)
    assert _binomial_floor(0.95, seeds) <= hits95 / total <= _binomial_ceiling(0.95, seeds)


def test_simulated_terms_have_their_ieee_952_allan_variance():
    """The simulator is itself checked: the mean ADEV over logs equals each basis curve."""
    rate, n, seeds = 10.0, 1 << 15, 40
    cases = {
        "quantization": (1e-3, [1, 4, 32]),
        "random_walk": (1e-3, [1, 16, 512]),
        "bias_instability": (1e-3, [8, 64, 512]),
        "rate_random_walk": (1e-3, [1, 16, 256]),
    }
    for k, (name, (value, ms)) in enumerate(cases.items()):
        m = np.array(ms)
        avar = np.zeros(len(m))
        for s in range(seeds):
            y = allan.simulate(n, rate, seed=s, **{name: value})[:, 0]
            avar += allan.deviation(y, rate, m=m).deviation[0] ** 2 / seeds
        expect = allan.basis(m / rate)[:, k] * value**2
        tol = 0.12 if name == "bias_instability" else 0.06  # flicker: 1 / f over a finite band
        np.testing.assert_allclose(avar, expect, rtol=tol, err_msg=name)
    y = allan.simulate(4096, rate, rate_ramp=2e-3)[:, 0]  # a ramp: R^2 tau^2 / 2 exactly
    ad = allan.deviation(y, rate, m=np.array([1, 10, 100]))
    np.testing.assert_allclose(ad.deviation[0], 2e-3 * ad.tau / math.sqrt(2), rtol=1e-9)


def test_correlation_between_taus_matches_monte_carlo():
    """The spectral formula's correlation between neighbouring octaves against the sample
    correlation of the estimates over 600 logs (white rate, and white + flicker)."""
    n, seeds = 8192, 600
    m = np.array([4, 8, 16, 32])
    for kw, c in (
        ({"random_walk": 1.0}, [0, 1.0, 0, 0, 0]),
        ({"random_walk": 1.0, "bias_instability": 0.3}, [0, 1.0, 0.09, 0, 0]),
    ):
        est = np.empty((seeds, len(m)))
        for s in range(seeds):
            y = allan.simulate(n, 1.0, seed=s, **kw)[:, 0]
            est[s] = allan.deviation(y, 1.0, m=m).deviation[0] ** 2
        sample = np.corrcoef(est.T)
        terms = n + 1 - 2 * m
        model = corr.correlation(corr.correlation_moments(m, 1.0), c, terms)
        # the standard error of a sample correlation ~ (1 - rho^2) / sqrt(seeds)
        se = (1 - model**2) / math.sqrt(seeds)
        assert np.all(np.abs(sample - model) <= 4 * se + 0.02), (sample, model)
        assert model[0, 1] > 0.3  # the neighbours are correlated (so the fit must know)


# --- the fit --------------------------------------------------------------------------
def _coverage(truth: dict, samples: int, rate: float, seeds: int, terms=None):
    hits = dict.fromkeys(NAMES, 0)
    constrained = dict.fromkeys(NAMES, 0)
    for s in range(seeds):
        y = allan.simulate(samples, rate, seed=500 + s, **truth)[:, 0]
        f = allan.fit(allan.deviation(y, rate), terms=terms or tuple(NAMES))
        iv, ok = f.interval(0.95), f.constrained(0.95)
        for name in NAMES:
            lo, hi = iv[name]
            hits[name] += lo <= truth.get(name, 0.0) <= hi
            constrained[name] += ok[name]
    return {k: v / seeds for k, v in hits.items()}, {k: v / seeds for k, v in constrained.items()}


def test_fit_recovers_each_term_within_its_interval_at_the_stated_rate():
    """Q, N, B, K together (a 3.6 h log at 10 Hz), 100 seeds: the 95 % intervals contain
    the truth at a rate within the binomial 3-sigma band of 95 % for every term (the absent
    ramp too), and the terms the log shows are reported as constrained."""
    truth = {
        "quantization": 2e-5,
        "random_walk": 1e-4,
        "bias_instability": 2e-5,
        "rate_random_walk": 4e-7,
    }
    seeds = 100
    rate, constrained = _coverage(truth, 1 << 17, 10.0, seeds)
    floor = _binomial_floor(0.95, seeds)
    for name in NAMES:
        assert rate[name] >= floor, (name, rate)
    for name in ("quantization", "random_walk", "bias_instability"):
        assert constrained[name] > 0.9, (name, constrained)


@pytest.mark.parametrize(
    ("truth", "shown"),
    [
        ({"random_walk": 1e-4, "rate_ramp": 1e-7}, "rate_ramp"),
        ({"random_walk": 1e-4, "rate_random_walk": 5e-6}, "rate_random_walk"),
    ],
)
def test_fit_finds_a_ramp_or_rate_random_walk_and_leaves_absent_terms_open(truth, shown):
    """60 seeds of a 44 min log at 50 Hz: coverage at the stated rate for every term; the
    term present is found (ramp 90 %, rate random walk 73 % of these logs); absent terms
    are seldom called constrained (the test of zero is two-sided at 95 %, so 2.5 % is
    nominal: measured 1.7-8.3 %, the binomial 3-sigma band of 60 logs reaching 8.5 %). The
    test of zero weights the estimate by the hypothesis (the profile without the term):
    weighted by the fitted model it called an absent term present in up to 12 % of logs and
    found the ramp in 82 %."""
    seeds = 60
    rate, constrained = _coverage(truth, 1 << 17, 50.0, seeds)
    floor = _binomial_floor(0.95, seeds)
    for name in NAMES:
        assert rate[name] >= floor, (name, rate)
    assert constrained[shown] > 0.7 and constrained["random_walk"] == 1.0
    for name in NAMES:
        if name not in truth:
            assert constrained[name] <= _binomial_ceiling(0.025, seeds), (name, constrained)


def test_fit_of_white_noise_alone_reads_n_at_one_second():
    y = allan.simulate(1 << 16, 100.0, random_walk=0.15 * units.DEG_PER_SQRT_HOUR, seed=4)
    f = allan.fit(allan.deviation(y[:, 0], 100.0), terms=("random_walk",))
    lo, hi = f.interval(0.95)["random_walk"]
    assert lo <= 0.15 * units.DEG_PER_SQRT_HOUR <= hi
    assert (hi - lo) / f.values["random_walk"] < 0.02  # 65k samples pin N to ~1 %
    assert f.model(1.0) == pytest.approx(f.values["random_walk"], rel=1e-12)  # N = sigma(1 s)


def test_a_fit_where_the_rate_random_walk_governs_many_octaves_settles_or_says_so():
    """A 4 h log at 100 Hz of a MEMS gyro (N 0.1 deg/sqrt(h), B 10 deg/h, K 100 deg/h/sqrt(h):
    K governs ~7 octaves). The correlated reweighting drifts there (its K went towards zero
    without a word); the fit falls back to independent weights and says so, and recovers
    N, B to 2 % and K to 25 % on each of three axes (one log's K rests on its few longest
    taus). With one iteration allowed it reports that it has not converged, and the command
    offers no answer."""
    n, b = 0.1 * units.DEG_PER_SQRT_HOUR, 10 * units.DEG_PER_HOUR
    k = 100 * units.DEG_PER_HOUR / 60.0  # deg/h/sqrt(h) in rad/s^1.5
    y = allan.simulate(4 * 3600 * 100, 100.0, axes=3, seed=2, random_walk=n,
                       bias_instability=b, rate_random_walk=k)  # fmt: skip
    adev = allan.deviation(y, 100.0, axes=("gx", "gy", "gz"))
    for a in adev.axes:
        f = allan.fit(adev, a)
        assert f.converged and f.weighting == "independent", (a, f.iterations)
        v = f.values
        assert v["random_walk"] == pytest.approx(n, rel=0.02)
        assert v["bias_instability"] == pytest.approx(b, rel=0.02)
        assert v["rate_random_walk"] == pytest.approx(k, rel=0.25)
    one = allan.simulate(4 * 3600 * 100, 100.0, seed=2, random_walk=n, bias_instability=b,
                         rate_random_walk=k)  # fmt: skip
    one_adev = allan.deviation(one, 100.0)
    slow = allan.fit(one_adev)  # refused before the fallback's own cap
    assert slow.converged and slow.iterations > 30, slow.iterations
    lo, hi = slow.spans()["rate_random_walk"]
    assert math.log2(hi / lo) >= 6  # K governs the long taus (82 s to 5,243 s)
    stuck = allan.fit(one_adev, max_iterations=1)  # its fallback needs 29
    assert not stuck.converged and stuck.iterations == 1 + 20  # the fallback: 20x as many
    quiet = allan.simulate(1 << 16, 100.0, random_walk=n, seed=4)
    assert allan.fit(allan.deviation(quiet[:, 0], 100.0)).weighting == "correlated"


def test_the_independent_fit_states_the_spread_its_estimates_have_under_correlation():
    """Where the fit falls back to independent weights, its estimates' covariance is the
    sandwich (A^T A)^-1 A^T C A (A^T A)^-1 with C the estimates' correlation, not the
    generalised fit's (A^T C^-1 A)^-1, which is smaller and made the intervals of a rate
    random walk or ramp too narrow (an absent ramp was called constrained in 18 % of 60
    K-dominated logs, 13 % now). Checked against the spread of the weighted least-squares
    estimates over 20,000 draws of correlated errors (relative SE of a variance ~1 %: 5 %
    allowed), on the basis curves of five octave taus."""
    import importlib

    fit_module = importlib.import_module("inspro.allan.fit")  # (allan.fit is the function)
    tau = 2.0 ** np.arange(5)
    design = allan.basis(tau)[:, 1:4]  # N, B, K
    lag = np.abs(np.subtract.outer(np.arange(5), np.arange(5)))
    c = 0.7**lag  # neighbours correlated as the overlapping estimates are
    sd = 0.1 * (design @ np.array([1.0, 0.3, 0.05]))
    aw = design / sd[:, None]
    sandwich = fit_module._estimator_covariance(aw, c)
    rng = np.random.default_rng(3)
    errors = rng.standard_normal((20_000, 5)) @ np.linalg.cholesky(c).T  # whitened rows
    estimates = np.linalg.lstsq(aw, errors.T, rcond=None)[0].T
    np.testing.assert_allclose(sandwich, np.cov(estimates.T), rtol=0.05, atol=0)
    gls = fit_module._estimator_covariance(np.linalg.solve(np.linalg.cholesky(c), aw), None)
    assert np.all(np.diag(sandwich) > np.diag(gls))  # the generalised fit's, smaller


# --- a generator of our own (not inspro.allan.simulate) for the fit's coverage ----------
def _kasdin_flicker(rng, n: int, b: float, axes: int) -> np.ndarray:
    """Flicker rate noise of IEEE 952 coefficient ``b`` by Kasdin & Walter's fractional
    differencing (1/f^alpha noise as white noise through the filter h_0 = 1, h_k = h_(k-1)
    (k - 1 + alpha / 2) / k, alpha = 1; Proc. IEEE Freq. Control Symp. 1992), convolved by
    FFT: its one-sided PSD is sigma_w^2 / (pi f) at low f, so white noise of sigma b gives
    the AVAR 2 ln 2 b^2 / pi of bias instability (checked below)."""
    k = np.arange(1, n)
    h = np.concatenate([[1.0], np.cumprod((k - 0.5) / k)])
    w = b * rng.standard_normal((n, axes))
    size = 1 << int(np.ceil(np.log2(2 * n)))
    spectrum = np.fft.rfft(h, size)[:, None] * np.fft.rfft(w, size, axis=0)
    return np.fft.irfft(spectrum, size, axis=0)[:n]


def _own_log(rng, n: int, rate: float, n_rw: float, b: float, k: float, axes: int) -> np.ndarray:
    """White rate noise (N), flicker (B, above) and a sampled rate random walk (K: the
    cumulative sum of white steps of K sqrt(tau0), AVAR K^2 tau / 3 + O(1 / m) at m samples)."""
    tau0 = 1.0 / rate
    y = n_rw / math.sqrt(tau0) * rng.standard_normal((n, axes))
    y += k * math.sqrt(tau0) * np.cumsum(rng.standard_normal((n, axes)), axis=0)
    return y + _kasdin_flicker(rng, n, b, axes)


def test_the_own_flicker_generator_has_the_allan_variance_of_bias_instability():
    """300 logs of 2^14 samples: the mean AVAR is (2 ln 2 / pi) b^2 within 3 % from 8 to
    1024 samples (1/16 of the record; sampling error ~1-2 %); at one sample it is 44 % more
    (a sampled flicker is not the continuous one there: the coverage test below fits from 8
    samples up)."""
    y = _kasdin_flicker(np.random.default_rng(1), 1 << 14, 1.0, 300)
    a = allan.deviation(y, 1.0)
    ratio = (a.deviation**2).mean(axis=0) / (2 * math.log(2) / math.pi)
    band = (a.m >= 8) & (a.m <= 1024)
    np.testing.assert_allclose(ratio[band], 1.0, atol=0.03)
    assert ratio[a.m == 1][0] > 1.3


def test_intervals_hold_where_a_rate_random_walk_governs_seven_octaves():
    """The case the correlated reweighting cannot settle (issue 31): 2 h at 50 Hz of a MEMS
    gyro (N 0.1 deg/sqrt(h), B 10 deg/h, K 200 deg/h/sqrt(h): K governs 20 s to 2,600 s),
    16 logs x 3 axes from the generator above. Every fit falls back to independent weights
    and converges; the 95 % intervals of N, B, K and the absent ramp hold the truth at the
    stated rate (the binomial 3-sigma floor of 48 fits, 85.6 %), and the absent ramp is
    called present no more often than 2.5 % allows (9.3 %). Measured: coverage 97 / 99 / 93
    / 97 %, the ramp called present in 2.8 % of 72 fits."""
    n_rw, b = 0.1 * units.DEG_PER_SQRT_HOUR, 10 * units.DEG_PER_HOUR
    k = 200 * units.DEG_PER_HOUR / 60.0
    truth = {"random_walk": n_rw, "bias_instability": b, "rate_random_walk": k}
    rate, fits = 50.0, []
    for seed in range(16):
        y = _own_log(np.random.default_rng(100 + seed), 2 * 3600 * 50, rate, n_rw, b, k, 3)
        adev = allan.deviation(y, rate)
        fits += [allan.fit(adev, a, tau_range=(8 / rate, 1e9)) for a in range(3)]
    assert all(f.converged and f.weighting == "independent" for f in fits)
    lo, hi = fits[0].spans()["rate_random_walk"]
    assert math.log2(hi / lo) > 6.5
    floor, ceiling = _binomial_floor(0.95, len(fits)), _binomial_ceiling(0.025, len(fits))
    intervals = [f.interval() for f in fits]
    for name in ("random_walk", "bias_instability", "rate_random_walk", "rate_ramp"):
        inside = [iv[name][0] <= truth.get(name, 0.0) <= iv[name][1] for iv in intervals]
        assert np.mean(inside) >= floor, (name, np.mean(inside))
    assert np.mean([f.constrained()["rate_ramp"] for f in fits]) <= ceiling


def test_a_fit_that_does_not_describe_the_log_says_so_and_where_each_term_governs():
    """White rate noise with a 20 s periodic error (none of the five terms): chi^2/dof far
    above 1, and the spec's notes say so, naming the averaging times each fitted term
    governs."""
    from inspro.allan import spec as allan_spec_notes

    t = np.arange(360_000) / 100.0
    y = 1e-4 * np.random.default_rng(3).standard_normal(t.size) + 6e-6 * np.sin(2 * np.pi * t / 20)
    f = allan.fit(allan.deviation(y, 100.0))
    assert f.chi2 / f.dof > 4
    note = allan_spec_notes.notes({"gx": f}, 0.95)[-1]
    assert note.startswith(f"gx: the five-term model fits poorly (chi2/dof = {f.chi2 / f.dof:.1f}")
    assert "the terms govern N 0.01-" in note and "B " in note


def test_inspro_allan_offers_no_answer_from_a_fit_that_did_not_converge(tmp_path, capsys,
                                                                       monkeypatch):  # fmt: skip
    from inspro import cli

    y = allan.simulate(1 << 14, 100.0, random_walk=1e-4, seed=1)
    path = tmp_path / "log.npy"
    np.save(path, y)
    real = allan.fit
    monkeypatch.setattr(
        allan, "fit", lambda adev, a: dataclasses.replace(real(adev, a), converged=False)
    )
    out = tmp_path / "imu.toml"
    code = cli.main(["allan", str(path), "--rate", "100Hz", "--columns", "gx",
                     "--units", "gyro=rad/s", "--imu-out", str(out)])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 1 and "did not converge" in err and not out.exists()


def test_gauss_markov_peak_is_the_maximum_of_its_allan_variance():
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(
        lambda x: -float(allan.gauss_markov_avar(x)), bounds=(0.1, 10), method="bounded"
    )
    assert allan.GM_PEAK[0] == pytest.approx(res.x, rel=1e-5)
    assert allan.GM_PEAK[1] == pytest.approx(-res.fun, rel=1e-10)
    spec = sensors.SensorSpec(instability=1.0, correlation_time=50.0)  # the sensors formula
    assert float(sensors.allan_deviation(spec, allan.GM_PEAK[0] * 50.0)) ** 2 == pytest.approx(
        allan.GM_PEAK[1], rel=1e-9
    )


def test_spec_gauss_markov_follows_a_narrow_floor_and_beats_the_textbook_read_out():
    """A floor about a decade wide (N and K both shown): the spec's curve (N, Gauss-Markov,
    K) stays within 25 % of the fitted model where B dominates and within 10 % of the data's
    95 % intervals; on a wide floor it departs more (and says so), yet less than the textbook
    read-out (sigma = 0.664 B / 0.6174, T = tau_floor / 1.89) over the same taus."""
    rate = 10.0
    narrow = {"random_walk": 1e-4, "bias_instability": 2e-5, "rate_random_walk": 1e-6}
    y = allan.simulate(1 << 18, rate, seed=21, **narrow)[:, 0]
    ad = allan.deviation(y, rate, axes=("gx",))
    f = allan.fit(ad, "gx")
    assert allan_spec.floor_departure(f) < 1.25
    imu = allan_spec.imu_spec({"gx": f, "gy": f, "gz": f})
    lo, hi = ad.with_alpha(-1).interval(0.95)
    c = f.coefficients
    share = allan.basis(ad.tau)[:, 2] * c[2] / (allan.basis(ad.tau) @ c)
    on = share >= 0.25
    curve = sensors.allan_deviation(imu.gyro, ad.tau)
    assert on.sum() >= 2
    assert np.all((curve[on] >= 0.9 * lo[0, on]) & (curve[on] <= 1.1 * hi[0, on]))

    wide = {"random_walk": 1e-4, "bias_instability": 2e-5}
    f = allan.fit(allan.deviation(allan.simulate(1 << 18, rate, seed=22, **wide)[:, 0], rate))
    assert allan_spec.floor_departure(f) > 1.25
    assert any("departs from the fitted floor" in n for n in allan_spec.notes({"gx": f}))
    tau = np.geomspace(f.tau[0], f.tau[-1], 240)
    b = allan.basis(tau)
    c = f.coefficients
    on = b[:, 2] * c[2] / (b @ c) >= 0.25
    target = np.sqrt(b[on, 1:4] @ c[1:4])
    x_peak, g_peak = allan.GM_PEAK

    def misfit(sigma, tc):
        s = sensors.SensorSpec(random_walk=f.values["random_walk"], instability=sigma,
                               correlation_time=tc)  # fmt: skip
        return np.sum(np.log(sensors.allan_deviation(s, tau[on]) / target) ** 2)

    textbook = misfit(0.664 * f.values["bias_instability"] / math.sqrt(g_peak),
                      f.floor_tau / x_peak)  # fmt: skip
    assert misfit(*f.gauss_markov()) < textbook


def test_spec_from_fits_per_axis_and_what_it_leaves_out():
    rate = 100.0
    fits = {}
    for k, axis in enumerate(("gx", "gy", "gz")):
        y = allan.simulate(1 << 16, rate, random_walk=(1 + k) * 1e-5, seed=k)
        fits[axis] = allan.fit(allan.deviation(y[:, 0], rate, axes=(axis,)), axis)
    imu = allan_spec.imu_spec(fits)
    np.testing.assert_allclose(imu.gyro.axes("random_walk"), [1e-5, 2e-5, 3e-5], rtol=0.03)
    assert np.all(imu.accel.axes("random_walk") == 0) and np.all(imu.gyro.axes("bias") == 0)
    with pytest.raises(ValueError, match="gz"):
        allan_spec.imu_spec({"gx": fits["gx"], "gy": fits["gy"]})
    with pytest.raises(ValueError, match="wheel"):
        allan_spec.imu_spec({"wheel": fits["gx"]})
    assert any("turn-on bias" in n for n in allan_spec.notes(fits))


def test_float32_input_is_computed_in_float64():
    y = allan.simulate(10_000, 10.0, random_walk=1e-3, seed=2)[:, 0]
    a32 = allan.deviation(y.astype(np.float32), 10.0)
    a64 = allan.deviation(y.astype(np.float32).astype(np.float64), 10.0)
    assert a32.deviation.dtype == np.float64
    np.testing.assert_array_equal(a32.deviation, a64.deviation)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: allan.deviation(np.ones(10), 0.0), "rate_hz=0.0"),
        (lambda: allan.deviation(np.ones((3, 2, 2)), 1.0), "shape"),
        (lambda: allan.deviation(np.array([1.0, np.inf, 2.0]), 1.0), "infinite"),
        (lambda: allan.deviation(np.ones(10), 1.0, m=np.array([0, 2])), "m="),
        (lambda: allan.deviation(np.ones(10), 1.0, axes=("a", "b")), "axes="),
        (lambda: allan.deviation(np.full(10, np.nan), 1.0), "no valid sample"),
        (lambda: allan.tau_grid(100, per_octave=0), "per_octave=0"),
        (
            lambda: allan.tau_grid(100, per_octave=1000),
            "per_octave=1000; expected an integer from 1 to 64",
        ),
        (lambda: allan.edf(100, 2, 3), "alpha="),
        (lambda: allan.chi2_interval(np.array([3.0]), 1.5), "confidence=1.5"),
        (lambda: allan.simulate(1, 1.0), "samples=1"),
        (lambda: allan.simulate(10, 1.0, random_walk=-1.0), "random_walk=-1.0"),
    ],
)
def test_bad_input_is_a_value_error_naming_it(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_fit_refuses_too_few_points_and_unknown_terms():
    ad = allan.deviation(np.random.default_rng(0).standard_normal(16), 1.0)
    with pytest.raises(ValueError, match="usable averaging times"):
        allan.fit(ad)
    ad = allan.deviation(np.random.default_rng(0).standard_normal(4096), 1.0)
    with pytest.raises(ValueError, match="terms="):
        allan.fit(ad, terms=("flicker",))
    with pytest.raises(ValueError, match="axis='gq'"):
        allan.fit(ad, "gq")
    with pytest.raises(ValueError, match="tau_range"):
        allan.fit(ad, tau_range=(10.0, 1.0))
