"""Tuning the filter by gradient, against checks that do not come from the optimiser: the
matched filter is the optimum (the Kalman gain minimises the true covariance), a grid over
the knobs finds nothing better, the tuned filter's exact covariance is what the tuning
reports and is consistent, and the Monte Carlo of the actual filter agrees that the tuned
filter beats the given one and a 10x-inflated one."""

import dataclasses
import re

import jax
import numpy as np
import pytest

from inspro import Scenario, aided, sensors, units
from inspro.aided import tune_plan
from inspro.local_level import Legs

LAT = 45 * units.DEG
MATCHED = sensors.IMUSpec.from_datasheet(
    gyro_bias="1 deg/h", arw="0.1 deg/sqrt(h)", accel_bias="1 mg", vrw="0.05 m/s/sqrt(h)"
)
INIT = aided.InitialUncertainty(attitude=(1e-3, 1e-3, 0.02), velocity=0.1, position=2.0)
GNSS = aided.GNSSPosition(sigma=2.0, outages=[(90.0, 120.0)])
STILL = Scenario(MATCHED, LAT, duration=120.0, initial=INIT)
NAME = GNSS.name


def test_the_matched_filter_is_the_optimum_and_the_tuner_returns_to_it_from_3x_off():
    """With the filter's model the truth, every knob's derivative is zero there and the
    tuning returns the true values (to 1e-3) from a start three times off in each."""
    true = {NAME: 2.0, "arw": MATCHED.gyro.random_walk, "gyro_bias": MATCHED.gyro.bias}
    knobs = {NAME: (0.5, 8.0), "arw": (1e-6, 1e-3), "gyro_bias": (1e-7, 1e-4)}
    start = {NAME: 6.0, "arw": 3 * true["arw"], "gyro_bias": true["gyro_bias"] / 3}
    t = aided.tune_filter(STILL, aided.Aiding([GNSS]), knobs=knobs, start=start, consistency=None)
    assert t.converged, t.message
    np.testing.assert_allclose(t.after, [true[k] for k in t.knobs], rtol=1e-3)
    np.testing.assert_allclose(t.before, [true[k] for k in t.knobs], rtol=1e-12)
    assert t.objective_after == pytest.approx(t.objective_before, rel=1e-9)
    assert np.max(np.abs(t.gradient * t.after)) < 1e-6 * t.objective_after  # d / d ln knob
    assert t.truths[0].ratio_after == pytest.approx(1.0, abs=1e-5)  # the filter is the truth


def test_a_knob_for_one_axis_finds_that_axis_true_value():
    """The truth's x gyro has 3x the datasheet ARW, the filter assumes the datasheet on every
    axis (otherwise the truth): tuning arw_x alone returns the true x value (the matched
    filter is the optimum) and leaves the other axes as they were."""
    n = MATCHED.gyro.random_walk
    truth = dataclasses.replace(
        MATCHED, gyro=dataclasses.replace(MATCHED.gyro, random_walk=np.array([3 * n, n, n]))
    )
    aiding = aided.Aiding([GNSS], aided.FilterDesign(imu=MATCHED))
    t = aided.tune_filter(STILL.replace(imu=truth), aiding, knobs={"arw_x": (1e-6, 1e-3)},
                          consistency=None)  # fmt: skip
    assert t.converged, t.message
    assert t.after[0] == pytest.approx(3 * n, rel=1e-3) and t.before[0] == pytest.approx(n)
    np.testing.assert_allclose(t.filter.imu.gyro.axes("random_walk"), [t.after[0], n, n])
    with pytest.raises(ValueError, match="'arw' and 'arw_x' both set the gyro random_walk"):
        aided.tune_filter(STILL, aiding, knobs={"arw": (1e-6, 1e-3), "arw_x": (1e-6, 1e-3)})


def _wander():
    """A car: north at 15 m/s, a left and a right turn, a long straight."""
    return Legs.build(
        LAT, [(20.0, 15.0, 0.0), (10.0, None, 1.57), (30.0, None, 0.0), (10.0, None, -1.57),
              (50.0, None, 0.0)],
    )  # fmt: skip


#: a truth the filter does not model: scale factors and Gauss-Markov instabilities
MISMATCHED = sensors.IMUSpec.from_datasheet(
    gyro_bias="1 deg/h", gyro_instability="3 deg/h", gyro_correlation_time="60 s",
    arw="0.1 deg/sqrt(h)", accel_bias="1 mg", accel_instability="0.3 mg",
    accel_correlation_time="60 s", vrw="0.05 m/s/sqrt(h)", gyro_scale_factor="1000 ppm",
    accel_scale_factor="1000 ppm",
)  # fmt: skip
OUTAGE = aided.GNSSPosition(sigma=2.0, outages=[(90.0, 120.0)])


