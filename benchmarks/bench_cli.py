"""Start-up of the command line: each command run twice in fresh processes with a fresh
compilation cache (the first run fills it, the second uses it), wall-clock seconds.

    python benchmarks/bench_cli.py

Targets (issue 12): second run of ``inspro drift`` <= 1.5 s, ``inspro budget`` <= 2.5 s,
``inspro covariance --grade tactical --duration 10min --step 1s`` <= 2 s.
"""

from __future__ import annotations

import datetime
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

INSPRO = Path(sys.executable).parent / "inspro"
COMMANDS = [
    (["drift"], 1.5),
    (["drift", "--model", "local-level"], None),
    (["budget"], 2.5),
    (["covariance", "--grade", "tactical", "--duration", "10min", "--step", "1s"], 2.0),
]


def run(argv, cache: str) -> float:
    env = {k: v for k, v in os.environ.items() if not k.startswith("JAX_")}
    env["INSPRO_CACHE_DIR"] = cache
    t0 = time.perf_counter()
    subprocess.run([str(INSPRO), *argv], env=env, check=True, capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    print(f"inspro CLI start-up, {datetime.date.today().isoformat()}, {os.cpu_count()} cores")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import inspro"], check=True)
    print(f"import inspro: {time.perf_counter() - t0:.2f} s (a fresh process)")
    print(f"{'command':62s} {'first':>7s} {'second':>7s} {'no cache':>9s}  target (second)")
    for argv, target in COMMANDS:
        with tempfile.TemporaryDirectory() as cache:
            first, second = run(argv, cache), run(argv, cache)
        bare = run(argv, "")
        goal = f"<= {target:g} s" if target else ""
        print(f"{'inspro ' + ' '.join(argv):62s} {first:6.2f}s {second:6.2f}s {bare:8.2f}s  {goal}")


if __name__ == "__main__":
    main()
