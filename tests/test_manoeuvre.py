"""Designing the manoeuvre before an outage (inspro.aided.design_motion) against checks
that do not come from the optimiser: a grid search over the same two parameters, the
physics of heading observability, a parameter the objective does not depend on."""

import dataclasses
import itertools
import json
import re
from pathlib import Path

import numpy as np
import pytest

from inspro import aided, sensors
from inspro.local_level import Legs

IMU = sensors.IMUSpec.from_datasheet(gyro_bias="1 deg/h", accel_bias="0.3 mg")
GNSS = aided.GNSSPosition(sigma=1.0, rate=0.5, outages=[(60.0, 90.0)])
KW = dict(
    measurements=[GNSS],
    initial=aided.InitialUncertainty(attitude=(1e-3, 1e-3, 0.1), velocity=0.1, position=1.0),
    step=2.0,
    duration=90.0,
)
# 10 m/s from the start, straight for a minute (no horizontal acceleration: the heading's
# 0.1 rad unseen), then the road turns 90 deg in the 30 s tunnel; a last leg past the end
STRAIGHT = Legs.build(
    0.7, [(30.0, 10.0, 0.0), (30.0, None, 0.0), (30.0, None, 1.5708), (30.0, None, 0.0)], speed=10.0
)
FREE = [("turn", 0, -1.0, 1.0), ("turn", 1, -1.0, 1.0)]


@pytest.fixture(scope="module")
def designed():
    return aided.design_motion(IMU, STRAIGHT, free=FREE, starts=2, **KW)


def test_a_grid_search_finds_nothing_better_than_the_design(designed):
    assert designed.converged, designed.message
    value = aided.motion_statistic(IMU, STRAIGHT, time=90.0, **KW)
    grid = np.linspace(-1.0, 1.0, 20)
    best = min(
        float(value(dataclasses.replace(STRAIGHT, turn=STRAIGHT.turn.at[:2].set([a, b]))))
        for a in grid
        for b in grid
    )
    assert designed.objective_after <= best * (1 + 1e-9)
    assert best <= designed.objective_after * 1.01  # the grid comes within 1 % of it
    # and the numbers are the aided covariance's own
    assert designed.objective_after == pytest.approx(designed.covariance_after.r95[-1], rel=1e-12)
    assert designed.objective_before == pytest.approx(designed.covariance_before.r95[-1], rel=1e-12)


def test_turning_before_the_outage_makes_the_heading_observable(designed):
    """Straight at constant speed the specific force is -g only: a heading error psi_D
    does not show in the position, so GNSS cannot correct it. In the tunnel the road turns:
    the horizontal force v w there turns a heading error into a velocity error psi_D v w
    growing the position error unseen. A turn before the tunnel shows psi_D to the GNSS
    (the same force, while it measures): the design turns, the heading sigma at the outage
    start falls, and R95 at the tunnel's end with it."""
    assert np.max(np.abs(designed.after)) > 0.3  # it turns (rad)
    heading = designed.learnt()["heading"]
    assert heading[1] < 0.5 * heading[0]
    assert heading[0] == pytest.approx(0.1, rel=0.1)  # nearly unseen straight: the initial 0.1
    assert designed.objective_after < 0.9 * designed.objective_before
    for name, side, price in designed.active:  # a bound pressed on pushes the right way
        assert (price > 0) == (side == "lower"), (name, side, price)
    interior = [i for i, n in enumerate(designed.free) if n not in {a[0] for a in designed.active}]
    assert np.all(np.abs(designed.gradient[interior]) < 1e-5)  # m/rad: stationary inside


def test_a_parameter_the_outage_does_not_depend_on_is_left_alone():
    """The last leg's duration, past the end of the analysis, changes nothing: the design
    returns the given legs, converged, with a zero gradient."""
    d = aided.design_motion(IMU, STRAIGHT, free=[("duration", 3, 10.0, 200.0)], starts=1, **KW)
    assert d.converged
    assert d.after[0] == d.before[0] == 30.0
    assert d.gradient[0] == 0.0 and d.objective_after == d.objective_before