def _inflated(imu, k=10.0):
    """The usual rule: the filter's random walks k times the datasheet's."""
    return aided.FilterDesign(
        imu=sensors.IMUSpec(
            gyro=dataclasses.replace(imu.gyro, random_walk=k * imu.gyro.random_walk),
            accel=dataclasses.replace(imu.accel, random_walk=k * imu.accel.random_walk),
        )
    )


def test_a_tuned_filter_beats_the_given_and_the_inflated_one_and_stays_consistent():
    """The exact covariance of the returned filter design is what the tuning reports; it
    beats the given tuning and the 10x rule at the outage's end, and its position sigma is
    never smaller than the true one (the consistency the tuning was held to). The Monte
    Carlo of the actual filter (simulated missions) agrees: the tuned filter's sample DRMS
    at the outage's end is below the given filter's, each within the sampling band of its
    exact covariance (chi-square, 99.9 %)."""
    from scipy import stats

    scenario = Scenario(MISMATCHED, _wander(), initial=INIT)
    given = aided.FilterDesign(imu=MATCHED)  # constant biases, no scale factors
    knobs = {  # four knobs (without the accelerometer's rate random walk: 18 s, not 30 s)
        "arw": (1e-6, 1e-2),  # the priors: the truth's instability adds to its bias variance
        "gyro_bias": (1e-7, 1e-3),
        "accel_bias": (1e-4, 1e-1),
        "gyro_rate_random_walk": (1e-9, 1e-4),  # the process noise that follows a drift
    }
    t = aided.tune_filter(scenario, aided.Aiding([OUTAGE], given), knobs=knobs, time=120.0)
    assert t.converged, t.message
    runs = {
        name: aided.aided_covariance(scenario, aided.Aiding([OUTAGE], f), budget=False)
        for name, f in (("given", given), ("10x", _inflated(MATCHED)), ("tuned", t.filter))
    }
    r95 = {k: c.outages[0].r95 for k, c in runs.items()}
    assert r95["tuned"] == pytest.approx(t.objective_after, rel=1e-9)
    assert r95["given"] == pytest.approx(t.objective_before, rel=1e-9)
    assert r95["tuned"] < 0.95 * r95["10x"] < 0.95 * r95["given"], r95
    assert np.max(runs["tuned"].consistency[1:]) <= 1 + 1e-6
    assert np.max(runs["given"].consistency[1:]) > 1.5  # the given filter is overconfident
    assert t.truths[0].ratio_before == pytest.approx(np.max(runs["given"].consistency[1:]))
    n = 1500
    drms = {}
    for name, f in (("given", given), ("tuned", t.filter)):
        mc = aided.aided_monte_carlo(
            jax.random.PRNGKey(7), scenario, aided.Aiding([OUTAGE], f), n_samples=n
        )
        k = mc.covariance.index(120.0)
        exact = mc.covariance.drms[k] ** 2
        # the sum of two squared normals: between n and 2n degrees of freedom (a circle);
        # the n-dof band is the wider, so it holds for any ellipse
        lo, hi = (stats.chi2.ppf(q, n) / n for q in (5e-4, 1 - 5e-4))
        assert lo * exact < mc.drms[k] ** 2 < hi * exact, name
        drms[name] = mc.drms[k]
    assert drms["tuned"] < 0.9 * drms["given"], drms


def test_gauss_markov_bias_states_tuned_are_the_matched_filter():
    """The truth's gyro bias is a Gauss-Markov drift (30 deg/h, 60 s, no turn-on bias); the
    datasheet filter carries a constant 30 deg/h bias. With gauss_markov=("gyro",) its gyro
    bias states become Gauss-Markov and the tuner, freeing their instability and
    correlation time, returns the truth's (1e-6): the matched filter is the optimum, and the
    tuned objective is the matched filter's own aided covariance (1e-9), below the datasheet
    filter's."""
    truth = sensors.IMUSpec.from_datasheet(
        gyro_instability="30 deg/h", gyro_correlation_time="60 s", arw="0.1 deg/sqrt(h)",
        accel_bias="1 mg", vrw="0.05 m/s/sqrt(h)",
    )  # fmt: skip
    datasheet = sensors.IMUSpec.from_datasheet(
        gyro_bias="30 deg/h", arw="0.1 deg/sqrt(h)", accel_bias="1 mg", vrw="0.05 m/s/sqrt(h)"
    )
    scenario = STILL.replace(imu=truth)
    knobs = {"gyro_instability": (1e-7, 1e-2), "gyro_correlation_time": (5.0, 2000.0)}
    aiding = aided.Aiding([GNSS], aided.FilterDesign(imu=datasheet))
    t = aided.tune_filter(scenario, aiding, knobs=knobs, gauss_markov=("gyro",), consistency=None)
    assert t.converged, t.message
    np.testing.assert_allclose(t.after, [truth.gyro.instability, 60.0], rtol=1e-6)
    matched = aided.aided_covariance(scenario, aided.Aiding([GNSS])).outages[0].r95
    assert t.objective_after == pytest.approx(matched, rel=1e-9)
    assert t.covariance_after.r95[-1] == pytest.approx(matched, rel=1e-9)  # a fresh run
    assert t.objective_before > 1.2 * t.objective_after  # the datasheet filter, as given
    with pytest.raises(ValueError, match="gauss_markov=\\('yaw',\\)"):
        aided.tune_filter(scenario, aiding, knobs=knobs, gauss_markov=("yaw",))


