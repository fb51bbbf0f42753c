"""Trade studies (inspro.sweep, ``inspro sweep``): each case is the file's own analysis with
the swept values put in (checked against the analysis run directly on the file edited by
hand), whichever executor runs it (serial, a process pool, a Dask LocalCluster of 2 worker
processes on loopback: the same table to round-off, with a worker killed mid-run too; the
Monte Carlo by chunks to the bit), an
interrupted study resumes from the cases it wrote, a failing case is its row."""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path

import numpy as np
import pytest

from inspro import aided, budget, montecarlo, sensors, sweep, units

ROOT = Path(__file__).resolve().parent.parent
INSPRO = str(Path(sys.executable).parent / "inspro")
# a single-channel cruise study: small programs, a second or so a case
STUDY = """
[sweep]
"mission.latitude" = ["0 deg", "60 deg"]
"requirement.rate" = ["1 nmi/h", "0.5 nmi/h", "bad"]

[mission]
duration = "4 h"
latitude = "45 deg"
model = "single-channel"
points = 61

[requirement]
rate = "1 nmi/h"
grace = "1 h"

[sources.eps_g]
reference = "0.01 deg/h"
cost = 30000

[sources.eps_a]
reference = "50 ug"
cost = 10000

[sources.psi0]
fixed = "5 arcsec"
"""


@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "cruise-sweep.toml"
    path.write_text(STUDY)
    return path


@pytest.fixture(scope="module")
def serial(study_file):
    return sweep.run_sweep(sweep.load_sweep(study_file))


def _same(a, b) -> None:
    """The same table: text and flags equal, numbers to 1e-12 (a budget's allocation re-uses
    its process's compiled cvxpy problem, whose history moves the solver's answer in the last
    bits; budget.optimality.compiled_problem: measured 2e-16)."""
    assert list(a.columns) == list(b.columns)
    for k, x in a.columns.items():
        y = b.columns[k]
        if x.dtype.kind == "f":
            assert np.allclose(x, y, rtol=1e-12, atol=0.0, equal_nan=True), k
        else:
            assert (x == y).all(), k


def test_the_plan_reads_paths_values_and_aids_on_or_off(tmp_path):
    plan = sweep.sweep_plan(
        ROOT / "examples" / "land-odometer-aided.toml",
        {"imu.grade": ["tactical", "navigation"], "aid.1": ["on", "off"]},
    )
    assert len(plan) == 4 and plan.kind == "mission" and plan.analysis == "covariance"
    assert plan.case(3) == {"imu.grade": "navigation", "aid.1": "off"}
    assert plan.name_of("aid.1") == "aid.1 (odometer)"
    assert (
        plan.digest
        != sweep.sweep_plan(
            ROOT / "examples" / "land-odometer-aided.toml", {"imu.grade": ["tactical"]}
        ).digest
    )
    bad = [
        ({"aid.7.sigma": ["1 m"]}, "needs an index 0 to 2"),
        ({"aid.1": ["yes"]}, "its values are 'on' or 'off'"),
        ({"imu.grade": []}, "must be a list of one or more values"),
        ({"nothing.here": [1]}, "the file has no \\[nothing\\]"),
    ]
    for axes, message in bad:
        with pytest.raises(ValueError, match=message):
            sweep.sweep_plan(ROOT / "examples" / "land-odometer-aided.toml", axes)
    with pytest.raises(ValueError, match=r"sweep\.analysis = 'tune'"):
        sweep.sweep_plan(ROOT / "examples" / "cruise-4h.toml", {"mission.latitude": [0]},
                         analysis="tune")  # fmt: skip
    with pytest.raises(ValueError, match="no \\[sweep\\] table"):
        sweep.load_sweep(ROOT / "examples" / "cruise-4h.toml")