def test_a_vehicle_at_rest_that_may_not_move_is_returned_unchanged():
    """At rest with no speed, turn or climb free, the only free field a leg's duration:
    nothing moves whatever it is, the error dynamics are constant, and the design returns
    the given legs, converged, with a zero gradient."""
    still = Legs.build(0.7, [(40.0, 0.0, 0.0), (90.0, None, 0.0)])
    d = aided.design_motion(IMU, still, free=[("duration", 0, 10.0, 80.0)], starts=1, **KW)
    assert d.converged and d.after[0] == d.before[0] == 40.0
    assert d.gradient[0] == 0.0 and d.objective_after == d.objective_before
    assert d.objective_after == pytest.approx(d.covariance_before.r95[-1], rel=1e-12)


@pytest.mark.parametrize(
    "free, match",
    [
        ([("speed", 0, 0.0, 1.0)], "field 'speed'"),
        ([("turn", 4, -1.0, 1.0)], "leg 4 of turn; expected 0 to 3"),
        ([("turn", 0, 1.0, -1.0)], r"turn\[0\] bounds"),
        ([("turn", 0, 0.5, 1.0)], r"turn\[0\] = 0.0 rad in the given legs lies outside"),
        ([("duration", 0, 0.0, 40.0)], "must be > 0"),
        ([("turn", 0, -1.0, 1.0), ("turn", 0, -1.0, 1.0)], "named twice"),
        ([], "free is empty"),
        ([("duration", 2, 5.0, 40.0), ("duration", 3, 5.0, 40.0)], "legs last 70 s, less than"),
    ],
)
def test_bad_designs_are_refused_with_the_argument_named(free, match):
    with pytest.raises(ValueError, match=match):
        aided.design_motion(IMU, STRAIGHT, free=free, **KW)


MISSION = """
[mission]
step = "2 s"
duration = "90 s"
[trajectory]
latitude = "0.7 rad"
speed = "10 m/s"
legs = [{duration = "30 s", speed = "10 m/s"}, {duration = "30 s"},
        {duration = "30 s", turn = "1.5708 rad"}, {duration = "30 s"}]
[imu.gyro]
bias = "1 deg/h"
[imu.accel]
bias = "0.3 mg"
[initial]
attitude = ["1 mrad", "1 mrad", "0.1 rad"]
velocity = "0.1 m/s"
position = "1 m"
[[aid]]
type = "gnss-position"
sigma = "1 m"
rate = "0.5 Hz"
outages = [["60 s", "90 s"]]
[design]
starts = 2
free = [{leg = 1, field = "turn", lower = "-1 rad", upper = "1 rad"},
        {leg = 2, field = "turn", lower = "-1 rad", upper = "1 rad"}]
"""


def _cli(capsys, *argv):
    from inspro.cli import main

    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_inspro_design_prints_writes_a_mission_that_runs_to_its_numbers(tmp_path, capsys, designed):
    """The command on the file of the API's case: the same design; its --out runs under
    inspro aided to the designed R95 (1e-9); the plot and CSV are written."""
    path = tmp_path / "drive.toml"
    path.write_text(MISSION)
    out, png, csv = tmp_path / "designed.toml", tmp_path / "d.png", tmp_path / "d.csv"
    code, text, _ = _cli(capsys, "design", str(path), "--out", str(out), "--plot", str(png),
                         "--csv", str(csv))  # fmt: skip
    assert code == 0, text
    assert "R95 at 90 s" in text and "designed" in text and "heading" in text
    assert png.stat().st_size > 10_000 and csv.read_text().startswith("time_s")
    code, js, _ = _cli(capsys, "design", str(path), "--json")
    result = json.loads(js)
    assert result["converged"]
    assert result["objective_after_m"] == pytest.approx(designed.objective_after, rel=1e-9)
    assert [f["after"] for f in result["free"]] == pytest.approx(
        np.degrees(designed.after), abs=1e-6
    )
    code, js, _ = _cli(capsys, "aided", str(out), "--json")
    assert json.loads(js)["outages"][0]["r95_m"] == pytest.approx(
        designed.objective_after, rel=1e-9
    )


