"""The command keeps its own persistent compilation cache (repeat runs skip compiling), in
$INSPRO_CACHE_DIR or the user's cache directory; INSPRO_CACHE_DIR="" turns it off; the
answers do not depend on it; the traced programs kept beside it (jax.export) give the run's
own numbers. (Start-up times are benchmarks/bench_cli.py's, not a test's.)"""

import contextlib
import json
import os
import subprocess
import sys
from pathlib import Path

INSPRO = Path(sys.executable).parent / "inspro"
ARGV = ["drift", "--duration", "1h", "--step", "60s", "--json"]


def _run(tmp_path, argv=ARGV, **env):
    base = {k: v for k, v in os.environ.items() if not k.startswith(("JAX_", "INSPRO_", "XDG_"))}
    base.pop("PYTHONUNBUFFERED", None)  # stdout buffered, as a user's pipe is
    base["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    proc = subprocess.run(
        [str(INSPRO), *argv], env=base | env, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@contextlib.contextmanager
def _traced():
    """The names of the functions JAX traces inside the block (its monitoring events)."""
    import jax

    traced: list[str] = []

    def listen(event, _seconds, fun_name=None, **_kw):
        if event.endswith("jaxpr_trace_duration"):
            traced.append(str(fun_name))

    jax.monitoring.register_event_duration_secs_listener(listen)
    try:
        yield traced
    finally:
        jax.monitoring.unregister_event_duration_listener(listen)


@contextlib.contextmanager
def _keeping(folder):
    """Traced programs kept in ``folder`` inside the block (inspro._programs), as the CLI
    keeps them; none kept, and none held in memory, after it."""
    from inspro import _programs

    _programs.keep_in(folder)
    try:
        yield
    finally:
        _programs.keep_in(None)
        _programs._LOADED.clear()


def test_the_command_caches_its_compilations_where_told(tmp_path):
    cache = tmp_path / "cache"
    out = _run(tmp_path, INSPRO_CACHE_DIR=str(cache))
    assert any(cache.iterdir())  # compiled programs stored
    assert not (tmp_path / "xdg").exists()
    again = _run(tmp_path, INSPRO_CACHE_DIR=str(cache))
    off = _run(tmp_path, INSPRO_CACHE_DIR="")
    assert out == again == off  # the cache changes the time, not the answer
    # the whole answer came through the pipe (the process ends without the interpreter's
    # teardown, its output flushed first: inspro.cli._end)
    assert json.loads(out)["total"] and out.endswith("}\n")
    assert not (tmp_path / "xdg").exists()
    _run(tmp_path)  # by default: the user's cache directory
    assert any((tmp_path / "xdg" / "inspro" / "jax").iterdir())


def test_a_kept_traced_program_gives_the_runs_own_numbers(tmp_path):
    """The command keeps its largest traced programs (inspro._programs, jax.export) beside
    its compilation cache (the run's and the radial quantile's among them); a kept program,
    read back by a later process or called again, gives the numbers of the run's own jit
    (R95 through the kept quantile); a file that cannot be read is traced again."""
    import numpy as np

    from inspro import _programs, aided

    mission = aided.load_mission(
        Path(__file__).parent.parent / "examples" / "tactical-60s-aided.toml"
    )
    ref = mission.run()
    with _keeping(tmp_path / "programs"):
        runs = [mission.run()]  # traced, exported, written, called
        (kept,) = (tmp_path / "programs").glob("run-*.jaxexport")
        assert list((tmp_path / "programs").glob("radial-quantile-*.jaxexport"))  # CEP, R95
        _programs._LOADED.clear()
        runs.append(mission.run())  # read back from the file, as a new process does
        kept.write_bytes(b"not a program")
        _programs._LOADED.clear()
        runs.append(mission.run())  # traced again and rewritten
        assert kept.stat().st_size > 1000
    for run in runs:
        assert np.allclose(run.r95, ref.r95, rtol=1e-12, atol=0.0)
        for g, c in ref.contributions.items():
            assert np.allclose(run.contributions[g], c, rtol=1e-12, atol=1e-300), g
    argv = ["aided", str(Path(__file__).parent.parent / "examples" / "tactical-60s-aided.toml")]
    _run(tmp_path, argv, INSPRO_CACHE_DIR=str(tmp_path / "cache"))
    assert list((tmp_path / "cache" / "programs").glob("run-*.jaxexport"))


def test_the_budgets_kept_cost_derivative_gives_its_own_numbers_and_traces_nothing(tmp_path):
    """``inspro budget``'s derivative of the optimal cost (a forward-mode Jacobian through the
    3D rows) is kept like the run: read back by a later process, it traces none of the
    model again and gives the numbers of its own jit; a mission on an Earth turning faster
    (a number the program holds, not an input) is another program, not a stale one."""
    import dataclasses

    from inspro import _programs, budget, units
    from inspro.earth import WGS84

    req = budget.Requirement(bound=1.5 * units.NMI, statistic="1-sigma")
    src = {
        "eps_g": budget.SourceBudget(0.01 * units.DEG_PER_HOUR, 30e3),
        "eps_a": budget.SourceBudget(50 * units.MICRO_G, 10e3),
        "psi0": budget.SourceBudget(fixed=5 * units.ARCSEC),
        "psi_z0": budget.SourceBudget(fixed=0.5 * units.ARCMIN),
        "eps_gz": budget.SourceBudget(fixed=0.01 * units.DEG_PER_HOUR),
    }

    def derivative(rate_factor):
        earth = dataclasses.replace(WGS84, rate=WGS84.rate * rate_factor)
        m = budget.Mission(duration=2 * units.HOUR, latitude=0.7, points=7, earth=earth,
                           model="local-level")  # fmt: skip
        a = budget.Allocator(m, req, src)
        d = a.cost_derivative(a.solve())
        return d["latitude"], d["duration"]

    def close(a, b):
        return all(abs(x - y) <= 1e-9 * abs(y) for x, y in zip(a, b, strict=True))

    ref = derivative(1.0)
    with _keeping(tmp_path / "programs"):
        kept = derivative(1.0)  # traced, exported, written
        assert list((tmp_path / "programs").glob("budget-cost-derivative-*.jaxexport"))
        _programs._LOADED.clear()  # as a new process
        with _traced() as traced:
            again = derivative(1.0)
        faster = derivative(1.5)
    assert set(traced) <= {"call_exported"}, traced  # the kept programs only, no model
    assert close(kept, ref) and close(again, ref), (kept, again, ref)
    alone = derivative(1.5)  # the faster Earth's own numbers, by its own jit
    assert close(faster, alone) and not close(faster, ref), (faster, alone, ref)


def test_the_local_level_propagation_is_kept_and_read_back_traces_nothing(tmp_path):
    """``inspro drift --model local-level`` keeps its 3D propagation like the aided run:
    read back as a new process would, it traces nothing of the model (its inputs, a
    stationary environment and the Earth, arrive as float64 NumPy: no conversion programs
    either) and gives the numbers of its own jit; a grid of another length is another
    program. A north accelerometer bias b = 1e-4 m/s^2 at rest gives the Schuler loop's
    b (1 - cos w t) / w^2 north (w = sqrt(g / R); Earth rate's coupling over 5 min ~1e-4
    of it)."""
    import numpy as np

    from inspro import _programs, local_level
    from inspro.earth import WGS84

    errors = local_level.INSErrors(accel_bias=np.array([1e-4, 0.0, 0.0]))
    t = np.linspace(0.0, 300.0, 41)  # a shape no other test uses

    def north(grid):
        return np.asarray(local_level.propagate(errors, grid, 0.7).position[..., 0])

    ref = north(t)
    with _keeping(tmp_path / "programs"):
        kept = north(t)  # traced, exported, written
        assert list((tmp_path / "programs").glob("local-level-propagate-*.jaxexport"))
        _programs._LOADED.clear()  # as a new process
        with _traced() as traced:
            again = north(t)
        longer = north(np.linspace(0.0, 300.0, 43))
        files = list((tmp_path / "programs").glob("local-level-propagate-*.jaxexport"))
    assert set(traced) <= {"call_exported"}, traced
    assert np.allclose(kept, ref, rtol=1e-12, atol=1e-12)
    assert np.allclose(again, ref, rtol=1e-12, atol=1e-12)
    assert longer.shape == (43,) and np.isclose(longer[-1], ref[-1], rtol=1e-12)
    assert len(files) == 2  # the longer grid's own program beside the first
    w = float(WGS84.schuler_frequency)
    assert np.allclose(ref, 1e-4 * (1 - np.cos(w * t)) / w**2, rtol=1e-3, atol=1e-9)


def test_the_covariance_engines_programs_are_kept_and_read_back_trace_nothing(tmp_path):
    """The covariance analyses' engine programs (the constant groups' responses and their
    outer products, each noisy group's recursion) are kept like the run: read back, none of
    them is traced again and the numbers are their own jit's; the east gyro's angle random
    walk N gives the single channel's closed form R^2 N^2 (3t/2 - 2 sin(w t)/w +
    sin(2 w t)/(4 w)) (1e-6)."""
    import numpy as np

    from inspro import _programs, covariance, units
    from inspro.earth import WGS84
    from inspro.sensors import IMUSpec, SensorSpec

    n, b = 0.002 * units.DEG_PER_SQRT_HOUR, 0.01 * units.DEG_PER_HOUR
    imu = IMUSpec(
        gyro=SensorSpec(random_walk=np.array([0.0, n, 0.0]), bias=np.array([0.0, b, 0.0]))
    )
    t = np.linspace(0.0, 7200.0, 37)  # a shape no other test uses

    def run():
        c = covariance.covariance(imu, t, 0.7, model="single-channel")
        return {g: np.asarray(p[:, 0, 0]) for g, p in c.contributions.items()}

    ref = run()
    with _keeping(tmp_path / "programs"):
        kept = run()
        names = {p.name.rsplit("-", 1)[0] for p in (tmp_path / "programs").iterdir()}
        _programs._LOADED.clear()  # as a new process
        with _traced() as traced:
            again = run()
    assert {"responses", "outer", "noisy-group"} <= names, names
    assert not {"propagate_outputs", "_outer", "_noisy_group"} & set(traced), traced
    for got in (kept, again):
        assert got.keys() == ref.keys()
        for g in ref:
            assert np.allclose(got[g], ref[g], rtol=1e-12, atol=1e-300), g
    r, w = WGS84.radius, WGS84.schuler_frequency
    law = r**2 * n**2 * (1.5 * t - 2 * np.sin(w * t) / w + np.sin(2 * w * t) / (4 * w))
    arw = next(v for g, v in ref.items() if "random walk" in g)
    assert np.max(np.abs(arw - law)) < 1e-6 * np.max(law)


def test_given_numbers_a_closed_form_and_a_quantile_compile_one_program_each():
    """Op by op, JAX traces and compiles every small operation for every new shape in every
    process (~60 programs for one closed form); given numbers, the closed forms run as one
    program and the radial quantile pads and cuts in NumPy around its own. Shapes no other
    test uses, so that nothing is cached before."""
    import numpy as np

    from inspro import schuler
    from inspro._uncertainty import radial_quantile
    from inspro.earth import WGS84

    with _traced() as traced:
        t = np.linspace(0.0, 5200.0, 53)
        s = schuler.closed_form(schuler.ChannelErrors(eps_a=np.full(3, 1e-4)), t, 0.7)
        closed = list(traced)
        traced.clear()
        cov = np.zeros((7, 53, 2, 2))
        cov[..., 0, 0], cov[..., 1, 1] = 4.0, 1.0
        r = radial_quantile(cov, 0.5)
    assert closed == ["_closed_form_core"], closed
    assert set(traced) <= {"_radial_quantile"}, traced
    assert s.position.shape == (3, 53) and r.shape == (7, 53)
    # the numbers: the accelerometer's closed form and the quantile of sigmas 2 and 1 m
    w = float(WGS84.schuler_frequency)
    expected = 1e-4 * (1 - np.cos(w * t)) / w**2
    assert np.allclose(np.asarray(s.position[0]), expected, rtol=1e-9, atol=1e-9)
    assert 1.0 < float(r[0, 0]) < 2.0


_STATS_CHECK = """
import json, sys
import inspro.budget
loaded = "scipy.stats" in sys.modules
from cvxpy.atoms import quantum_rel_entr
atom = sys.modules["cvxpy.atoms.quantum_rel_entr"]
deferred = float(atom.entropy([0.2, 0.3, 0.5]))
import scipy.stats
print(json.dumps({
    "loaded": loaded,
    "deferred": deferred,
    "real": float(scipy.stats.entropy([0.2, 0.3, 0.5])),
    "module": type(scipy.stats).__name__ == "module" and scipy.stats is sys.modules["scipy.stats"],
    "norm": float(scipy.stats.norm.ppf(0.975)),
}))
"""


def test_budgeting_does_not_load_scipy_stats_and_scipy_stats_stays_scipys():
    """``inspro.budget`` imports cvxpy without SciPy's statistics package (0.6-0.8 s of a
    budget command's start, for an atom inspro never builds): after ``import inspro.budget``
    in a fresh interpreter ``scipy.stats`` is not loaded, the atom's ``entropy`` is SciPy's
    (-sum p ln p: 1.0297 nats for (0.2, 0.3, 0.5)), and a later ``import scipy.stats`` is
    the real package (its normal quantile 1.959964)."""
    import json
    import math

    proc = subprocess.run(
        [sys.executable, "-c", _STATS_CHECK], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got["loaded"] is False
    expected = -sum(p * math.log(p) for p in (0.2, 0.3, 0.5))
    assert math.isclose(got["deferred"], expected, rel_tol=1e-14)
    assert math.isclose(got["real"], expected, rel_tol=1e-14)
    assert got["module"] is True
    assert math.isclose(got["norm"], 1.959963984540054, rel_tol=1e-12)
