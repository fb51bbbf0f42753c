"""Logs in, specs out: CSV / NPY logs with units, increments and gaps; the IMU TOML, Kalibr
and MATLAB formats (round trips bit for bit, each conversion against its definition); the
``inspro allan`` command and its bad inputs (one line, exit 2, nothing written)."""

import contextlib
import io
import json
import math

import numpy as np
import pytest

from inspro import allan, cli, formats, sensors, units

RATE = 50.0


@pytest.fixture(scope="module")
def log_rates():
    """A 20-minute six-axis log at 50 Hz (SI rates) with known white noise per axis."""
    g = allan.simulate(60_000, RATE, random_walk=0.15 * units.DEG_PER_SQRT_HOUR, axes=3, seed=1)
    a = allan.simulate(60_000, RATE, random_walk=0.06 * units.M_PER_S_PER_SQRT_HOUR, axes=3, seed=2)
    return np.column_stack([g, a])


def _write_csv(path, table, header):
    with open(path, "w") as fh:
        fh.write(", ".join(header) + "\n")
        np.savetxt(fh, table, delimiter=",", fmt="%.17g")


def test_csv_with_units_in_the_header_reads_to_si_rates(tmp_path, log_rates):
    p = tmp_path / "log.csv"
    head = ["gx [deg/s]", "gy [deg/s]", "gz [deg/s]", "ax [g]", "ay [g]", "az (mg)"]
    table = log_rates / np.array([units.DEG] * 3 + [units.G0] * 2 + [units.MILLI_G])
    _write_csv(p, table, head)
    log = allan.read_log(p, rate_hz=RATE)
    np.testing.assert_allclose(log.data, log_rates, rtol=1e-14, atol=0)
    assert log.axes == ("gx", "gy", "gz", "ax", "ay", "az") and log.rate_hz == RATE
    assert [log.kind(a) for a in log.axes] == ["gyro"] * 3 + ["accel"] * 3
    assert log.duration == pytest.approx(1200.0)


def test_increments_are_divided_by_the_interval_and_time_marks_gaps(tmp_path, log_rates):
    """Delta-angles in rad and delta-velocities in m/s with a time column that skips 25
    samples: the same rates, NaN in the gap, the rate read from the time column."""
    n = 2000
    t = np.arange(n) / RATE
    keep = np.ones(n, bool)
    keep[500:525] = False
    table = np.column_stack([t, log_rates[:n, 0] / RATE, log_rates[:n, 3] / RATE])[keep]
    p = tmp_path / "inc.csv"
    _write_csv(p, table, ["time [s]", "gx [rad]", "ax [m/s]"])
    log = allan.read_log(p)
    assert log.rate_hz == RATE and log.increments == (True, True)
    assert log.data.shape == (n, 2) and np.isnan(log.data[500:525]).all()
    np.testing.assert_allclose(log.data[keep], log_rates[:n][keep][:, [0, 3]], rtol=1e-13)
    ad = allan.deviation(log.data, log.rate_hz, axes=log.axes)
    assert ad.gaps == (25, 25)


def test_npy_with_columns_and_units(tmp_path, log_rates):
    p = tmp_path / "log.npy"
    np.save(p, np.column_stack([log_rates[:, 0] / units.DEG, np.zeros(len(log_rates))]))
    log = allan.read_log(p, rate_hz=RATE, columns=["gx", "-"], units={"gx": "deg/s"})
    assert log.axes == ("gx",)
    np.testing.assert_allclose(log.data[:, 0], log_rates[:, 0], rtol=1e-14)
    assert allan.parse_units("deg/s,g", ["gx", "ax"]) == {"gx": "deg/s", "ax": "g"}
    assert allan.parse_units("gyro=deg/s,accel=g", ["t", "gx", "gy", "ax"]) == {
        "gx": "deg/s",
        "gy": "deg/s",
        "ax": "g",
    }
    assert allan.parse_rate("100Hz") == 100.0 and allan.parse_rate("0.01 s") == 100.0
    assert allan.parse_rate("200") == 200.0 and allan.parse_rate("1 kHz") == 1000.0


