"""Every answer right or refused: a table of bad or unusual inputs, each with the exit status
and the message it must give. Errors are one line on stderr, exit 2, nothing on stdout and
nothing written; no row may raise (a traceback). The mechanism is shared (one reader of the
files users write, one unit parser, one output check, one finiteness check), so the rows
are examples of categories, not the only cases handled."""

import contextlib
import io

import pytest

from inspro import aided, cli, sensors
from inspro.budget import DEFAULT_STUDY

STUDY = DEFAULT_STUDY
IMU = '[gyro]\nbias = "0.01 deg/h"\n[accel]\nbias = "50 ug"\n'


MISSION = """
[mission]
step = "1 s"
duration = "5 min"
[trajectory]
latitude = "45 deg"
[imu]
grade = "tactical"
[[aid]]
type = "gnss-position"
sigma = "2 m"
rate = "1 Hz"
outages = [["4 min", "5 min"]]
[[requirement]]
kind = "outage"
bound = "50 m"
"""


def _edit(old, new):
    assert old in STUDY, old
    return STUDY.replace(old, new)


ROWS = [
    # --- strict study, IMU and catalog files: unknown names, with the nearest valid one
    ("typo in [requirement]", ["budget", "{s}"], {"s": _edit('statistic = "95%"', 'statistc = "95%"')},
     2, "unknown key 'statistc'; did you mean 'statistic'?"),
    ("typo in [mission]", ["budget", "{s}"], {"s": _edit('alignment = "given"', 'alignmnt = "given"')},
     2, "unknown key 'alignmnt'; did you mean 'alignment'?"),
    ("typo in [sources.*]", ["budget", "{s}"], {"s": _edit('exponent = 1.0\nlower = "0.0005', 'exponnt = 1.0\nlower = "0.0005')},
     2, "unknown key 'exponnt'; did you mean 'exponent'?"),
    ("unknown table", ["budget", "{s}"], {"s": STUDY + "\n[extra]\nx = 1\n"}, 2, "unknown table 'extra'"),
    ("typo in [catalog]", ["budget", "{s}"], {"s": _edit('slots = ["gyro"', 'slot = ["gyro"')},
     2, "unknown key 'slot'; did you mean 'slots'?"),
    ("cost beside fixed", ["budget", "{s}"], {"s": _edit('fixed = "5 arcsec"', 'fixed = "5 arcsec"\ncost = 3')},
     2, "has 'fixed' and cost: a fixed spec has no cost model"),
    ("negative fixed spec", ["budget", "{s}"], {"s": _edit('fixed = "5 arcsec"', 'fixed = "-5 arcsec"')},
     2, "[sources.psi0] fixed = '-5 arcsec' must be >= 0"),
    ("non-integer points", ["budget", "{s}"], {"s": _edit("points = 241", "points = 2.5")},
     2, "mission.points = 2.5 must be an integer >= 2"),
    ("grace beyond the mission", ["budget", "{s}"], {"s": _edit('grace = "1 h"', 'grace = "5 h"')},
     2, "requirement.grace = '5 h' must lie within the mission ('4 h')"),
    ("profile beyond the mission", ["budget", "{s}"],
     {"s": _edit('rate = "1 nmi/h"\ngrace = "1 h"', 'profile = [["1 h", "1 nmi"], ["6 h", "3 nmi"]]')},
     2, "requirement.profile time '6 h' is beyond the mission ('4 h')"),
    ("a directory for a study", ["budget", "{dir}"], {}, 2, "is a directory, not a file"),
    ("a missing study", ["budget", "{tmp}/nope.toml"], {}, 2, "does not exist"),
    ("typo in an IMU file", ["covariance", "--imu", "{i}", "--duration", "10min"],
     {"i": IMU.replace("bias =", "biass =", 1)}, 2, "unknown field 'biass'; did you mean 'bias'?"),
    ("unknown IMU table", ["covariance", "--imu", "{i}"], {"i": IMU + "[magnetometer]\nx = 1\n"},
     2, "unknown table 'magnetometer'"),
    ("a directory for an IMU file", ["covariance", "--imu", "{dir}"], {}, 2, "is a directory"),
    # --- ambiguous bare numbers; zero needs no unit
    ("bare scale factor", ["covariance", "--gyro-scale-factor", "100", "--duration", "10min"], {},
     2, "a bare 100 would mean 10000 %"),
    ("bare scale factor in a file", ["covariance", "--imu", "{i}", "--duration", "10min"],
     {"i": IMU + 'scale_factor = "300"\n'}, 2, "accel.scale_factor: '300' has no unit"),
    ("zero without a unit", ["drift", "--tilt", "0", "--duration", "1h", "--step", "60s"], {}, 0, ""),
    ("scale factor with a unit", ["covariance", "--gyro-scale-factor", "100 ppm", "--duration", "10min"],
     {}, 0, ""),
    # --- messages in the user's units, as written
    ("latitude out of range", ["budget", "{s}"], {"s": _edit('latitude = "45 deg"', 'latitude = "91 deg"')},
     2, "mission.latitude = '91 deg' is outside [-90, 90] deg"),
    ("negative duration", ["budget", "{s}"], {"s": _edit('duration = "4 h"', 'duration = "-1 h"')},
     2, "mission.duration = '-1 h' must be positive"),
    ("latitude flag", ["drift", "--latitude", "91"], {}, 2, "--latitude: '91' is outside [-90, 90] deg"),
    ("negative rate", ["budget", "{s}"], {"s": _edit('rate = "1 nmi/h"', 'rate = "-1 nmi/h"')},
     2, "requirement.rate = '-1 nmi/h' must be positive"),
    # --- a requirement that cannot be met: status 1 from budget and report alike, the reason
    ("infeasible budget", ["budget", "{s}"], {"s": _edit('rate = "1 nmi/h"', 'rate = "0.001 nmi/h"')},
     1, "infeasible"),
    ("infeasible report", ["report", "{s}", "-o", "{tmp}/r.html"],
     {"s": _edit('rate = "1 nmi/h"', 'rate = "0.001 nmi/h"')}, 1, "infeasible"),
    # --- out-of-range numbers on the command line
    ("seed beyond 64 bits", ["montecarlo", "--seed", str(2**70), "--duration", "10min"], {},
     2, "--seed: 1180591620717411303424 must be an integer in [0, 2^63)"),
    ("negative seed", ["montecarlo", "--seed", "-1", "--duration", "10min"], {}, 2, "--seed: -1"),
    ("a Monte Carlo of hours", ["montecarlo", "--samples", "100000000", "--duration", "24h"], {},
     2, "--samples: 100,000,000 samples x 1,441 output times is about 8 h of work on 2 cores "
     "(at most 1 h): use fewer --samples"),
    # --- results that cannot be trusted are not printed as numbers
    ("overflowing tilt", ["drift", "--tilt", "1e308 rad", "--duration", "1h", "--step", "60s"], {},
     2, "the result is not finite (NaN or inf)"),
    ("overflowing tilt, JSON", ["drift", "--tilt", "1e308 rad", "--duration", "1h", "--step", "60s",
                                "--json"], {}, 2, "the result is not finite"),
    ("overflow with a plot", ["drift", "--tilt", "1e308 rad", "--duration", "1h", "--step", "60s",
                              "--plot", "{tmp}/d.png"], {}, 2, "the result is not finite"),
    # --- runs that cannot fit in memory: refused up front with the estimate (test_memory.py
    # runs more under a real limit)
    ("ten million constraint times", ["budget", "{s}"], {"s": _edit("points = 241", "points = 10000000")},
     2, "mission.points: this run needs about 200.0 GB"),
    # --- outputs that cannot be written: refused before the work
    ("plot into /proc", ["drift", "--plot", "/proc/x.png"], {}, 2, "--plot '/proc/x.png': cannot write in '/proc'"),
    ("report into /proc", ["report", "-o", "/proc/r.html"], {}, 2, "--output '/proc/r.html': cannot write in '/proc'"),
    ("plot onto a directory", ["drift", "--plot", "{dir}/x.png"], {"dir/x.png/": None}, 2, "is a directory"),
    # --- aided missions: the same strict files, the same one-line errors
    ("missing mission", ["aided", "{tmp}/none.toml"], {}, 2, "mission file"),
    ("unknown aid type", ["aided", "{m}"], {"m": MISSION.replace('"gnss-position"', '"gps"')},
     2, "aid[0].type = 'gps'; expected one of gnss-position"),
    ("aid faster than the step", ["aided", "{m}"], {"m": MISSION.replace('rate = "1 Hz"', 'rate = "5 Hz"')},
     2, "faster than the step"),
    ("outage outside the mission", ["aided", "{m}"], {"m": MISSION.replace('["4 min", "5 min"]', '["5 min", "4 min"]')},
     2, "must satisfy 0 <= start < end"),
    ("overlapping outages", ["aided", "{m}"], {"m": MISSION.replace('[["4 min", "5 min"]]', '[["100 s", "140 s"], ["120 s", "160 s"]]')},
     2, "outages: (100, 140) s and (120, 160) s overlap or touch: give one interval (100, 160) s"),
    ("a filter that trusts GNSS exactly", ["aided", "{m}"],
     {"m": MISSION + '[filter]\nmeasurement_sigma = { "GNSS position noise" = "0 m" }\n'},
     2, "measurement_sigma['GNSS position noise']=0.0 must be positive"),
    ("negative initial uncertainty", ["aided", "{m}"], {"m": MISSION + '[initial]\nattitude = "-1 mrad"\n'},
     2, "[initial]: InitialUncertainty.attitude=-0.001 must be finite 1-sigma values >= 0"),
    ("legs as one inline table", ["aided", "{m}"], {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = {duration = "10 s"}')},
     2, "trajectory.legs = {'duration': '10 s'} must be a list of tables"),
    ("samples_per_second as text", ["aided", "{m}"], {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = [{duration = "5 min"}]\nsamples_per_second = "abc"')},
     2, "trajectory: samples_per_second='abc' must be a positive number [1/s]"),
    ("samples_per_second zero", ["aided", "{m}"], {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = [{duration = "5 min"}]\nsamples_per_second = 0')},
     2, "samples_per_second=0 must be a positive number [1/s]"),
    ("samples_per_second past memory", ["aided", "{m}"], {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = [{duration = "5 min"}]\nsamples_per_second = 1e9')},
     2, "would hold 3e+11 samples (at most 20,000,000, about 4 GB): lower samples_per_second"),
    ("empty trajectory CSV", ["aided", "{m}"],
     {"m": MISSION.replace('latitude = "45 deg"', 'file = "e.toml"'),
      "e": "time_s,latitude_deg,longitude_deg,altitude_m,v_north_m_s,v_east_m_s,v_down_m_s,roll_deg,pitch_deg,heading_deg\n"},
     2, "has 0 samples; needs two or more"),
    ("trajectory file a directory", ["aided", "{m}"], {"m": MISSION.replace('latitude = "45 deg"', 'file = "dir"')},
     2, "is a directory, not a CSV file"),
    ("measurement_sigma not a table", ["aided", "{m}"], {"m": MISSION + '[filter]\nmeasurement_sigma = "3 m"\n'},
     2, "filter.measurement_sigma = '3 m' must be a table of aid names"),
    ("outage past the mission's end", ["aided", "{m}"], {"m": MISSION.replace('["4 min", "5 min"]', '["4 min", "6 min"]')},
     2, "aid[0].outages: (240, 360) s goes past the mission's end (300 s)"),
    ("an aid that never measures", ["aided", "{m}"], {"m": MISSION.replace('rate = "1 Hz"', 'rate = "1e-6 Hz"')},
     2, "aid[0].rate = '1e-6 Hz' measures first at 1e+06 s, after the mission's end (300 s)"),
    ("bare turn (radians or degrees?)", ["aided", "{m}"], {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = [{duration = "5 min", turn = 1.5708}]')},
     2, "legs[0].turn: '1.5708' has no unit; expected a value of dimension angle"),
    ("bare latitude", ["aided", "{m}"], {"m": MISSION.replace('latitude = "45 deg"', 'latitude = 0.7')},
     2, "trajectory.latitude: '0.7' has no unit"),
    ("negative inline IMU value", ["aided", "{m}"], {"m": MISSION.replace('grade = "tactical"', '[imu.gyro]\nbias = "-1 deg/h"')},
     2, "m.toml: [imu]: [gyro] bias = '-1 deg/h' must be >= 0 (a 1-sigma value)"),
    ("bad inline IMU value", ["aided", "{m}"], {"m": MISSION.replace('grade = "tactical"', '[imu.gyro]\nbias = "x deg/h"')},
     2, "m.toml: [imu]: gyro.bias: 'x deg/h': expected a number"),
    ("rate requirement with a bound", ["aided", "{m}"], {"m": MISSION + '[[requirement]]\nkind = "rate"\nbound = "1 m"\n'},
     2, "needs 'rate' (only)"),
    ("--grades on a study", ["budget", "{s}", "--grades"], {"s": STUDY}, 2, "--grades: applies to aided missions"),
    ("a what-if on an aided mission", ["budget", "{m}", "--bound", "10 m"], {"m": MISSION},
     2, "--bound: the what-ifs apply to study files; on an aided mission edit its file"),
    ("unmet aided requirement", ["aided", "{m}"], {"m": MISSION.replace('bound = "50 m"', 'bound = "1 m"')}, 1, "NOT MET"),
    ("a negative correlation time in an IMU file", ["covariance", "--imu", "{i}"],
     {"i": '[gyro]\ninstability = "0.1 deg/h"\ncorrelation_time = "-10 s"\n'},
     2, "[gyro] correlation_time = '-10 s' must be > 0 (a time)"),
    ("csv into /proc", ["aided", "{m}", "--csv", "/proc/a.csv"], {"m": MISSION}, 2, "--csv '/proc/a.csv': cannot write"),
    ("a mission past memory (1000 h at 10 ms)", ["aided", "{m}"],
     {"m": MISSION.replace('duration = "5 min"', 'duration = "1000 h"').replace('step = "1 s"', 'step = "0.01 s"')},
     2, "is 360,000,000 steps: the run would keep about"),
    ("a stance period far too short", ["aided", "{m}"],
     {"m": MISSION.replace("[[aid]]", '[[aid]]\ntype = "zupt"\nsigma = "0.01 m/s"\nperiod = "1e-6 s"\nstance = ["0 s", "1e-7 s"]\n\n[[aid]]', 1)},
     2, "windows (at most 100,000): lengthen the period"),
    ("repeat = 1e8 legs", ["aided", "{m}"],
     {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = [{duration = "3 s"}]\nrepeat = 100000000')},
     2, "makes 100,000,000 legs (at most 100,000): repeat fewer times"),
    ("[[aids]] typo in budget", ["budget", "{m}"], {"m": MISSION.replace("[[aid]]", "[[aids]]")},
     2, "unknown table 'aids'; did you mean 'aid'?"),
    ("a 180 deg heading prior", ["aided", "{m}"],
     {"m": MISSION + '[initial]\nattitude = ["1 mrad", "1 mrad", "180 deg"]\n'},
     0, "inspro aided: warning: an attitude error of 180 deg exceeds 5 deg"),
    ("a 1e9 m altitude", ["aided", "{m}"],
     {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\naltitude = "1e9 m"\nlegs = [{duration = "5 min", speed = "10 m/s"}]')},
     0, "inspro aided: warning: an altitude of 1e+06 km exceeds 64 km (1 % of the Earth radius)"),
    ("a 50,000 deg/s turn", ["aided", "{m}"],
     {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = [{duration = "2 s", speed = "10 m/s", turn = "100000 deg"}, {duration = "298 s"}]')},
     0, "deg within one 1 s step (over 45 deg), where a step's mean environment describes the motion"),
    ("a weave without its period", ["aided", "{m}"],
     {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = [{duration = "5 min", weave = "5 deg"}]')},
     2, "trajectory.legs[0]: a weave needs both 'weave' (amplitude) and 'weave_period'"),
    ("a weave past 90 deg", ["aided", "{m}"],
     {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = [{duration = "5 min", weave = "100 deg", weave_period = "1 min"}]')},
     2, "legs[0] has weave 1.745329"),
    ("a sampled weave", ["aided", "{m}"],
     {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nsamples_per_second = 10\nlegs = [{duration = "5 min", weave = "5 deg", weave_period = "1 min"}]')},
     2, "samples_per_second samples level legs without weaves only"),
    ("a design objective that is no state", ["design", "{m}"],
     {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = [{duration = "5 min", speed = "10 m/s"}]')
      + '[design]\nstatistic = "roll"\nfree = [{leg = 1, field = "turn", lower = "-1 rad", upper = "1 rad"}]\n'},
     2, "[design].statistic = 'roll'; expected R95, DRMS, CEP50 (horizontal position) or a state: heading, gyro x bias"),
    ("a weave bound past 90 deg", ["design", "{m}"],
     {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = [{duration = "5 min", speed = "10 m/s"}]')
      + '[design]\nfree = [{leg = 1, field = "weave", lower = "0 deg", upper = "120 deg"}]\n'},
     2, "a weave's amplitude lies within +-pi/2 (90 deg)"),
    ("a tie to a leg that does not end at the outage", ["design", "{m}"],
     {"m": MISSION.replace('latitude = "45 deg"', 'latitude = "45 deg"\nlegs = [{duration = "3 min", speed = "10 m/s"}, {duration = "2 min"}]')
      + '[design]\noutage_after_leg = 1\nfree = [{leg = 1, field = "duration", lower = "1 min", upper = "4 min"}]\n'},
     2, "[design].outage_after_leg = 1: leg 1 ends at 180 s but the outage begins at 240 s"),
    ("a Gauss-Markov triad that is none", ["tune", "{m}"],
     {"m": MISSION + '[tune]\ngauss_markov = ["yaw"]\nknobs = [{knob = "arw", lower = "0.01 deg/sqrt(h)", upper = "1 deg/sqrt(h)"}]\n'},
     2, "[tune].gauss_markov = ['yaw'] must list the triads whose bias states become Gauss-Markov"),
    # --- the Earth: a sphere's constants and the ellipsoid are one choice or the other
    ("earth rate with the ellipsoid", ["drift", "--model", "local-level", "--earth", "wgs84-ellipsoid", "--earth-rate", "7e-5 rad/s"],
     {}, 2, "--earth-rate sets a sphere; give one or the other"),
    ("ellipsoid with the single channel", ["covariance", "--model", "single-channel", "--earth", "wgs84-ellipsoid"],
     {}, 2, "the single-channel model keeps the lecture notes' sphere"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("label", "argv", "files", "code", "message"), ROWS, ids=[r[0] for r in ROWS]
)
def test_bad_input(tmp_path, label, argv, files, code, message):
    made = {}
    (tmp_path / "dir").mkdir()
    for name, text in files.items():
        if name.endswith("/"):
            (tmp_path / name).mkdir(parents=True)
            continue
        path = tmp_path / f"{name}.toml"
        path.write_text(text)
        made[name] = str(path)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    args = [a.format(tmp=tmp_path, dir=tmp_path / "dir", **made) for a in argv]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        got = cli.main(args)  # a traceback would fail the test here
    assert got == code, (label, err.getvalue())
    if code == 2:
        assert out.getvalue() == ""
        lines = err.getvalue().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"inspro {args[0]}: error: "), lines
        assert message in lines[0], lines[0]
        assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before
    elif code == 1:  # a valid question without a feasible answer: the reason, on stdout
        assert message in out.getvalue() and err.getvalue() == ""
    else:
        assert message in err.getvalue()
        assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before


API_ROWS = [
    # (label, call, message): the Python API refuses what the files refuse, naming it
    ("negative initial attitude", lambda: aided.InitialUncertainty(attitude=-1e-3),
     "InitialUncertainty.attitude=-0.001 must be finite 1-sigma values >= 0"),
    ("two initial velocities", lambda: aided.InitialUncertainty(velocity=(1.0, 2.0)),
     "InitialUncertainty.velocity=(1.0, 2.0) must be one 1-sigma value or three"),
    ("NaN initial position", lambda: aided.InitialUncertainty(position=float("nan")),
     "InitialUncertainty.position=nan must be finite"),
    ("a filter that trusts an aid exactly",
     lambda: aided.FilterDesign(measurement_sigma={"gnss": 0.0}),
     "FilterDesign.measurement_sigma['gnss']=0.0 must be positive"),
    ("an aid's sigma with a unit", lambda: aided.GNSSPosition(sigma="2 m"),
     "GNSSPosition.sigma='2 m' must be positive numbers (SI: m, m/s or rad)"),
    ("a datasheet value of the wrong dimension", lambda: sensors.IMUSpec.from_datasheet(gyro_bias="1 m/s"),
     "gyro_bias='1 m/s': '1 m/s' has dimension velocity, expected angular rate"),
    ("a negative datasheet value", lambda: sensors.IMUSpec.from_datasheet(accel_bias="-1 ug"),
     "accel_bias='-1 ug': bias="),
    ("a NaN datasheet value", lambda: sensors.IMUSpec.from_datasheet(arw="nan deg/sqrt(h)"),
     "arw='nan deg/sqrt(h)': "),
    ("nested outages", lambda: aided.GNSSPosition(sigma=2.0, outages=[(100.0, 200.0), (120.0, 140.0)]),
     "outages: (100, 200) s and (120, 140) s overlap or touch: give one interval (100, 200) s"),
    ("an aided run past memory", lambda: aided.aided_covariance(sensors.from_grade("tactical"), 0.7, duration=3.6e6, step=0.01),
     "duration 3.6e+06 s at step 0.01 s is 360,000,000 steps: the run would keep about"),
    ("touching outages", lambda: aided.GNSSPosition(sigma=2.0, outages=[(140.0, 160.0), (100.0, 140.0)]),
     "outages: (100, 140) s and (140, 160) s overlap or touch: give one interval (100, 160) s"),
]  # fmt: skip


@pytest.mark.parametrize(("label", "call", "message"), API_ROWS, ids=[r[0] for r in API_ROWS])
def test_bad_api_input(label, call, message):
    with pytest.raises(ValueError) as err:
        call()
    assert message in str(err.value), str(err.value)


def test_windows_may_touch_and_zero_initial_uncertainty_is_fine():
    """What stays allowed: availability windows that touch or overlap (their union is when
    the aid measures), a zero or per-axis initial uncertainty."""
    g = aided.GNSSPosition(sigma=2.0, windows=[(1.0, 2.0), (0.0, 1.0), (1.5, 3.0)])
    assert g.windows == ((0.0, 1.0), (1.0, 2.0), (1.5, 3.0))
    init = aided.InitialUncertainty(attitude=(1e-3, 1e-3, 2e-3), velocity=0.0)
    assert list(init.axes("attitude")) == [1e-3, 1e-3, 2e-3]


def test_a_message_names_its_place_once(tmp_path):
    """An inline IMU table's error said 'm.toml: [imu]: m.toml: [imu]: gyro.bias ...'."""
    path = tmp_path / "m.toml"
    path.write_text(MISSION.replace('grade = "tactical"', '[imu.gyro]\nbias = "x deg/h"'))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        assert cli.main(["aided", str(path)]) == 2
    assert err.getvalue().count("[imu]:") == 1 and err.getvalue().count("m.toml") == 1