def test_inspro_design_that_does_not_converge_offers_no_design(tmp_path, capsys):
    path = tmp_path / "drive.toml"
    path.write_text(MISSION.replace("starts = 2", "starts = 1\nmax_iterations = 1"))
    out = tmp_path / "designed.toml"
    code, text, _ = _cli(capsys, "design", str(path), "--out", str(out))
    assert code == 1
    assert "no start converged" in text and "no design is offered" in text
    assert not out.exists()


@pytest.mark.parametrize(
    "change, match",
    [
        (('field = "turn", lower = "-1 rad"', 'field = "yaw", lower = "-1 rad"'), "field = 'yaw'"),
        (("leg = 2,", "leg = 9,"), r"leg 8 of turn; expected 0 to 3 \(legs count from 1"),
        (('lower = "-1 rad", upper = "1 rad"}]', 'lower = "-1 m", upper = "1 rad"}]'), "lower"),
        (("[design]", "[design]\nstatistic = 'R50'"), "statistic = 'R50'"),
    ],
)
def test_inspro_design_refuses_a_bad_design_table_in_one_line(tmp_path, capsys, change, match):
    path = tmp_path / "drive.toml"
    path.write_text(MISSION.replace(*change))
    code, _, err = _cli(capsys, "design", str(path))
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert re.search(match, err), err


def test_the_designed_drive_is_confirmed_by_the_filters_monte_carlo(designed):
    """The actual filter run on 2000 simulated drives of the designed legs: the sample
    variance of the north and east errors at the tunnel's exit inside the 99.9 % chi-square
    band of the covariance's (the design's numbers are the filtered system's, not the
    model's artefact)."""
    import jax
    from scipy import stats

    n = 2000
    mc = aided.aided_monte_carlo(jax.random.PRNGKey(3), IMU, designed.legs, n_samples=n, **KW)
    lo, hi = (stats.chi2.ppf(q, n) / n for q in (0.0005, 0.9995))
    k = mc.covariance.index(90.0)
    for i in (0, 1):
        ratio = mc.P[k, i, i] / mc.covariance.P[k, i, i]
        assert lo < ratio < hi, (i, ratio)
    assert mc.covariance.r95[k] == pytest.approx(designed.objective_after, rel=1e-12)


def test_a_limit_holds_and_its_shadow_price_is_the_objectives_derivative():
    """A turn-rate limit of 0.02 rad/s binds both free legs; SLSQP's multipliers, summed
    over the two (one limit moves both), equal the central difference of re-designs at
    0.02 -+ 1e-4 rad/s (2 %)."""

    def design(limit):
        return aided.design_motion(
            IMU, STRAIGHT, free=FREE, starts=2, limits={"turn_rate": limit}, **KW
        )

    d = design(0.02)
    assert d.converged
    assert np.all(np.abs(d.after) / 30.0 <= 0.02 * (1 + 1e-9))  # the limit holds
    prices = [p for _n, side, p in d.active if side == "limit"]
    assert len(prices) == 2 and all(p < 0 for p in prices)
    fd = (design(0.0201).objective_after - design(0.0199).objective_after) / 2e-4
    assert sum(prices) == pytest.approx(fd, rel=0.02)
    with pytest.raises(ValueError, match="limits: 'yaw_rate'"):
        aided.design_motion(IMU, STRAIGHT, free=FREE, limits={"yaw_rate": 1.0}, **KW)
    with pytest.raises(ValueError, match="turn_rate = -1"):
        aided.design_motion(IMU, STRAIGHT, free=FREE, limits={"turn_rate": -1.0}, **KW)