def _matched_with(sigma, k):
    """The matched filter assuming GNSS noise ``sigma`` [m] and gyro bias rate random walk
    ``k`` [SI]: a point of the two-knob grids."""
    gyro = dataclasses.replace(MATCHED.gyro, rate_random_walk=k)
    return aided.FilterDesign(
        imu=dataclasses.replace(MATCHED, gyro=gyro), measurement_sigma={NAME: sigma}
    )


def test_robust_tuning_minimises_the_worst_truth_and_a_grid_finds_nothing_better():
    """Two truths (the spec sheet's typical and worst gyro bias instability) and two knobs:
    the worst of the two at the tuned point is within 1 % of the best on a 7 x 7 grid, and
    below the worst of the filter as given."""
    typ = sensors.IMUSpec.from_datasheet(
        gyro_bias="1 deg/h", gyro_instability="1 deg/h", gyro_correlation_time="60 s",
        arw="0.1 deg/sqrt(h)", accel_bias="1 mg", vrw="0.05 m/s/sqrt(h)",
    )  # fmt: skip
    hot = dataclasses.replace(typ, gyro=dataclasses.replace(typ.gyro, instability=5e-5))
    knobs = {NAME: (0.5, 8.0), "gyro_rate_random_walk": (1e-9, 1e-4)}
    aiding = aided.Aiding([GNSS], aided.FilterDesign(imu=MATCHED))
    scenario = STILL.replace(imu=typ)
    t = aided.tune_filter(scenario, aiding, knobs=knobs, truths=[hot], consistency=None)
    assert t.converged, t.message
    assert t.objective_after == pytest.approx(max(r.objective_after for r in t.truths))
    assert t.objective_after < t.objective_before

    def worst(sigma, k):
        f = _matched_with(sigma, k)
        return max(
            aided.aided_covariance(s, aided.Aiding([GNSS], f), budget=False).r95[-1]
            for s in (scenario, scenario.replace(imu=hot))
        )

    grid = [worst(s, k) for s in np.geomspace(0.5, 8.0, 7) for k in np.geomspace(1e-9, 1e-4, 7)]
    assert t.objective_after <= 1.01 * min(grid)
    assert worst(*t.after) == pytest.approx(t.objective_after, rel=1e-9)