@pytest.mark.parametrize(
    ("header", "kwargs", "match"),
    [
        (["gx"], {"rate_hz": RATE}, "column 'gx' has no unit"),
        (["gx [m]"], {"rate_hz": RATE}, "expected an angular rate"),
        (["gx [deg/s]"], {}, "give the sample rate"),
        (["gx [deg/s]", "gx [deg/s]"], {"rate_hz": RATE}, "column names repeat"),
        (["gx [deg/s]"], {"rate_hz": RATE, "columns": ["gx", "gy"]}, "1 columns in the file"),
        (["gx [furlong/s]"], {"rate_hz": RATE}, "furlong"),
    ],
)
def test_bad_logs_are_value_errors_naming_the_column(tmp_path, header, kwargs, match):
    p = tmp_path / "bad.csv"
    _write_csv(p, np.ones((100, len(header))), header)
    with pytest.raises(ValueError, match=match):
        allan.read_log(p, **kwargs)


def test_bad_log_files(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        allan.read_log(tmp_path / "none.csv", rate_hz=1.0)
    p = tmp_path / "t.csv"
    _write_csv(
        p, np.array([[0.0, 1.0], [0.02, 1.0], [0.01, 1.0], [0.03, 1.0]]), ["t", "gx [rad/s]"]
    )
    with pytest.raises(ValueError, match="time column must increase"):
        allan.read_log(p)
    with pytest.raises(ValueError, match="units="):
        allan.parse_units("deg/s", ["gx", "gy"])
    # an empty table, a Latin-1 export, a truncated array: one line naming the file
    (tmp_path / "h.csv").write_text("gx [deg/s]\n")
    (tmp_path / "l.csv").write_bytes(b"gx [deg/s]\n1.0\n\xe9\n")
    np.save(tmp_path / "f.npy", np.ones((100, 3)))
    (tmp_path / "t.npy").write_bytes((tmp_path / "f.npy").read_bytes()[:200])
    for name, match in (("h.csv", "no samples"), ("l.csv", "not UTF-8 text"),
                        ("t.npy", "cannot read it as a .npy array")):  # fmt: skip
        with pytest.raises(ValueError, match=f"{name}: {match}"):
            allan.read_log(tmp_path / name, rate_hz=1.0, columns=["gx"], units={"gx": "deg/s"})
    # a gap of 1e9 s between two stretches of samples: 2.2 TiB of NaN (a MemoryError)
    t = np.concatenate([np.arange(100) * 0.01, 1e9 + np.arange(100) * 0.01])
    _write_csv(tmp_path / "g.csv", np.column_stack([t, np.ones(200)]), ["t", "gx [rad/s]"])
    with pytest.raises(
        ValueError, match=r"g.csv: the time column spans .* the gap after t = 0.99 s"
    ):
        allan.read_log(tmp_path / "g.csv")
    # a complex or boolean array would lose its imaginary part or read as 0 / 1 deg/s
    for name, arr in (("c.npy", np.ones((50, 1), complex)), ("b.npy", np.ones((50, 1), bool))):
        np.save(tmp_path / name, arr)
        with pytest.raises(ValueError, match=f"dtype {arr.dtype}; expected real numbers"):
            allan.read_log(tmp_path / name, rate_hz=1.0, columns=["gx"], units={"gx": "deg/s"})


def test_a_byte_order_mark_is_not_part_of_the_first_name(tmp_path, log_rates):
    """Spreadsheet exports write UTF-8 with a BOM: the first axis stays 'gx' (it was
    '\\ufeffgx', and its spec went silently missing)."""
    p = tmp_path / "bom.csv"
    with open(p, "w", encoding="utf-8-sig") as fh:
        fh.write("gx [rad/s],gy [rad/s],gz [rad/s]\n")
        np.savetxt(fh, log_rates[:100, :3], delimiter=",", fmt="%.17g")
    assert p.read_bytes()[:3] == b"\xef\xbb\xbf"
    log = allan.read_log(p, rate_hz=RATE)
    assert log.axes == ("gx", "gy", "gz")
    np.testing.assert_allclose(log.data, log_rates[:100, :3], rtol=1e-15, atol=0)
    with pytest.raises(ValueError, match="rate="):
        allan.parse_rate("fast")


def _allan_cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(["allan", *map(str, argv)])
    return code, out.getvalue(), err.getvalue()


def test_one_axis_a_constant_axis_a_wrong_rate_and_a_skipped_first_column(tmp_path, log_rates):
    """A one-axis log is fitted (a spec is refused only when one is asked for); a constant
    signal and a rate that disagrees with the time column are named as such (both said '0
    usable averaging times'); '--columns -,gx' skips the first column (argparse took '-,gx'
    for an option)."""
    t = np.arange(log_rates.shape[0]) / RATE
    one = tmp_path / "one.csv"
    _write_csv(one, np.column_stack([t, log_rates[:, 0]]), ["t", "gx [rad/s]"])
    code, out, err = _allan_cli(one)
    assert code == 0 and "gx" in out and err == "", err
    code, out, err = _allan_cli(one, "--imu-out", tmp_path / "x.toml")
    assert code == 2 and "a spec needs all three axes of a triad" in err
    assert not (tmp_path / "x.toml").exists()
    flat = tmp_path / "flat.csv"
    _write_csv(flat, np.column_stack([t, np.full_like(t, 0.1)]), ["t", "gx [rad/s]"])
    code, _, err = _allan_cli(flat)
    assert code == 2 and "gx: the signal is constant" in err, err
    code, _, err = _allan_cli(one, "--rate", "200Hz")
    assert code == 2 and "the rate 200 Hz disagrees with the time column" in err, err
    code, out, err = _allan_cli(one, "--columns", "-,gx", "--rate", f"{RATE:g}Hz", "--units",
                                "gyro=rad/s")  # fmt: skip
    assert code == 0 and "axes gx" in out, err


def test_a_rostopic_csv_with_nanosecond_stamps_and_a_text_column(tmp_path, log_rates):
    """`rostopic echo -p` writes %time in ns and a text frame_id: 'ns' is a unit, the text
    column is skipped with '-' (it failed the whole read), and read as data it is named."""
    n = 2000
    stamps = 1_700_000_000_000_000_000 + np.arange(n, dtype=np.int64) * 20_000_000  # 50 Hz
    p = tmp_path / "imu.csv"
    with open(p, "w") as fh:
        fh.write("%time,field.header.frame_id,x,y,z\n")
        for k in range(n):
            g = log_rates[k, :3]
            fh.write(f"{stamps[k]},imu_link,{float(g[0])!r},{float(g[1])!r},{float(g[2])!r}\n")
    cols, unit_map = ["t", "-", "gx", "gy", "gz"], {"t": "ns", "gx": "rad/s", "gy": "rad/s",
                                                    "gz": "rad/s"}  # fmt: skip
    log = allan.read_log(p, columns=cols, units=unit_map)
    # float64 holds an epoch in ns to 256 ns: the rate from the span, to 1e-8
    assert log.rate_hz == pytest.approx(RATE, rel=1e-8) and log.axes == ("gx", "gy", "gz")
    np.testing.assert_allclose(log.data, log_rates[:n, :3], rtol=1e-15, atol=0)
    assert allan.parse_units("t=ns,gyro=rad/s", cols)["t"] == "ns"
    with pytest.raises(ValueError, match="column 'frame' is not numbers"):
        allan.read_log(p, columns=["t", "frame", "gx", "gy", "gz"], units=unit_map)


# --- formats ---------------------------------------------------------------------------
def _full_spec():
    g = sensors.IMUSpec.from_datasheet(
        gyro_bias="0.5 deg/h",
        arw="0.15 deg/sqrt(h)",
        gyro_instability="0.3 deg/h",
        gyro_correlation_time="300 s",
        gyro_rrw="0.01 deg/h/sqrt(h)",
        gyro_misalignment="20 arcsec",
        accel_bias="50 ug",
        vrw="0.06 m/s/sqrt(h)",
        accel_instability="10 ug",
        accel_scale_factor="300 ppm",
        gyro_scale_factor="500 ppm",
    )
    gyro = sensors.SensorSpec(
        **{**g.gyro.__dict__, "random_walk": np.array([1.1e-5, 4.3e-5, 4.4e-5])}
    )
    return sensors.IMUSpec(gyro=gyro, accel=g.accel)


def _same(a: sensors.IMUSpec, b: sensors.IMUSpec, skip=()) -> list[str]:
    diff = []
    for triad in ("gyro", "accel"):
        for field in sensors.SensorSpec.__dataclass_fields__:
            if field in skip:
                continue
            x, y = getattr(a, triad).axes(field), getattr(b, triad).axes(field)
            if not np.array_equal(x, y):
                diff.append(f"{triad}.{field}: {x} != {y}")
    return diff


def test_imu_toml_round_trip_is_bit_for_bit(tmp_path):
    spec = _full_spec()
    p = tmp_path / "imu.toml"
    formats.write_imu_toml(spec, p, comment="from a test")
    assert _same(spec, sensors.load_imu(p)) == []
    text = p.read_text()
    assert text.startswith("# from a test") and "deg/sqrt(h)" in text and "ug" in text


def test_imu_toml_round_trips_bit_for_bit_whatever_the_value(tmp_path):
    """Fitted values of every field, seeded: each reads back to the same float (a unit such
    as deg/h/sqrt(h) reaches only some floats: those are written in SI; 1-2 ulp were lost
    on ~8 % of the random walks and rate random walks)."""
    rng = np.random.default_rng(7)
    for k in range(60):
        gyro = sensors.SensorSpec(
            bias=rng.uniform(1e-8, 1e-5), instability=rng.uniform(1e-8, 1e-5),
            correlation_time=rng.uniform(1.0, 1e4), random_walk=rng.uniform(1e-6, 1e-3),
            rate_random_walk=rng.uniform(1e-8, 1e-5, 3),
        )  # fmt: skip
        accel = sensors.SensorSpec(
            bias=rng.uniform(1e-5, 1e-2), random_walk=rng.uniform(1e-5, 1e-2),
            rate_random_walk=rng.uniform(1e-7, 1e-3),
        )  # fmt: skip
        spec = sensors.IMUSpec(gyro=gyro, accel=accel)
        p = tmp_path / f"imu{k}.toml"
        formats.write_imu_toml(spec, p)
        assert _same(spec, sensors.load_imu(p)) == [], p.read_text()


def test_a_kalibr_file_never_holds_a_zero_density(tmp_path):
    """Kalibr refuses a density <= 0: a spec without a rate random walk writes the floor
    and says so (it wrote 0.0, which read_kalibr accepted and Kalibr does not)."""
    spec = sensors.IMUSpec(gyro=sensors.SensorSpec(random_walk=1e-4),
                           accel=sensors.SensorSpec(random_walk=1e-3))  # fmt: skip
    p = tmp_path / "imu.yaml"
    left = formats.write_kalibr(spec, p, rate_hz=100.0)
    text = p.read_text()
    assert "gyroscope_random_walk: 1.0e-12" in text and ": 0.0 " not in text
    assert any("gyroscope_random_walk: the spec has none" in n for n in left)
    back, _ = formats.read_kalibr(p)
    assert back.gyro.rate_random_walk == formats.KALIBR_FLOOR


def test_kalibr_round_trip_and_conversions(tmp_path):
    spec = sensors.IMUSpec(
        gyro=sensors.SensorSpec(random_walk=1.6968e-04, rate_random_walk=1.9393e-05),
        accel=sensors.SensorSpec(random_walk=2.0e-3, rate_random_walk=3.0e-3),
    )
    p = tmp_path / "imu.yaml"
    assert formats.write_kalibr(spec, p, rate_hz=200.0) == []
    back, rate = formats.read_kalibr(p)
    assert _same(spec, back) == [] and rate == 200.0
    # Kalibr's densities are the continuous-time N and K: the discrete sigma at the IMU
    # rate is density x sqrt(rate) (the Kalibr wiki), i.e. N / sqrt(tau0) as in simulate()
    y = allan.simulate(200_000, 200.0, random_walk=back.gyro.random_walk, seed=3)
    assert float(y.std()) == pytest.approx(1.6968e-04 * math.sqrt(200.0), rel=0.01)
    # what Kalibr cannot hold: a Gauss-Markov instability folds into the random walk
    full = _full_spec()
    left = formats.write_kalibr(full, p, rate_hz=100.0)
    k, _ = formats.read_kalibr(p)
    s, tc = full.gyro.instability, full.gyro.correlation_time
    assert float(k.gyro.rate_random_walk) == pytest.approx(
        math.sqrt(full.gyro.rate_random_walk**2 + 2 * s**2 / tc), rel=1e-15
    )
    assert float(k.gyro.random_walk) == float(np.max(full.gyro.axes("random_walk")))
    assert any("folded" in line for line in left) and any("bias" in line for line in left)
    assert "# note:" in p.read_text()
    formats.write_kalibr(full, p, rate_hz=100.0, instability="drop")
    assert float(formats.read_kalibr(p)[0].gyro.rate_random_walk) == float(
        full.gyro.rate_random_walk
    )


def test_kalibr_file_as_people_write_it(tmp_path):
    p = tmp_path / "imu.yaml"
    p.write_text(
        "#Accelerometers\naccelerometer_noise_density: 1.86e-03   #Noise density\n"
        "accelerometer_random_walk:   4.33e-04\n#Gyroscopes\n"
        "gyroscope_noise_density:     1.87e-04\ngyroscope_random_walk: 1e-05\n"
        "rostopic: /imu0\nupdate_rate: 200.0\n"
    )
    spec, rate = formats.read_kalibr(p)
    assert spec.gyro.random_walk == 1.87e-4 and spec.gyro.rate_random_walk == 1e-5
    assert spec.accel.random_walk == 1.86e-3 and rate == 200.0
    # the same gyro noise in datasheet units: 1.87e-4 rad/s/sqrt(Hz) = 0.643 deg/sqrt(h)
    assert units.to(spec.gyro.random_walk, "deg/sqrt(h)") == pytest.approx(0.6428, rel=1e-3)
    p.write_text("gyroscope_noise_density: 1e-4\n")
    with pytest.raises(ValueError, match="missing gyroscope_random_walk"):
        formats.read_kalibr(p)
    p.write_text("gyroscope_noise_density: [1, 2\n")
    with pytest.raises(ValueError, match="not YAML"):
        formats.read_kalibr(p)


def test_matlab_round_trip_and_conventions(tmp_path):
    spec = _full_spec()
    p = tmp_path / "params.json"
    left = formats.write_matlab(spec, p)
    assert _same(spec, formats.read_matlab(p), skip=("scale_factor",)) == []
    assert any("scale factor" in line for line in left)
    raw = json.loads(p.read_text())
    g = raw["gyroparams"]
    assert g["NoiseType"] == "double-sided" and g["NoiseDensity"] == [1.1e-5, 4.3e-5, 4.4e-5]
    # BiasInstability is the IEEE 952 B: the Gauss-Markov sigma's peak deviation is 0.664 B
    peak = math.sqrt(allan.GM_PEAK[1]) * spec.gyro.instability
    assert peak == pytest.approx(0.664 * g["BiasInstability"], rel=1e-3)
    assert g["AxesMisalignment"] == pytest.approx(100 * spec.gyro.misalignment, rel=1e-15)
    # single-sided densities are sqrt(2) larger than the two-sided N
    raw["gyroparams"].update(NoiseType="single-sided", NoiseDensity=2e-5, RandomWalk=4e-9)
    del raw["inspro"]
    p.write_text(json.dumps(raw))
    back = formats.read_matlab(p)
    assert back.gyro.random_walk == pytest.approx(2e-5 / math.sqrt(2), rel=1e-15)
    assert back.gyro.rate_random_walk == pytest.approx(4e-9 / math.sqrt(2), rel=1e-15)
    assert back.gyro.correlation_time == 3600.0  # the default without the inspro table
    raw["gyroparams"]["NoiseType"] = "one-sided"
    p.write_text(json.dumps(raw))
    with pytest.raises(ValueError, match="NoiseType='one-sided'"):
        formats.read_matlab(p)


def test_a_spec_written_from_a_fit_reads_back_the_same(tmp_path, log_rates):
    ad = allan.deviation(log_rates, RATE, axes=allan.GYRO_AXES + allan.ACCEL_AXES)
    fits = {a: allan.fit(ad, a) for a in ad.axes}
    spec = allan.imu_spec(fits)
    p = tmp_path / "fit.toml"
    formats.write_imu_toml(spec, p)
    assert _same(spec, sensors.load_imu(p)) == []
    np.testing.assert_allclose(
        spec.gyro.axes("random_walk"), 0.15 * units.DEG_PER_SQRT_HOUR, rtol=0.03
    )


# --- the command -----------------------------------------------------------------------
def _run(args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def csv_log(tmp_path_factory, log_rates):
    p = tmp_path_factory.mktemp("log") / "static.csv"
    t = np.arange(len(log_rates)) / RATE
    head = ["t [s]", "gx [deg/s]", "gy [deg/s]", "gz [deg/s]", "ax [g]", "ay [g]", "az [g]"]
    scale = np.array([units.DEG] * 3 + [units.G0] * 3)
    _write_csv(p, np.column_stack([t, log_rates / scale]), head)
    return p


def test_cli_allan_text_json_and_files(tmp_path, csv_log):
    files = {
        "--imu-out": tmp_path / "imu.toml",
        "--kalibr-out": tmp_path / "imu.yaml",
        "--matlab-out": tmp_path / "m.json",
        "--plot": tmp_path / "allan.png",
        "--csv": tmp_path / "allan.csv",
    }
    code, out, err = _run(["allan", csv_log, *(x for kv in files.items() for x in kv)])
    assert code == 0, err
    assert "N random walk [deg/sqrt(h)]" in out and "N random walk [m/s/sqrt(h)]" in out
    assert "50 Hz" in out and "random walk" in out.split("gyro: ")[1].splitlines()[0]
    for p in files.values():
        assert p.is_file() and p.stat().st_size > 0
    spec = sensors.load_imu(files["--imu-out"])
    np.testing.assert_allclose(
        spec.gyro.axes("random_walk"), 0.15 * units.DEG_PER_SQRT_HOUR, rtol=0.03
    )
    header = files["--csv"].read_text().splitlines()[0]
    assert "tau [s]" in header and "gx [deg/h]" in header and "az fit [ug]" in header
    code, out, _ = _run(["allan", csv_log, "--json"])
    data = json.loads(out)
    gx = data["axes"]["gx"]["terms"]["random_walk"]
    assert gx["unit"] == "deg/sqrt(h)" and gx["low"] <= 0.15 <= gx["high"] and gx["constrained"]
    assert data["log"]["rate_hz"] == RATE and data["imu"]["gyro"]["random_walk"]
    # the numbers printed are the API's
    ad = allan.deviation(allan.read_log(csv_log).data, RATE)
    np.testing.assert_allclose(data["axes"]["gx"]["deviation"], ad.deviation[0], rtol=1e-12)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["{log}", "--rate", "fast"], "--rate: rate='fast'"),
        (["{log}", "--confidence", "1.5"], "--confidence: 1.5"),
        (["{log}", "--per-octave", "0"], "--per-octave: 0"),
        (["{log}", "--per-octave", "1000"], "--per-octave: 1000; expected an integer from 1 to 64"),
        (["{tmp}/none.csv"], "no such file"),
        (["{tmp}"], "is a directory, not a log file"),
        (["{log}", "--imu-out", "{tmp}/imu.txt"], "--imu-out"),
        (["{log}", "--kalibr-out", "/proc/x.yaml"], "--kalibr-out '/proc/x.yaml': cannot write"),
        (["{log}", "--units", "deg/s"], "--units: positional units need --columns"),
        (["{log}", "--columns", "t,gx"], "7 columns in the file, 2 names"),
        (
            ["{log}", "--columns", "t,gx,gy,gz,ax,ay,az", "--units", "m,m,m,m,m,m"],
            "expected an angular rate",
        ),
    ],
)
def test_cli_allan_bad_input_one_line_exit_2_nothing_written(tmp_path, csv_log, args, message):
    before = sorted(tmp_path.iterdir())
    code, out, err = _run(["allan", *(a.format(log=csv_log, tmp=tmp_path) for a in args)])
    lines = err.splitlines()
    assert code == 2 and out == "" and len(lines) == 1, err
    assert lines[0].startswith("inspro allan: error: ") and message in lines[0], lines[0]
    assert sorted(tmp_path.iterdir()) == before