def test_each_case_is_the_file_edited_by_hand(study_file, serial, tmp_path):
    """Row by row against run_study on the study file with the case's values written into
    its text; the bad value is its case's note and does not stop the study."""
    assert len(serial) == 6
    status = list(serial.columns["status"])
    assert status == ["ok", "ok", "failed", "ok", "ok", "failed"]
    assert "requirement.rate" in serial.diagnoses[2] or "'bad'" in serial.diagnoses[2]
    body = STUDY.split("[mission]", 1)[1]
    for i in (0, 1, 3, 4):
        lat, rate = serial.columns["mission.latitude"][i], serial.columns["requirement.rate"][i]
        text = "[mission]" + body.replace('latitude = "45 deg"', f'latitude = "{lat}"')
        text = text.replace('rate = "1 nmi/h"', f'rate = "{rate}"')
        path = tmp_path / f"case{i}.toml"
        path.write_text(text)
        ref = budget.run_study(budget.load_study(path), pareto_points=None).allocation
        assert serial.columns["cost"][i] == pytest.approx(ref.cost, rel=1e-12)
        assert serial.columns["eps_g spec"][i] == ref.specs_display["eps_g"]
        shares = ref.shares()
        top = max(shares, key=shares.get)
        assert serial.columns["dominant source"][i] == top
    # a tighter rate costs more, at both latitudes
    cost = serial.columns["cost"]
    assert cost[1] > cost[0] and cost[4] > cost[3]


def test_an_aided_case_is_the_missions_own_run():
    plan = sweep.sweep_plan(
        ROOT / "examples" / "tactical-60s-aided.toml",
        {"aid.0.outages": [[["10 min", "11 min"]], [["10 min", "12 min"]]]},
    )
    table = sweep.run_sweep(plan)
    mission = aided.load_mission(ROOT / "examples" / "tactical-60s-aided.toml")
    run = mission.run()
    (outage,) = run.outages
    assert table.columns["R95 at its end [m]"][0] == pytest.approx(outage.r95, rel=1e-12)
    assert table.columns["worst outage end [s]"][0] == 660.0
    variances = {g: v[run.index(660.0)] for g, v in run.horizontal_variance.items()}
    assert table.columns["dominant source"][0] == max(variances, key=variances.get)
    # twice as long without GNSS: the drift grows faster than linearly, the 20 m bound fails
    assert table.columns["R95 at its end [m]"][1] > 2 * outage.r95
    assert list(table.columns["requirement 0 met"]) == [True, False]


def test_a_process_pool_gives_the_same_table(study_file, serial):
    """One spawned worker process (the cases pickled there and back) gives the serial table."""
    _same(sweep.run_sweep(sweep.load_sweep(study_file), executor="processes", workers=1), serial)


MC = dict(n_samples=20_000, chunk=4096)  # 5 chunks, the last one whole (20,480 samples)


@pytest.fixture(scope="module")
def mc_args():
    import jax

    imu = sensors.IMUSpec.from_datasheet(
        gyro_bias="0.01 deg/h", accel_bias="50 ug", arw="0.002 deg/sqrt(h)"
    )
    return jax.random.PRNGKey(7), imu, np.arange(0.0, 3601.0, 60.0), 45 * units.DEG


def _same_mc(a, b) -> None:
    assert a.n_samples == b.n_samples == 20_480
    assert np.array_equal(a.mean, b.mean) and np.array_equal(a.rms, b.rms)
    assert all(np.array_equal(a.quantiles[q], b.quantiles[q]) for q in b.quantiles)


def test_on_two_dask_workers_a_chunked_monte_carlo_and_a_sweep_that_loses_a_worker(
    mc_args, study_file, serial
):
    """One LocalCluster of 2 worker processes on loopback, closed at the end (one test, so
    that the suite's two pytest workers do not start a cluster each):

    - chunk i of a Monte Carlo draws from fold_in(key, i) and the chunks' sums are added in
      chunk order, so the split run (serial, or on the 2 Dask workers) is the single run's
      to the bit; a chunk run twice is refused, and the statistics agree with the
      covariance (noise path);
    - after the first case of a sweep arrives, the worker running another is killed
      (SIGKILL): Dask re-runs its case elsewhere, and the table is the serial one."""
    client = sweep.dask_client(2)
    try:
        assert all(a.startswith("tcp://127.0.0.1:") for a in client.scheduler_info()["workers"])
        whole = montecarlo.monte_carlo(*mc_args, **MC)
        _same_mc(sweep.monte_carlo(*mc_args, **MC, tasks=3), whole)
        _same_mc(sweep.monte_carlo(*mc_args, **MC, executor=client, workers=2), whole)
        ratio = whole.drms[1:] / whole.covariance.drms[1:]
        assert np.all(np.abs(ratio - 1) < 5 / np.sqrt(whole.n_samples))  # ~5 sigma of an RMS
        part = montecarlo.monte_carlo(*mc_args, **MC, chunks=[0, 1])
        with pytest.raises(ValueError, match="chunk 0 is in two of the runs"):
            montecarlo.merge_chunks([part, part])
        with pytest.raises(ValueError, match="expected indices 0 to 4"):
            montecarlo.monte_carlo(*mc_args, **MC, chunks=[5])

        killed = []

        class KillOnce:
            def start(self, total, desc):
                pass

            def update(self, n=1):
                if killed or n == 0:
                    return
                busy = [w for w, keys in client.processing().items() if keys]
                if busy:
                    pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)

            def close(self):
                pass

        plan = sweep.load_sweep(study_file)
        table = sweep.run_sweep(plan, executor=client, progress=KillOnce())
        assert killed, "no case was running when the first one came back"
        _same(table, serial)
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()
    assert cluster.status.name == "closed"


