"""The CLI is a thin layer: its numbers must be the API's, its errors one line with status 2."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from inspro import budget, cli, schuler, units

SMALL = ["--duration", "3 h", "--step", "60 s"]


def run(capsys, *argv):
    code = cli.main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_drift_table_default_scenario(capsys):
    code, out, err = run(capsys, "drift", *SMALL)
    assert code == 0, err
    assert "Schuler period 84.45 min" in out
    lines = {line.split(" (")[0]: line for line in out.splitlines()}
    assert "bounded (first kind)" in lines["psi0"]
    assert "bounded (first kind)" in lines["eps_a"]
    assert "linear (second kind)" in lines["eps_g"]
    assert "quadratic (third kind)" in lines["eps_gz"]
    assert "total (all together)" in out and "RSS of the sources" in out


def test_drift_json_matches_the_api(capsys):
    code, out, _ = run(
        capsys,
        "drift",
        *SMALL,
        "--json",
        "--gyro-drift",
        "0.02 deg/h",
        "--latitude",
        "30",
        "--tilt",
        "0 arcsec",
    )
    assert code == 0
    data = json.loads(out)
    assert data["model"] == "single-channel"
    assert data["latitude_deg"] == pytest.approx(30.0)
    names = [s["name"] for s in data["sources"]]
    assert names == ["eps_a", "eps_g", "eps_gz"]  # the zero tilt is left out
    gyro = data["sources"][1]
    assert (
        gyro["growth"] == "linear" and gyro["kind"] == "second kind" and gyro["secular_degree"] == 1
    )
    marks = np.array(data["marks_s"])
    assert marks[-1] == 3 * units.HOUR
    eps = 0.02 * units.DEG_PER_HOUR
    ref = schuler.closed_form(schuler.ChannelErrors(eps_g=eps), marks, math.radians(30)).position
    assert np.allclose(gyro["position_m"], ref, rtol=1e-9)
    total = sum(np.array(s["position_m"]) for s in data["sources"])
    assert np.allclose(data["total"]["position_m"], total, rtol=1e-9)
    assert set(data) >= {"earth", "schuler_period_s", "duration_s", "step_s", "rss_position_m"}


def test_drift_marks_and_units(capsys):
    code, out, _ = run(
        capsys, "drift", *SMALL, "--marks", "30 min,1,2.5 h", "--unit", "km", "--json"
    )
    assert code == 0
    assert json.loads(out)["marks_s"] == [1800.0, 3600.0, 9000.0]
    code, out, _ = run(capsys, "drift", *SMALL, "--unit", "km")
    assert "position error [km]" in out


def test_drift_plot_is_written(tmp_path, capsys):
    target = tmp_path / "drift.png"
    code, out, _ = run(capsys, "drift", *SMALL, "--plot", str(target))
    assert code == 0
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"plot written to {target}" in out
    assert [p.name for p in tmp_path.iterdir()] == ["drift.png"]  # no temporary left behind


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--gyro-drift", "0.01"],
            "--gyro-drift: '0.01' has no unit; expected a value of dimension angular rate",
        ),
        (
            ["--gyro-drift", "0.01 deg"],
            "--gyro-drift: '0.01 deg' has dimension angle, expected angular rate",
        ),
        (["--accel-bias", "50 furlongs"], "--accel-bias: '50 furlongs': unknown unit 'furlongs'"),
        (["--tilt", "nan arcsec"], "--tilt: 'nan arcsec': expected a number followed by a unit"),
        (["--latitude", "91"], "--latitude: '91' is outside [-90, 90] deg"),
        (["--duration", "-1 h"], "--duration: '-1 h' must be positive"),
        (["--step", "5 h"], "--step: '5 h' must be positive and at most the duration (3 h)"),
        (["--marks", "2 h,1 h"], "--marks: '2 h,1 h' must be increasing"),
        (["--gravity", "0 m/s^2"], "Earth gravity=0.0 must be a finite positive number"),
        (
            ["--plot", "/nonexistent-dir/x.png"],
            "--plot '/nonexistent-dir/x.png': directory '/nonexistent-dir' does not exist",
        ),
        (["--plot", "drift.jpg"], "--plot 'drift.jpg': expected a file ending in .png, .pdf, .svg"),
        (["--unit", "furlong"], "argument --unit: invalid choice: 'furlong'"),
        (["--no-such-flag"], "unrecognized arguments: --no-such-flag"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    code, out, err = run(capsys, "drift", *SMALL, *argv)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("inspro")
    assert message in err


def test_entry_point_exit_code_and_no_traceback(tmp_path):
    target = tmp_path / "never.png"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "inspro.cli",
            "drift",
            "--azimuth-drift",
            "1 m",
            "--plot",
            str(target),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert (
        proc.stderr.strip()
        == "inspro drift: error: --azimuth-drift: '1 m' has dimension length, expected angular rate"
    )
    assert not target.exists()


def test_output_that_cannot_be_written_is_a_failure_and_a_reader_that_left_is_not():
    """The program ends without the interpreter's teardown (inspro.cli._end), so its last
    flush is its own: to a full disk it says so and fails; into a pipe whose reader has
    gone (``| head``) it ends quietly with the command's status."""
    argv = [sys.executable, "-m", "inspro.cli", "drift", *SMALL, "--json"]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    with open("/dev/full", "w") as full:
        proc = subprocess.run(argv, stdout=full, stderr=subprocess.PIPE, text=True, env=env)
    assert proc.returncode == 1
    assert proc.stderr.count("\n") == 1 and "the output could not be written" in proc.stderr
    gone = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    assert gone.stdout is not None and gone.stderr is not None
    gone.stdout.close()  # the reader goes away before the output comes
    err = gone.stderr.read()
    assert gone.wait(timeout=120) == 0 and err == b""


