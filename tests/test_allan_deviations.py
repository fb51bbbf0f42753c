"""The deviations of the time and frequency field (inspro.allan.variances) against the
handbook's test values (NIST SP 1065, the NBS14 10-point set), against allantools on a long
log, and their degrees of freedom against the spread of the estimates over many logs made by
a generator of our own (white phase, white rate, random-walk rate: each a sum of
independent normal samples), against Greenhall & Riley's algorithm (as allantools implements
it) where the sampling no longer matters, and against their own full-resolution sums."""

import allantools
import numpy as np
import pytest

from inspro.allan import variances
from inspro.allan.variances import KINDS, deviation_edf, deviations

# NBS14, the 10-point phase set's frequency data (NIST SP 1065, 2008, section 12.4), tau0 = 1
NBS14 = np.array([892.0, 809.0, 823.0, 798.0, 671.0, 644.0, 883.0, 903.0, 677.0])
# its published deviations (SP 1065, table 31): kind -> {m: value}
PUBLISHED = {
    "adev": {1: 91.22945, 2: 115.8082},
    "oadev": {2: 85.95287},
    "mdev": {2: 74.78849},
    "tdev": {1: 52.67135, 2: 86.35831},
    "hdev": {1: 70.80608, 2: 116.7980},
    "totdev": {2: 93.90379},
}


@pytest.mark.parametrize("kind", sorted(PUBLISHED))
def test_each_deviation_of_nbs14_is_the_handbooks(kind):
    want = PUBLISHED[kind]
    d = deviations(NBS14, 1.0, kind, m=sorted(want))
    np.testing.assert_allclose(d.deviation[0], [want[m] for m in sorted(want)], rtol=2e-7)


def test_every_deviation_equals_allantools_on_a_long_log():
    rng = np.random.default_rng(7)
    y = rng.standard_normal(6000) + 0.02 * np.cumsum(rng.standard_normal(6000))  # white + RW
    reference = {
        "adev": allantools.adev, "oadev": allantools.oadev, "mdev": allantools.mdev,
        "tdev": allantools.tdev, "hdev": allantools.hdev, "ohdev": allantools.ohdev,
        "totdev": allantools.totdev,
    }  # fmt: skip
    for kind, ref in reference.items():
        d = deviations(y, 50.0, kind, per_octave=2)
        taus, dev, _err, n = ref(y, rate=50.0, data_type="freq", taus=d.tau)
        k = np.searchsorted(d.tau, taus)
        assert len(k) >= len(d.tau) - 3, kind  # allantools leaves out the last one to three
        np.testing.assert_allclose(d.deviation[0, k], dev, rtol=1e-12, err_msg=kind)
        np.testing.assert_array_equal(d.terms[k], n, err_msg=kind)


# the generator: rate samples of each power-law type from independent normal samples
_GENERATE = {
    2: lambda z: np.diff(z, axis=0),  # white phase (PM): its rate is the phase's difference
    0: lambda z: z[1:],  # white rate (FM): an angle random walk
    -2: lambda z: np.cumsum(z[1:], axis=0),  # random-walk rate: a rate random walk
}


@pytest.mark.parametrize("alpha", sorted(_GENERATE))
def test_the_edf_is_the_spread_of_the_estimates_over_many_logs(alpha):
    """For each kind and noise type, 4000 logs of 256 samples: 2 mean^2 / var of the
    variance estimates is the EDF within its sampling band (relative SE ~ sqrt(2 / 4000)
    ~ 2.3 %: 10 % is four of them)."""
    logs = _GENERATE[alpha](np.random.default_rng(11 + alpha).standard_normal((257, 4000)))
    for kind in KINDS:
        ms = [1, 4, 16] if kind != "totdev" or alpha <= 0 else []
        if not ms:
            continue  # totdev's EDF for phase noise is an approximation (documented)
        d = deviations(logs, 1.0, kind, m=ms, alpha=alpha)
        v = d.deviation**2
        empirical = 2 * v.mean(axis=0) ** 2 / v.var(axis=0)
        np.testing.assert_allclose(d.edf[0], empirical, rtol=0.10, err_msg=f"{kind} {alpha}")


@pytest.mark.parametrize("kind", ["adev", "mdev", "hdev", "ohdev"])
def test_the_edf_agrees_with_greenhall_where_the_sampling_no_longer_matters(kind):
    """m >= 64 on a 20,001-point log (below, the sampled process differs from the
    continuous one: up to 13 % at m = 4, where the Monte Carlo above sides with ours), every
    noise type (flicker included, which the
    generator above does not make): within 1 % of Greenhall & Riley's continuous-time
    algorithm (2 % for flicker phase noise, whose variance depends on the high-frequency
    cut-off: there the box-averaged sampling of ours); and the coarse resolution the long taus use is the full one's to 5e-4."""
    d = 3 if kind in ("hdev", "ohdev") else 2
    n = 20_000
    for alpha in (2, 1, 0, -1, -2):
        for m in (64, 512):
            ours = deviation_edf(kind, m, n, alpha)
            ref = allantools.ci.edf_greenhall(
                alpha, d, m, n + 1, overlapping=kind in ("mdev", "ohdev"), modified=kind == "mdev"
            )
            rel = 0.02 if alpha == 1 else 0.01  # flicker phase: the high-frequency cut-off
            assert ours == pytest.approx(float(ref), rel=rel), (kind, alpha, m)
        full = deviation_edf(kind, 512, n, alpha, resolution=10**9)
        assert deviation_edf(kind, 512, n, alpha) == pytest.approx(full, rel=5e-4)