def test_an_interrupted_sweep_resumes_from_the_cases_it_wrote(study_file, serial, tmp_path):
    out = tmp_path / "cases"

    class StopAfterTwo:
        def __init__(self):
            self.seen = 0

        def start(self, total, desc):
            pass

        def update(self, n=1):
            self.seen += n
            if self.seen == 2:
                raise KeyboardInterrupt

        def close(self):
            pass

    plan = sweep.load_sweep(study_file)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(plan, out=out, progress=StopAfterTwo())
    written = sorted(p.name for p in out.glob("case-*.json"))
    assert written == ["case-0.json", "case-1.json"]
    assert not list(out.glob("*.part*"))  # whole files only
    with pytest.raises(ValueError, match="holds a sweep already"):
        sweep.run_sweep(plan, out=out)
    ran = []

    class Count:
        def start(self, total, desc):
            pass

        def update(self, n=1):
            ran.append(n)

        def close(self):
            pass

    _same(sweep.run_sweep(plan, out=out, resume=True, progress=Count()), serial)
    assert ran == [2, 1, 1, 1, 1]  # the two written cases at once, then the four left
    other = sweep.sweep_plan(study_file, {"mission.latitude": ["10 deg"]})
    with pytest.raises(ValueError, match="holds another sweep"):
        sweep.run_sweep(other, out=out, resume=True)


def test_the_command_prints_writes_and_fails_cleanly(study_file, tmp_path, capsys):
    from inspro import cli

    csv = tmp_path / "s.csv"
    code = cli.main(["sweep", str(study_file), "--csv", str(csv), "--json"])
    assert code == 1  # two cases gave no answer
    head = csv.read_text().splitlines()[0].split(",")
    assert head[:4] == ["case", "mission.latitude", "requirement.rate", "status"]
    rows = json.loads(capsys.readouterr().out)["cases"]
    assert [r["status"] for r in rows][:3] == ["ok", "ok", "failed"] and rows[2]["cost"] is None
    for argv, message in (
        ([str(ROOT / "examples" / "cruise-4h.toml")], "no [sweep] table"),
        ([str(study_file), "--resume"], "--resume needs --out DIR"),
        ([str(study_file), "--processes", "0"], "--processes: 0 must be 1 or more"),
        ([str(study_file), "--out", str(study_file)], "--out: "),
    ):
        assert cli.main(["sweep", *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_without_dask_the_message_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    with pytest.raises(ValueError, match=r"pip install 'inspro\[dask\]'"):
        sweep.dask_client(2)


def test_whole_mission_files_are_an_axis_too():
    """``file``: each case reads the mission named (relative to the sweep's own file) and
    puts the other values in it; a study among missions is refused."""
    base = ROOT / "examples" / "tactical-60s-aided.toml"
    files = ["tactical-60s-aided.toml", "uav-gnss-aided.toml"]
    plan = sweep.sweep_plan(base, {"file": files, "aid.0.sigma": ["2 m"]})
    table = sweep.run_sweep(plan)
    assert list(table.columns["file"]) == files
    for i, name in enumerate(files):
        run = aided.load_mission(ROOT / "examples" / name).run()
        worst = max(run.outages, key=lambda o: o.r95)
        got = table.columns["R95 at its end [m]"][i]
        if name.startswith("tactical"):  # its own GNSS noise is the 2 m put in
            assert got == pytest.approx(worst.r95, rel=1e-12)
        else:
            assert got != pytest.approx(worst.r95, rel=1e-6)  # the 2 m replaced its own
    with pytest.raises(ValueError, match="is a study file; this one is a mission file"):
        sweep.sweep_plan(base, {"file": ["cruise-4h.toml"]})