def test_help_lists_commands(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0 and "drift" in out and "position error of each error source" in out


# --- inspro budget ---------------------------------------------------------------------------

EXAMPLES = __import__("pathlib").Path(__file__).parent.parent / "examples"


def test_budget_json_meets_the_bound(capsys):
    code, out, err = run(capsys, "budget", "--json", "--pareto", "3")
    assert code == 0, err
    data = json.loads(out)  # nothing else on stdout (HiGHS's banner is silenced)
    assert data["feasible"] and data["cost"] > 0
    assert np.all(np.array(data["achieved_m"]) <= np.array(data["bound_m"]) * (1 + 1e-6))
    names = {s["name"] for s in data["sources"]}
    assert names == {"eps_a", "eps_g", "eps_gz", "psi0", "psi_z0"}
    assert data["catalog"]["feasible"] and data["catalog"]["cost"] >= data["cost"]
    assert np.all(np.diff([c for c in data["pareto"]["cost"] if c is not None]) <= 0)


def test_budget_infeasible_exits_1_with_a_diagnosis(capsys, tmp_path):
    study = tmp_path / "tight.toml"
    text = (
        (EXAMPLES / "cruise-4h.toml").read_text().replace('rate = "1 nmi/h"', 'rate = "0.05 nmi/h"')
    )
    study.write_text(text)
    code, out, _ = run(capsys, "budget", str(study))
    assert code == 1
    assert "infeasible: at t = 1 h the bound is 0.05 nmi, but the fixed sources alone give" in out


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[mission]\nduration = '4 h'\n", "missing [requirement] table"),
        ("not toml [", "not valid TOML"),
        (
            "[mission]\nduration='4 h'\nlatitude='45 deg'\n[requirement]\nrate='1 nmi'\n[sources.eps_g]\nreference='0.01 deg/h'\ncost=1\n",
            "requirement.rate: '1 nmi' has dimension length, expected velocity",
        ),
        (
            "[mission]\nduration='4 h'\nlatitude='45 deg'\n[requirement]\nbound='1 nmi'\n[sources.eps_x]\nfixed='1 deg/h'\n",
            "unknown source [sources.eps_x]",
        ),
    ],
)
def test_budget_bad_study_files(capsys, tmp_path, text, message):
    study = tmp_path / "bad.toml"
    study.write_text(text)
    code, out, err = run(capsys, "budget", str(study))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message in err