def test_robust_tuning_over_two_missions_serves_both_and_beats_each_missions_own_tuning():
    """Two missions for one filter: the stationary one (GNSS 2 m, a 30 s outage) and one at
    60 deg N with a better receiver (0.5 m) and a 50 s outage. The filter's assumed GNSS
    noise cannot match both: the worst of the two, tuned, is each mission's own exact
    covariance with the tuned filter (aided_covariance, at that mission's outage end), no
    worse than either mission's own tuning flown on both, and a 5 x 5 grid finds nothing 1 %
    better."""
    typ = sensors.IMUSpec.from_datasheet(
        gyro_bias="1 deg/h", gyro_instability="1 deg/h", gyro_correlation_time="60 s",
        arw="0.1 deg/sqrt(h)", accel_bias="1 mg", vrw="0.05 m/s/sqrt(h)",
    )  # fmt: skip
    knobs = {NAME: (0.2, 8.0), "gyro_rate_random_walk": (1e-9, 1e-4)}
    first = (STILL.replace(imu=typ), aided.Aiding([GNSS], aided.FilterDesign(imu=MATCHED)))
    fine = aided.GNSSPosition(sigma=0.5, outages=[(100.0, 150.0)])
    second = (Scenario(typ, 60 * units.DEG, duration=150.0, initial=INIT), aided.Aiding([fine]))
    t = aided.tune_filter(*first, knobs=knobs, truths=[second], consistency=None)
    assert t.converged, t.message
    assert [r.name for r in t.truths] == ["truth", "mission 2"]
    assert [r.time for r in t.truths] == [120.0, 150.0]

    def on_both(sigma, k):
        f = _matched_with(sigma, k)
        return [
            aided.aided_covariance(s, aided.Aiding(a.measurements, f), budget=False).r95[-1]
            for s, a in (first, second)
        ]

    np.testing.assert_allclose(on_both(*t.after), [r.objective_after for r in t.truths], rtol=1e-9)
    assert t.objective_after == pytest.approx(max(r.objective_after for r in t.truths))
    for alone in (first, second):
        own = aided.tune_filter(*alone, knobs=knobs, consistency=None)
        assert own.converged, own.message
        assert t.objective_after <= max(on_both(*own.after)) * (1 + 1e-9)
    grid = [
        max(on_both(s, k)) for s in np.geomspace(0.2, 8.0, 5) for k in np.geomspace(1e-9, 1e-4, 5)
    ]
    assert t.objective_after <= 1.01 * min(grid)
    assert t.after[0] > 0.5 * (1 + 1e-3)  # the compromise is not the fine receiver's own
    with pytest.raises(ValueError, match=r"truths\[0\] = \(1, 2\); expected"):
        aided.tune_filter(*first, knobs=knobs, truths=[(1, 2)])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"knobs": {"gyro_bais": (1e-7, 1e-4)}}, "'gyro_bais' is not a knob .*'gyro_bias'"),
        ({"knobs": {"arw": (1e-3, 1e-6)}}, r"knobs\['arw'\]=\(0.001, 1e-06\); expected 0 <"),
        ({"knobs": {"arw": 1e-3}}, r"knobs\['arw'\]=0.001; expected \(lower, upper\)"),
        ({"knobs": {}}, "knobs={}; expected"),
        ({"consistency": -0.1}, "consistency=-0.1; expected a margin >= 0 or None"),
        ({"robust": "best"}, "robust='best'; expected 'worst' or 'mean'"),
        ({"truths": ["tactical"]}, r"truths\[0\] = 'tactical'; expected an inspro.sensors.IMUSpec"),
        ({"start": {"vrw": 1.0}}, r"start names \['vrw'\], which are not knobs"),
        ({"statistic": "cep95"}, "statistic='cep95'; expected one of"),
        ({"time": 7.5}, r"time=7.5 s is not on the grid"),
    ],
)
def test_bad_tuning_inputs_are_refused_naming_the_argument(kwargs, match):
    args = {"knobs": {"arw": (1e-6, 1e-3)}, **kwargs}
    with pytest.raises(ValueError, match=match):
        aided.tune_filter(STILL, aided.Aiding([GNSS]), **args)


MISSION = """
[mission]
step = "1 s"
duration = "120 s"
[trajectory]
latitude = "45 deg"
[imu.gyro]
bias = "1 deg/h"
instability = "3 deg/h"
correlation_time = "60 s"
random_walk = "0.1 deg/sqrt(h)"
[imu.accel]
bias = "1 mg"
[initial]
attitude = "1 mrad"
[[aid]]
type = "gnss-position"
sigma = "2 m"
rate = "1 Hz"
outages = [["90 s", "120 s"]]
[filter.imu.gyro]
bias = "1 deg/h"
random_walk = "0.1 deg/sqrt(h)"
[filter.imu.accel]
bias = "1 mg"
[tune]
knobs = [
  {knob = "gyro_bias", lower = "0.01 deg/h", upper = "100 deg/h"},
  {knob = "gyro_rate_random_walk", lower = "0.001 deg/h/sqrt(h)", upper = "1000 deg/h/sqrt(h)"},
]
"""


