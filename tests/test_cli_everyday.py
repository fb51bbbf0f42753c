"""Everyday use of the CLI (issue 12): which inputs were defaults, marks as typed, the IMU
analysed in datasheet units, the budget at every mark, CSV time series. Every number is
checked against the API or against physics, not against a previous run."""

import csv
import json
import math

import numpy as np
import pytest

from inspro import cli, covariance, schuler, sensors, units
from inspro.cli.common import fmt_time

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def run(capsys, *argv):
    code = cli.main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    return {
        h: np.array([float(r[k]) if r[k] else np.nan for r in body]) for k, h in enumerate(head)
    }


def test_drift_says_which_sources_are_defaults_and_can_analyse_only_the_given(capsys):
    code, out, _ = run(capsys, "drift", "--gyro-drift", "0.005 dph", "--duration", "2h", "--json")
    data = json.loads(out)
    assert code == 0
    assert data["defaults_used"] == ["--tilt", "--accel-bias", "--azimuth-drift"]
    assert [s["name"] for s in data["sources"]] == ["psi0", "eps_a", "eps_g", "eps_gz"]
    code, out, _ = run(capsys, "drift", "--gyro-drift", "0.005 dph", "--duration", "2h")
    assert "defaults (navigation grade) for the sources not given: --tilt 10 arcsec" in out
    code, out, _ = run(
        capsys, "drift", "--gyro-drift", "0.005 dph", "--duration", "2h", "--only-given",
        "--json", "--marks", "30 min,1 h,2 h",
    )  # fmt: skip
    data = json.loads(out)
    assert data["defaults_used"] == [] and [s["name"] for s in data["sources"]] == ["eps_g"]
    # the numbers are the closed form of the level gyro alone: R eps (t - sin(w0 t) / w0)
    t = np.array(data["marks_s"])
    ref = schuler.closed_form(
        schuler.ChannelErrors(eps_g=0.005 * units.DEG_PER_HOUR), t, math.radians(45.0)
    ).position
    assert np.allclose(data["sources"][0]["position_m"], ref, rtol=1e-9)
    assert data["mark_labels"] == ["30 min", "1 h", "2 h"]


def test_marks_print_as_typed_and_short_times_in_seconds(capsys):
    code, out, _ = run(
        capsys, "drift", "--duration", "2 min", "--step", "1 s", "--marks", "30 s,1 min,2", "--model",
        "local-level",
    )  # fmt: skip
    assert code == 2  # "2" is 2 h: outside a 2-minute run
    code, out, _ = run(
        capsys, "drift", "--duration", "2 min", "--step", "1 s", "--marks", "30 s,1 min,120 s"
    )
    head = next(line for line in out.splitlines() if line.startswith("source"))
    assert "30 s" in head and "1 min" in head and "120 s" in head and " h " not in head
    assert [fmt_time(x) for x in (30.0, 90.0, 600.0, 5400.0, 7200.0)] == [
        "30 s", "90 s", "10 min", "1.5 h", "2 h",
    ]  # fmt: skip


def test_covariance_prints_the_imu_and_the_budget_at_every_mark(capsys, tmp_path):
    argv = ["covariance", "--grade", "tactical", "--duration", "20 min", "--step", "10 s"]
    code, out, _ = run(capsys, *argv, "--marks", "1 min,10 min,20 min", "--json")
    data = json.loads(out)
    assert code == 0
    imu = sensors.from_grade("tactical")
    assert data["imu"]["origin"] == "--grade tactical"
    assert data["imu"]["gyro"] == sensors.datasheet(imu)["gyro"]
    t = np.array(data["times_s"])
    ref = covariance.covariance(imu, t, math.radians(45.0))
    for mark in data["marks"]:
        expected = ref.budget_table(mark["time_s"])
        assert [b["source"] for b in mark["budget"]] == [
            g for g, _s, _f in ref.budget_table(data["marks"][-1]["time_s"])
        ]
        got = {b["source"]: b["sigma_m"] for b in mark["budget"]}
        for g, sg, _f in expected:
            assert math.isclose(got[g], sg, rel_tol=1e-9, abs_tol=1e-12)
        # the contributions' variances add to the total DRMS^2 at every mark
        k = int(np.argmin(np.abs(t - mark["time_s"])))
        assert math.isclose(sum(s**2 for s in got.values()), ref.drms[k] ** 2, rel_tol=1e-9)
    code, out, _ = run(capsys, *argv, "--marks", "1 min,10 min")
    assert "IMU: --grade tactical" in out and "gyro: bias 0.5 deg/h" in out
    assert out.count("%)") >= 2 * 4  # a share in every cell of the budget table
    code, _out, err = run(capsys, *argv, "--marks", "15 s")
    assert code == 2 and "--marks: '15 s' is not a time of the --step '10 s' grid" in err
    code, out, _ = run(capsys, "covariance", "--duration", "1 h", "--step", "10 min")
    assert "IMU: --grade navigation (the default)" in out