def test_the_rms_over_an_outage_and_the_worst_of_several_are_the_covariances():
    """over='rms' is the RMS of R95 over the steps after the outage began, over='worst' the
    largest R95 at the outages' ends: both equal those of aided_covariance (1e-12), and their
    gradients central differences of it (1e-5)."""
    gnss = aided.GNSSPosition(sigma=1.0, rate=0.5, outages=[(20.0, 30.0), (60.0, 90.0)])
    kw = {**KW, "measurements": [gnss]}
    c = aided.aided_covariance(IMU, STRAIGHT, **kw)
    inside = (c.t > 60.0) & (c.t <= 90.0)
    rms = aided.motion_statistic(IMU, STRAIGHT, over="rms", **kw)
    worst = aided.motion_statistic(IMU, STRAIGHT, over="worst", **kw)
    assert float(rms(STRAIGHT)) == pytest.approx(np.sqrt(np.mean(c.r95[inside] ** 2)), rel=1e-12)
    assert float(worst(STRAIGHT)) == pytest.approx(max(o.r95 for o in c.outages), rel=1e-12)
    moved = dataclasses.replace(STRAIGHT, turn=STRAIGHT.turn.at[0].set(0.4))
    _v, g = rms.value_and_grad(moved)

    def at(turn):
        m = dataclasses.replace(STRAIGHT, turn=STRAIGHT.turn.at[0].set(turn))
        r = aided.aided_covariance(IMU, m, **kw).r95
        return np.sqrt(np.mean(r[inside] ** 2))

    assert float(g.turn[0]) == pytest.approx((at(0.4 + 1e-4) - at(0.4 - 1e-4)) / 2e-4, rel=1e-5)
    with pytest.raises(ValueError, match="over='rms': no outage ends at 80 s"):
        aided.motion_statistic(IMU, STRAIGHT, over="rms", time=80.0, **kw)
    with pytest.raises(ValueError, match="over='mean'"):
        aided.motion_statistic(IMU, STRAIGHT, over="mean", **kw)


@pytest.mark.parametrize(
    "out, match",
    [
        ("/nonexistent-dir/d.toml", "does not exist"),
        ("d.txt", "ending in .toml"),
        (".", "directory"),
    ],
)
def test_inspro_design_refuses_a_bad_out_before_designing(tmp_path, capsys, out, match):
    path = tmp_path / "drive.toml"
    path.write_text(MISSION)
    code, _, err = _cli(capsys, "design", str(path), "--out", out)
    assert code == 2 and len(err.strip().splitlines()) == 1 and match in err, err


@pytest.mark.parametrize(
    "path",
    sorted(Path(__file__).parent.parent.glob("examples/*.toml"))
    + sorted(Path(__file__).parent.parent.glob("inspro/data/**/*.toml")),
    ids=lambda p: p.name,
)
def test_the_toml_writer_reads_back_equal(path):
    """The designed mission is written by _files.dump_toml: every example and built-in file
    through it reads back to the same tables, values and types."""
    import tomllib

    from inspro._files import dump_toml

    raw = tomllib.loads(path.read_text())
    assert tomllib.loads(dump_toml(raw)) == raw