# --- built-in parts --------------------------------------------------------------------
def test_built_in_parts_load_with_their_sources_and_datasheet_values():
    parts = sensors.parts()
    assert {"stim300", "hg1700", "hg9900", "imu-fsas", "mti-1", "mti-g"} <= set(parts)
    for name, line in parts.items():
        spec = sensors.load_imu(name)
        assert "(" in line and len(line.split(": ", 1)[1]) > 20, (name, line)  # a source
        assert spec.gyro.bias > 0 and spec.accel.bias > 0, name
    stim = sensors.load_imu("stim300")  # the datasheet's figures (issue 15)
    assert units.to(stim.gyro.bias, "deg/h") == pytest.approx(0.5, rel=1e-12)
    assert units.to(stim.gyro.random_walk, "deg/sqrt(h)") == pytest.approx(0.15, rel=1e-12)
    assert units.to(stim.accel.bias, "mg") == pytest.approx(0.05, rel=1e-12)
    assert units.to(stim.accel.random_walk, "m/s/sqrt(h)") == pytest.approx(0.06, rel=1e-12)
    assert units.to(stim.gyro.scale_factor, "ppm") == pytest.approx(500, rel=1e-12)
    assert units.to(stim.accel.scale_factor, "ppm") == pytest.approx(300, rel=1e-12)
    # a noise density in deg/s/sqrt(Hz) is an ARW: x 60 gives deg/sqrt(h) (physics.md sec. 7)
    mti = sensors.load_imu("mti-1")
    assert units.to(mti.gyro.random_walk, "deg/sqrt(h)") == pytest.approx(0.007 * 60, rel=1e-12)
    assert units.to(mti.accel.random_walk, "m/s/sqrt(h)") == pytest.approx(
        120e-6 * units.G0 * 60, rel=1e-12
    )