def _cli(capsys, *argv):
    from inspro.cli import main

    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_inspro_tune_prints_writes_a_mission_that_runs_to_its_numbers(tmp_path, capsys):
    """The command on the docstring's case (stationary, a drifting gyro bias the filter
    holds constant): its --json is the API's tuning; the mission it writes runs under
    inspro aided to the tuned R95 (1e-9) and is consistent; plot and CSV are written."""
    import json

    path = tmp_path / "still.toml"
    path.write_text(MISSION)
    out, png, csv = tmp_path / "tuned.toml", tmp_path / "t.png", tmp_path / "t.csv"
    code, text, _ = _cli(capsys, "tune", str(path), "--out", str(out), "--plot", str(png),
                         "--csv", str(csv))  # fmt: skip
    assert code == 0, text
    assert "R95 at 2 min" in text and "gyro_rate_random_walk  deg/h/sqrt(h)" in text
    assert png.stat().st_size > 10_000 and csv.read_text().startswith("time_s")
    code, js, _ = _cli(capsys, "tune", str(path), "--json")
    result = json.loads(js)
    mission = aided.load_mission(path)
    t = aided.tune_filter(
        mission.scenario, mission.aiding,
        knobs={"gyro_bias": (0.01 * units.DEG_PER_HOUR, 100 * units.DEG_PER_HOUR),
               "gyro_rate_random_walk": (1e-3 * units.parse("1 deg/h/sqrt(h)"),
                                         1e3 * units.parse("1 deg/h/sqrt(h)"))},
    )  # fmt: skip
    assert result["converged"] and t.converged
    assert result["objective_after_m"] == pytest.approx(t.objective_after, rel=1e-9)
    assert result["truths"][0]["ratio_before"] > 1.05  # overconfident as given
    code, js, _ = _cli(capsys, "aided", str(out), "--json")
    assert code == 0
    assert json.loads(js)["outages"][0]["r95_m"] == pytest.approx(t.objective_after, rel=1e-9)
    assert aided.aided_covariance(*_loaded(out)).consistency[1:].max() <= 1 + 1e-6


def _loaded(path):
    m = aided.load_mission(path)
    return m.scenario, m.aiding


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (('knob = "gyro_bias"', 'knob = "gyro_bais"'), "knob = 'gyro_bais'; expected one of"),
        (('lower = "0.01 deg/h"', 'lower = "0.01 m"'), r"knobs\[0\].lower"),
        (("[tune]", "[tune]\nconsistency = -1"), "consistency = -1 must be a margin >= 0"),
        (("[tune]", "[tune]\nrobust = 'best'"), "robust = 'best'; expected worst or mean"),
        (("[tune]", "[tune]\ntruths = [{grade = 'nope'}]"), r"truths\[0\]: unknown grade"),
        (("[tune]", "[tune]\nmissions = ['m.toml']"), r"missions = \['m.toml'\] must be a list of"),
        (("[tune]", "[tune]\nmissions = [{file = 'none.toml'}]"), r"none.toml"),
    ],
)
def test_inspro_tune_refuses_a_bad_tune_table_in_one_line(tmp_path, capsys, change, match):
    path = tmp_path / "still.toml"
    path.write_text(MISSION.replace(*change))
    code, _, err = _cli(capsys, "tune", str(path))
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert re.search(match, err), err


def test_a_prior_knob_finds_the_true_initial_uncertainty_and_the_file_keeps_it(tmp_path):
    """The filter assumes 3x the true initial tilt (otherwise the truth): tuning initial_tilt
    returns the true value to 1e-3 (the matched filter is the optimum); the tuned mission
    file carries it in [filter.initial] and runs to the tuned R95."""
    true = INIT.axes("attitude")[0]
    wrong = aided.InitialUncertainty(attitude=(3 * true, 3 * true, 0.02), velocity=0.1,
                                     position=2.0)  # fmt: skip
    aiding = aided.Aiding([GNSS], aided.FilterDesign(initial=wrong))
    t = aided.tune_filter(STILL, aiding, knobs={"initial_tilt": (1e-5, 1e-1)}, consistency=None)
    assert t.converged, t.message
    assert t.before[0] == pytest.approx(3 * true) and t.after[0] == pytest.approx(true, rel=1e-3)
    np.testing.assert_allclose(t.filter.initial.axes("attitude"), [t.after[0], t.after[0], 0.02])
    c = aided.aided_covariance(STILL, aided.Aiding([GNSS], t.filter), budget=False)
    assert c.r95[-1] == pytest.approx(t.objective_after, rel=1e-9)
    text = MISSION.replace(
        "[filter.imu.gyro]", '[filter.initial]\nattitude = "3 mrad"\n[filter.imu.gyro]'
    )
    text = text.split("[tune]")[0] + (
        '[tune]\nconsistency = false\nknobs = [{knob = "initial_tilt", lower = "0.01 mrad", '
        'upper = "100 mrad"}]\n'
    )
    path, out = tmp_path / "m.toml", tmp_path / "tuned.toml"
    path.write_text(text)
    mission, plan = tune_plan.load_tune(path)
    tuned = tune_plan.tune_mission(mission, plan)
    out.write_text(tune_plan.tuned_mission_text(path, tuned, out))
    again = aided.load_mission(out)
    assert again.filter.initial.axes("attitude")[0] == pytest.approx(tuned.after[0], rel=1e-12)
    assert again.run(budget=False).r95[-1] == pytest.approx(tuned.objective_after, rel=1e-9)
