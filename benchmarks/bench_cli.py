"""Start-up of the command line: each command run twice in fresh processes with a fresh
compilation cache (the first run fills it, the second uses it), wall-clock seconds.

    python benchmarks/bench_cli.py                    # this tree
    python benchmarks/bench_cli.py --base 813ae7e     # and against a commit, same run

Targets: second run of ``inspro drift`` <= 1.5 s, ``inspro covariance --grade tactical
--duration 10min --step 1s`` <= 2 s (issue 12); ``inspro budget`` <= 2 s and ``inspro
aided`` on the 1 h car of bench_aided_budget.py <= 2 s (issue 29).

With ``--base COMMIT`` the commit's ``inspro/`` (``git archive``) runs beside this tree's,
with the same interpreter and packages (ahead of the installed inspro on PYTHONPATH), each
with a cache of its own: the second runs alternate base / this, ``--rounds`` times (this
VM's speed drifts by tens of percent over minutes: only runs side by side compare), and
each command's outputs of the two are compared.
"""

from __future__ import annotations

import argparse
import datetime
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

INSPRO = Path(sys.executable).parent / "inspro"
ROOT = Path(__file__).resolve().parent.parent
COMMANDS = [
    (["drift"], 1.5),
    (["drift", "--model", "local-level"], None),
    (["budget"], 2.0),
    (["covariance", "--grade", "tactical", "--duration", "10min", "--step", "1s"], 2.0),
]


def run(argv, cache: str, pythonpath: str | None = None) -> tuple[float, bytes]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("JAX_")}
    env["INSPRO_CACHE_DIR"] = cache
    if pythonpath is not None:
        env["PYTHONPATH"] = pythonpath
    t0 = time.perf_counter()
    out = subprocess.run([str(INSPRO), *argv], env=env, check=True, capture_output=True).stdout
    return time.perf_counter() - t0, out


def _car_mission(folder: Path) -> list[str]:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_aided_budget import MISSION

    path = folder / "car-1h-aided.toml"
    path.write_text(MISSION)
    return ["aided", str(path)]


def _spread(xs: list[float]) -> str:
    return f"{min(xs):.2f}-{max(xs):.2f} s (median {statistics.median(xs):.2f})"


def compare(base: str, rounds: int) -> None:
    """Second runs of each command, the base commit's inspro and this tree's alternately."""
    with tempfile.TemporaryDirectory() as d:
        tree = Path(d) / "base"
        tree.mkdir()
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", base, "inspro"], check=True, capture_output=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
        commands = list(COMMANDS)
        commands.append((_car_mission(Path(d)), 2.0))
        print(f"second runs, {rounds} rounds alternately: base {base} / this tree")
        for i, (argv, target) in enumerate(commands):
            caches = [str(Path(d) / f"cache-{i}-{side}") for side in ("base", "this")]
            paths = [str(tree), None]
            outs = [run(argv, c, p)[1] for c, p in zip(caches, paths, strict=True)]  # fill
            times: list[list[float]] = [[], []]
            for _ in range(rounds):
                for side in (0, 1):
                    times[side].append(run(argv, caches[side], paths[side])[0])
            same = "same output" if outs[0] == outs[1] else "OUTPUTS DIFFER"
            goal = f"target {target:g} s" if target else ""
            name = "inspro " + " ".join(a if "/" not in a else Path(a).name for a in argv)
            print(
                f"  {name}\n    base {_spread(times[0])}\n    this {_spread(times[1])}  {goal}, {same}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", help="a commit to compare against, side by side")
    parser.add_argument("--rounds", type=int, default=6, help="alternate runs per side")
    args = parser.parse_args()
    print(f"inspro CLI start-up, {datetime.date.today().isoformat()}, {os.cpu_count()} cores")
    if args.base:
        compare(args.base, args.rounds)
        return
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import inspro"], check=True)
    print(f"import inspro: {time.perf_counter() - t0:.2f} s (a fresh process)")
    print(f"{'command':62s} {'first':>7s} {'second':>7s} {'no cache':>9s}  target (second)")
    for argv, target in COMMANDS:
        with tempfile.TemporaryDirectory() as cache:
            first, second = run(argv, cache)[0], run(argv, cache)[0]
        bare = run(argv, "")[0]
        goal = f"<= {target:g} s" if target else ""
        print(f"{'inspro ' + ' '.join(argv):62s} {first:6.2f}s {second:6.2f}s {bare:8.2f}s  {goal}")


if __name__ == "__main__":
    main()