def test_drift_local_level_prints_ned_and_matches_the_api(capsys, tmp_path):
    code, out, err = run(
        capsys,
        "drift",
        *SMALL,
        "--model",
        "local-level",
        "--json",
        "--plot",
        str(tmp_path / "d3.png"),
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["model"] == "local-level" and data["vertical"] == "none"
    gyro = next(s for s in data["sources"] if s["name"] == "eps_g")
    assert gyro["growth"] == "bounded"  # linear in the single channel, bounded in 3D
    from inspro import local_level

    marks = np.array(data["marks_s"])
    e = local_level.to_ins_errors(schuler.ChannelErrors(eps_g=0.01 * units.DEG_PER_HOUR))
    ref = local_level.propagate(e, marks, math.radians(45.0)).position
    assert np.allclose(gyro["position_ned_m"], ref, rtol=1e-9, atol=1e-9)
    assert (tmp_path / "d3.png").read_bytes()[:4] == b"\x89PNG"
    code, out, _ = run(capsys, "drift", *SMALL, "--model", "local-level")
    assert "N 3 h" in out and "E 3 h" in out and "D 3 h" in out


def test_vertical_needs_the_local_level_model(capsys):
    code, _, err = run(capsys, "drift", *SMALL, "--vertical", "baro")
    assert code == 2 and "--vertical: applies to --model local-level only" in err


# --- inspro covariance / montecarlo ----------------------------------------------------------

IMU_FILE = EXAMPLES / "imu-navigation.toml"


def test_covariance_json_matches_the_api(capsys, tmp_path):
    from inspro import covariance, sensors

    code, out, err = run(
        capsys,
        "covariance",
        "--imu",
        str(IMU_FILE),
        "--duration",
        "2 h",
        "--json",
        "--plot",
        str(tmp_path / "c.png"),
    )
    assert code == 0, err
    data = json.loads(out)
    t = np.array(data["times_s"])
    ref = covariance.covariance(sensors.load_imu(IMU_FILE), t, math.radians(45.0))
    assert np.allclose(data["drms_m"], ref.drms, rtol=1e-9)
    assert np.allclose(data["cep50_m"], ref.cep50, rtol=1e-9)
    assert data["marks"][-1]["budget"][0]["source"] == ref.budget_table()[0][0]
    assert data["imu"]["gyro"]["bias"].endswith("deg/h")
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"
    code, out, _ = run(capsys, "covariance", "--grade", "tactical", "--duration", "1 h")
    assert code == 0 and "error budget" in out and "CEP50" in out
    assert "IMU: --grade tactical" in out and "deg/sqrt(h)" in out


def test_montecarlo_prints_mc_beside_covariance(capsys):
    code, out, err = run(
        capsys,
        "montecarlo",
        "--grade",
        "navigation",
        "--arw",
        "0 deg/sqrt(h)",
        "--vrw",
        "0 m/s/sqrt(h)",
        "--duration",
        "1 h",
        "--samples",
        "4000",
        "--json",
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["path"] == "linear" and data["samples"] == 4000
    assert np.allclose(data["drms_m"][1:], data["covariance_drms_m"][1:], rtol=0.1)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["covariance", "--arw", "1 deg"],
            "--arw: '1 deg' has dimension angle, expected angle random walk",
        ),
        (["covariance", "--imu", "nope.toml"], "--imu: IMU file 'nope.toml' does not exist"),
        (["covariance", "--grade", "military"], "--grade: unknown grade 'military'"),
        (["montecarlo", "--samples", "1"], "--samples: 1 must be between 2 and 1e8"),
        (
            ["covariance", "--imu", str(IMU_FILE), "--grade", "navigation"],
            "--imu and --grade: give one of them",
        ),
    ],
)
def test_stochastic_bad_inputs(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and message in err


def test_report_is_one_self_contained_file(capsys, tmp_path):
    target = tmp_path / "cruise.html"
    code, _out, err = run(capsys, "report", str(EXAMPLES / "cruise-4h.toml"), "-o", str(target))
    assert code == 0, err
    text = target.read_text()
    for needle in (
        "Mission and requirement",
        "Assumptions",
        "Allocation",
        "Catalog",
        "Schuler period",
        "Total cost",
    ):
        assert needle in text, needle
    assert text.count("data:image/png;base64,") == 2 and 'src="http' not in text
    assert text.count("<figcaption>") == 2
    # the summary first: the verdict, the cost against the references' (the study file's own
    # cost models, summed here), the catalog's grades
    study = budget.load_study(EXAMPLES / "cruise-4h.toml")
    baseline = sum(b.cost for b in study.sources.values() if b.fixed is None)
    head = text[: text.index("Mission and requirement")]
    for needle in ("Summary", "feasible: the allocation meets the requirement",
                   f"against {baseline:,.0f} for the sources' reference specs",
                   "catalog grades", "dominant source"):  # fmt: skip
        assert needle in head, needle
    assert [p.name for p in tmp_path.iterdir()] == ["cruise.html"]
    code, _, err = run(capsys, "report", "-o", str(tmp_path / "x.pdf"))
    assert code == 2 and "expected a file ending in .html" in err