def test_totdev_and_oadev_edf_are_the_handbooks_formulas():
    """totdev: b N / m - c of SP 1065 table 7 (as allantools writes it), at m = 1 the
    OADEV's; oadev: table 5."""
    for alpha in (0, -1, -2):
        for m in (1, 8, 100):
            if m == 1:
                assert deviation_edf("totdev", 1, 1000, alpha) == deviation_edf(
                    "oadev", 1, 1000, alpha
                )
                continue
            ref = allantools.ci.edf_totdev(1001, m, alpha)
            assert deviation_edf("totdev", m, 1000, alpha) == pytest.approx(ref, rel=1e-12)
            ref = max(1.0, allantools.edf_simple(1001, m, alpha))  # at least one
            assert deviation_edf("oadev", m, 1000, alpha) == pytest.approx(ref, rel=1e-12)


def test_intervals_and_noise_types_read_from_the_curves():
    rng = np.random.default_rng(5)
    white = deviations(rng.standard_normal((1 << 14, 1)), 100.0, "mdev")
    assert np.all(white.alpha[0, 1:-3] == 0)  # white rate: MVAR ~ 1 / tau
    phase = deviations(np.diff(rng.standard_normal((1 << 14) + 1)), 100.0, "mdev")
    assert np.all(phase.alpha[0, :-3] == 2)  # white phase, which AVAR cannot tell from flicker
    lo, hi = white.interval(0.95)
    assert np.all(lo < white.deviation) and np.all(white.deviation < hi)


def test_decade_and_all_taus_are_the_estimates_at_those_factors():
    y = np.random.default_rng(8).standard_normal(1200)
    decade = deviations(y, 10.0, "ohdev", taus="decade")
    assert decade.m.tolist() == [1, 2, 5, 10, 20, 50, 100, 200]  # 3 m <= 1200
    every = deviations(y, 10.0, "ohdev", taus="all")
    assert every.m.tolist() == list(range(1, 401))
    np.testing.assert_array_equal(every.deviation[0, decade.m - 1], decade.deviation[0])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: deviations(NBS14, 1.0, "mdev", taus="decades"), "taus='decades'; expected"),
        (lambda: deviations(np.r_[NBS14, np.nan], 1.0, "mdev"), "NaN or infinite values; mdev"),
        (lambda: deviations(NBS14, 1.0, "avar"), "kind='avar'; expected one of adev"),
        (lambda: deviations(NBS14, 1.0, "mdev", m=[4]), r"m=\[4\]; expected integers in \[1, 3\]"),
        (lambda: deviations(NBS14, 0.0, "adev"), "rate_hz=0.0; expected a sample rate > 0"),
        (lambda: deviation_edf("mdev", 4, 100, 3), "alpha=3; expected one of"),
    ],
)
def test_bad_input_is_a_value_error_naming_it(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_the_module_lists_what_it_defines():
    assert set(variances.__all__) == {"KINDS", "Deviations", "deviation_edf", "deviations"}


def test_inspro_allan_prints_the_deviation_asked_for_as_the_api_computes_it(tmp_path, capsys):
    """--deviation hdev: the JSON's values and intervals are the API's; a log with a gap is
    refused in one line (exit 2), naming the flag."""
    import json

    from inspro import units
    from inspro.cli import main

    rng = np.random.default_rng(9)
    rates = 0.1 * rng.standard_normal((4096, 3))  # deg/s, white
    path = tmp_path / "log.npy"
    np.save(path, rates)
    argv = ["allan", str(path), "--rate", "100Hz", "--columns", "gx,gy,gz", "--units",
            "gyro=deg/s", "--deviation", "hdev"]  # fmt: skip
    assert main([*argv, "--json"]) == 0
    got = json.loads(capsys.readouterr().out)["deviation"]
    d = deviations(rates * units.DEG, 100.0, "hdev", axes=("gx", "gy", "gz"))
    lo, hi = d.interval(0.95)
    assert got["kind"] == "hdev" and got["axes"]["gy"]["unit"] == "rad/s"
    np.testing.assert_allclose(got["axes"]["gy"]["value"], d.deviation[1], rtol=1e-12)
    np.testing.assert_allclose(got["axes"]["gy"]["low"], lo[1], rtol=1e-12)
    np.testing.assert_allclose(got["axes"]["gy"]["high"], hi[1], rtol=1e-12)
    assert main(argv) == 0
    assert "Hadamard deviation (non-overlapping) (hdev), 95 % intervals" in capsys.readouterr().out
    rates[100, 0] = np.nan
    np.save(path, rates)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "--deviation hdev: data has NaN" in err and len(err.splitlines()) == 1