def test_parts_by_name_on_the_command_line(tmp_path):
    code, out, err = _run(["covariance", "--imu", "stim300", "--duration", "5min", "--step", "5s"])
    assert code == 0, err
    assert "IMU: --imu stim300" in out and "0.15 deg/sqrt(h)" in out
    code, out, err = _run(["covariance", "--imu", "stim3000", "--duration", "5min"])
    assert code == 2 and "nor is it a built-in part (hg1700" in err


def test_cli_gaps_give_null_estimates_and_unnamed_axes_no_spec(tmp_path):
    y = allan.simulate(5000, 10.0, random_walk=1e-3, axes=2, seed=1)
    y[2400:2600, 0] = np.nan  # every window of the longest tau crosses the gap on gx only
    p = tmp_path / "gap.npy"
    np.save(p, y)
    base = ["allan", p, "--rate", "10Hz", "--columns", "gx,wheel", "--units", "rad/s,rad/s"]
    code, out, err = _run([*base, "--json"])
    assert code == 0, err
    data = json.loads(out)  # strict JSON: no NaN
    assert data["axes"]["gx"]["deviation"][-1] is None
    assert data["axes"]["wheel"]["deviation"][-1] > 0 and data["imu"] is None
    code, out, err = _run([*base, "--imu-out", tmp_path / "imu.toml"])
    assert code == 2 and "a spec needs all three axes of a triad, named gx" in err
    assert not (tmp_path / "imu.toml").exists()
