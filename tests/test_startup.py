"""The command keeps its own persistent compilation cache (repeat runs skip compiling), in
$INSPRO_CACHE_DIR or the user's cache directory; INSPRO_CACHE_DIR="" turns it off; the
answers do not depend on it; the traced programs kept beside it (jax.export) give the run's
own numbers. (Start-up times are benchmarks/bench_cli.py's, not a test's.)"""

import os
import subprocess
import sys
from pathlib import Path

INSPRO = Path(sys.executable).parent / "inspro"
ARGV = ["drift", "--duration", "1h", "--step", "60s", "--json"]


def _run(tmp_path, **env):
    base = {k: v for k, v in os.environ.items() if not k.startswith(("JAX_", "INSPRO_", "XDG_"))}
    base["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    proc = subprocess.run(
        [str(INSPRO), *ARGV], env=base | env, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_the_command_caches_its_compilations_where_told(tmp_path):
    cache = tmp_path / "cache"
    out = _run(tmp_path, INSPRO_CACHE_DIR=str(cache))
    assert any(cache.iterdir())  # compiled programs stored
    assert not (tmp_path / "xdg").exists()
    again = _run(tmp_path, INSPRO_CACHE_DIR=str(cache))
    off = _run(tmp_path, INSPRO_CACHE_DIR="")
    assert out == again == off  # the cache changes the time, not the answer
    assert not (tmp_path / "xdg").exists()
    _run(tmp_path)  # by default: the user's cache directory
    assert any((tmp_path / "xdg" / "inspro" / "jax").iterdir())


def test_a_kept_traced_program_gives_the_runs_own_numbers(tmp_path):
    """The command keeps its largest traced programs (inspro._programs, jax.export) beside
    its compilation cache; a kept program, read back by a later process or called again,
    gives the numbers of the run's own jit; a file that cannot be read is traced again."""
    import numpy as np

    from inspro import _programs, aided

    mission = aided.load_mission(
        Path(__file__).parent.parent / "examples" / "tactical-60s-aided.toml"
    )
    ref = mission.run()
    _programs.keep_in(tmp_path / "programs")
    try:
        runs = [mission.run()]  # traced, exported, written, called
        (kept,) = (tmp_path / "programs").glob("run-*.jaxexport")
        _programs._LOADED.clear()
        runs.append(mission.run())  # read back from the file, as a new process does
        kept.write_bytes(b"not a program")
        _programs._LOADED.clear()
        runs.append(mission.run())  # traced again and rewritten
        assert kept.stat().st_size > 1000
    finally:
        _programs.keep_in(None)
        _programs._LOADED.clear()
    for run in runs:
        assert np.allclose(run.r95, ref.r95, rtol=1e-12, atol=0.0)
        for g, c in ref.contributions.items():
            assert np.allclose(run.contributions[g], c, rtol=1e-12, atol=1e-300), g
    env = {"INSPRO_CACHE_DIR": str(tmp_path / "cache")}
    argv = ["aided", str(Path(__file__).parent.parent / "examples" / "tactical-60s-aided.toml")]
    base = {k: v for k, v in os.environ.items() if not k.startswith(("JAX_", "INSPRO_", "XDG_"))}
    proc = subprocess.run([str(INSPRO), *argv], env=base | env, capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert list((tmp_path / "cache" / "programs").glob("run-*.jaxexport"))