def test_csv_of_every_command_holds_the_apis_numbers(capsys, tmp_path):
    path = tmp_path / "d.csv"
    code, out, _ = run(capsys, "drift", "--duration", "1 h", "--step", "60 s", "--csv", str(path))
    assert code == 0 and f"CSV written to {path}" in out
    d = read_csv(path)
    e = schuler.ChannelErrors(eps_g=0.01 * units.DEG_PER_HOUR)
    ref = schuler.closed_form(e, d["time_s"], math.radians(45.0)).position
    assert np.allclose(d["eps_g position_m"], ref, rtol=1e-9, atol=1e-9)
    parts = sum(d[f"{s} position_m"] for s in ("psi0", "eps_a", "eps_g", "eps_gz"))
    assert np.allclose(parts, d["total position_m"], rtol=1e-9, atol=1e-6)  # superposition

    path = tmp_path / "c.csv"
    argv = ["covariance", "--grade", "tactical", "--duration", "10 min", "--step", "10 s"]
    code, out, _ = run(capsys, *argv, "--csv", str(path))
    c = read_csv(path)
    ref = covariance.covariance(sensors.from_grade("tactical"), c["time_s"], math.radians(45.0))
    assert np.allclose(c["drms_m"], ref.drms, rtol=1e-9)
    srcs = [h for h in c if h.endswith("horizontal sigma_m")]
    assert np.allclose(sum(c[h] ** 2 for h in srcs), c["drms_m"] ** 2, rtol=1e-9, atol=1e-12)

    path = tmp_path / "b.csv"
    code, out, _ = run(capsys, "budget", "--csv", str(path))
    assert code == 0
    b = read_csv(path)
    on = ~np.isnan(b["bound_m"])
    assert on.any() and np.isnan(b["bound_m"][0])  # no bound in the first hour (grace)
    assert np.all(b["achieved_m"][on] <= b["bound_m"][on] * (1 + 1e-6))  # the re-check
    contrib = [h for h in b if h.endswith("contribution_m")]
    # 95 % statistical rule: the contributions (k x |S| x spec) add in quadrature
    assert np.allclose(np.sqrt(sum(b[h] ** 2 for h in contrib)), b["achieved_m"], rtol=1e-9)

    code, _out, err = run(capsys, "budget", "--csv", str(tmp_path / "b.txt"))
    assert code == 2 and "--csv" in err and ".csv" in err


def test_datasheet_strings_read_back_to_the_same_spec(tmp_path):
    imu = sensors.IMUSpec.from_datasheet(
        gyro_bias="0.02 deg/h", gyro_instability="0.003 deg/h", gyro_correlation_time="600 s",
        arw="0.004 deg/sqrt(h)", accel_bias="30 ug", vrw="0.01 m/s/sqrt(h)",
        accel_scale_factor="80 ppm",
    )  # fmt: skip
    sheet = sensors.datasheet(imu)
    body = "\n".join(
        f"[{triad}]\n" + "\n".join(f'{k} = "{v}"' for k, v in fields.items())
        for triad, fields in sheet.items()
    )
    path = tmp_path / "imu.toml"
    path.write_text(body)
    back = sensors.load_imu(path)
    for triad in ("gyro", "accel"):
        for field in sensors.DATASHEET_UNITS:
            a = getattr(getattr(imu, triad), field)
            b = getattr(getattr(back, triad), field)
            assert math.isclose(a, b, rel_tol=1e-3), (triad, field)  # 4 significant digits