def test_an_s_turn_makes_the_heading_observable_up_to_its_lateral_acceleration(tmp_path, capsys):
    """The aircraft alignment example (examples/aircraft-sturn-design.toml, one start):
    flying straight and level at constant speed it senses -g only, and a heading error does
    not show in the GNSS position or velocity. Weaving, its lateral acceleration
    a = v A (2 pi / P) cos(...) turns the heading error into a velocity error psi_D a that
    GNSS sees, so the larger a, the faster the heading is learnt: the design weaves as hard
    as the 0.3 g limit allows (v A 2 pi / P = 0.3 g at the design, the limit active with a
    negative price), the heading sigma falls more than 5x, and with it R95 at the end of the
    jamming, whose 90 deg turn turns a heading error into a velocity error. The written
    mission gives the design's heading sigma (1e-9), and the heading's gradient there is the
    central difference of the objective."""
    from inspro import units
    from inspro.aided.gradient import objective_series
    from inspro.aided.mission import load_mission

    example = Path(__file__).parent.parent / "examples" / "aircraft-sturn-design.toml"
    path = tmp_path / example.name
    path.write_text(example.read_text().replace("starts = 3", "starts = 1"))
    out, csv = tmp_path / "designed.toml", tmp_path / "d.csv"
    code, js, _ = _cli(capsys, "design", str(path), "--out", str(out), "--csv", str(csv),
                       "--json")  # fmt: skip
    result = json.loads(js)
    assert code == 0 and result["converged"] and result["method"] == "SLSQP"
    before, after = result["objective_before_rad"], result["objective_after_rad"]
    assert after < 0.2 * before
    amplitude, period = (np.radians(result["free"][0]["after"]), result["free"][1]["after"])
    assert 100.0 * amplitude * 2 * np.pi / period == pytest.approx(0.3 * units.G0, rel=1e-6)
    assert result["active_bounds"] == []
    [limit] = result["active_limits"]
    assert limit["limit"].startswith("lateral_acceleration (+) of leg 2")
    assert limit["shadow_price_rad_per_si_unit"] < 0
    assert csv.read_text().startswith("time_s,heading_before_rad,heading_after_rad")
    given = load_mission(example)
    mission = load_mission(out)
    as_flown = aided.aided_covariance(given.scenario, given.aiding)
    designed = aided.aided_covariance(mission.scenario, mission.aiding)
    k = designed.index(180.0)
    assert objective_series(designed, "heading")[k] == pytest.approx(after, rel=1e-9)
    assert objective_series(as_flown, "heading")[k] == pytest.approx(before, rel=1e-9)
    assert designed.outages[0].r95 < 0.7 * as_flown.outages[0].r95  # the payoff
    # the heading's gradient at the design (the written legs), against central differences
    heading = aided.motion_statistic(
        mission.scenario, mission.aiding, statistic="heading", time=180.0
    )
    legs = mission.scenario.motion
    value, grad = heading.value_and_grad(legs)
    assert float(value) == pytest.approx(after, rel=1e-9)
    for field, h in (("weave", 1e-5), ("weave_period", 1e-3)):
        moved = [dataclasses.replace(legs, **{field: getattr(legs, field).at[1].add(s * h)})
                 for s in (1, -1)]  # fmt: skip
        fd = (float(heading(moved[0])) - float(heading(moved[1]))) / (2 * h)
        assert float(getattr(grad, field)[1]) == pytest.approx(fd, rel=1e-5)


def test_a_filter_re_tuned_for_the_motion_is_the_matched_one_and_beats_the_fixed_design(
    tmp_path, capsys
):
    """The filter assumes 5 m of GNSS noise where the truth has 1 m. Designing the turns with
    the filter re-tuned by rounds (retune = true: its [tune] table frees the assumed GNSS
    noise) returns the matched filter, 1 m (for any motion the Kalman gain of the true model
    minimises the true covariance), and a drive that beats the design for the filter as
    given; each step of the rounds lowers the objective, the answer is stationary in the
    knob and in the interior turn, and the written mission (legs and [filter]) runs under
    inspro aided to the design's R95 (1e-9)."""
    from inspro.aided import design_plan

    given = MISSION.replace(
        "[design]", '[filter]\nmeasurement_sigma = {"GNSS position noise" = "5 m"}\n[design]'
    )
    text = given + (
        'retune = true\n[tune]\nconsistency = false\n'
        'knobs = [{knob = "GNSS position noise", lower = "0.3 m", upper = "10 m"}]\n'
    )  # fmt: skip
    path, out = tmp_path / "drive.toml", tmp_path / "designed.toml"
    path.write_text(text)
    mission, plan = design_plan.load_design(path)
    d = design_plan.design_mission(mission, plan)
    assert d.converged, d.message
    assert d.filter.measurement_sigma[GNSS.name] == pytest.approx(1.0, rel=1e-4)
    fixed = aided.design_motion(mission.scenario, mission.aiding, free=plan.free, starts=2)
    chain = [fixed.objective_after, *(v for pair in d.rounds for v in pair)]
    assert all(b <= a * (1 + 1e-12) for a, b in itertools.pairwise(chain)), chain
    assert d.objective_after < 0.8 * fixed.objective_after
    assert abs(d.tuning.gradient[0]) < 1e-6 * d.objective_after  # d / d ln sigma
    inside = [i for i, n in enumerate(d.free) if n not in {a[0] for a in d.active}]
    assert inside and np.all(np.abs(d.gradient[inside]) < 1e-5)
    code, _text, _ = _cli(capsys, "design", str(path), "--out", str(out))
    assert code == 0
    code, js, _ = _cli(capsys, "aided", str(out), "--json")
    assert json.loads(js)["outages"][0]["r95_m"] == pytest.approx(d.objective_after, rel=1e-9)
    with pytest.raises(ValueError, match="retune: the filter is tuned on a horizontal"):
        aided.design_motion(mission.scenario, mission.aiding, free=plan.free, statistic="heading",
                            retune={GNSS.name: (0.3, 10.0)}, starts=1)  # fmt: skip


