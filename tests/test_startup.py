"""The command keeps its own persistent compilation cache (repeat runs skip compiling), in
$INSPRO_CACHE_DIR or the user's cache directory; INSPRO_CACHE_DIR="" turns it off; the
answers do not depend on it. (Start-up times are benchmarks/bench_cli.py's, not a test's.)"""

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