def test_legs_tied_to_the_outage_share_the_time_to_it():
    """The tunnel begins at 60 s whatever the drive: with the two legs before it free in
    duration and turn and tied to it (outage_after_leg), the design keeps their total at 60 s
    (1e-9), improves on the design with the durations fixed when started from it (its
    30 / 30 split meets the tie), and no shift of time between the two legs (0.5 s either
    way, the total kept) does better: the statistic is continuous in the durations (a
    step a leg ends inside takes both pieces, by their lengths) with kinks where a leg's end
    crosses the grid, so the optimum is checked by its neighbours, not by a derivative."""
    free = [("duration", 0, 10.0, 50.0), ("duration", 1, 10.0, 50.0), *FREE]
    fixed = aided.design_motion(IMU, STRAIGHT, free=FREE, starts=2, **KW)
    d = aided.design_motion(IMU, fixed.legs, free=free, starts=1, outage_after_leg=1, **KW)
    assert d.converged and d.method == "SLSQP", d.message
    assert float(d.legs.duration[0] + d.legs.duration[1]) == pytest.approx(60.0, abs=1e-9)
    assert d.objective_after <= fixed.objective_after * (1 + 1e-9)
    assert d.tied == 1 and d.objective_after < 0.999 * fixed.objective_after
    r95 = aided.motion_statistic(IMU, d.legs, time=90.0, **KW)
    for h in (0.5, -0.5):
        moved = dataclasses.replace(d.legs, duration=d.legs.duration.at[0].add(h).at[1].add(-h))
        assert float(r95(moved)) >= d.objective_after * (1 - 1e-9), h
    inside = [i for i in (2, 3) if d.free[i] not in {a[0] for a in d.active}]
    assert inside and np.all(np.abs(d.gradient[inside]) < 1e-4)  # m/rad (of 6.2 m): settled
    with pytest.raises(ValueError, match="leg 1 ends at 30 s in the given legs but the outage"):
        aided.design_motion(IMU, STRAIGHT, free=free, outage_after_leg=0, **KW)


def test_the_rms_while_aided_is_the_covariances_over_the_steps_no_outage_holds():
    """over='aided': the RMS of R95 over the steps after the first that no outage holds
    (a < t <= b), up to the end: the covariance's own (1e-12), and a tuning on it takes
    the same objective for the filter as given."""
    gnss = aided.GNSSPosition(sigma=1.0, rate=0.5, outages=[(20.0, 30.0), (60.0, 90.0)])
    kw = {**KW, "measurements": [gnss]}
    c = aided.aided_covariance(IMU, STRAIGHT, **kw)
    aided_steps = (c.t > 0) & ~((c.t > 20.0) & (c.t <= 30.0)) & ~((c.t > 60.0) & (c.t <= 90.0))
    expected = np.sqrt(np.mean(c.r95[aided_steps] ** 2))
    value = aided.motion_statistic(IMU, STRAIGHT, over="aided", **kw)
    assert float(value(STRAIGHT)) == pytest.approx(expected, rel=1e-12)
    t = aided.tune_filter(IMU, STRAIGHT, knobs={GNSS.name: (0.3, 3.0)}, over="aided",
                          consistency=None, max_iterations=1, **kw)  # fmt: skip
    assert t.time == 90.0 and t.objective_before == pytest.approx(expected, rel=1e-12)
