"""Command line: a thin layer over the Python API (every number printed comes from it).

One module per command (``drift``, ``budget`` with ``report``, ``stochastic`` for
``covariance`` and ``montecarlo``, ``aided``, ``design``, ``tune``, ``allan``, ``sweep``) over ``common`` (flags in engineering units, one-line
errors, output). Bad input prints one line on stderr, ``inspro <command>: error: <flag>:
<problem>``, and exits with status 2; nothing is written.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import NoReturn

from . import aided, allan, budget, design, drift, stochastic, sweep, tune
from .common import Parser, UsageError, version

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The ``inspro`` argument parser with every command."""
    parser = Parser(
        prog="inspro",
        description="Differentiable INS error budgets and sensor-specification studies.",
    )
    parser.add_argument("--version", action="version", version=version())
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    drift.add_parser(sub)
    budget.add_budget_parser(sub)
    stochastic.add_covariance_parser(sub)
    budget.add_report_parser(sub)
    stochastic.add_montecarlo_parser(sub)
    aided.add_parser(sub)
    design.add_parser(sub)
    tune.add_parser(sub)
    allan.add_parser(sub)
    sweep.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``inspro`` command; returns the exit status.

    Ctrl-C at any point of a command prints one line and exits with status 130; files being
    written are removed (they are written whole or not at all). Run as the program
    (``argv`` None) the signal ends the process at once, from the handler: raising
    KeyboardInterrupt would land in whatever Python code runs at that instant (a garbage-
    collection callback of JAX ignores it and the run goes on), and tearing the interpreter
    down under JAX's and the solvers' native threads is what made one in three interrupted
    runs end in a segmentation fault. Called from Python, it returns 130 instead.

    Run as the program it also ends the process as soon as the command is done, its output
    flushed (:func:`_end`): what is left is the interpreter's teardown, which does nothing
    a finished command needs and took 0.2-0.7 s of a 1-3 s run (JAX's backends and every
    module loaded, freed one by one)."""
    if argv is None:
        _stop_on_interrupt("inspro")
        _use_compilation_cache()
        _end(_main(None))
    return _main(argv)


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    command = "?"
    try:
        try:
            args = parser.parse_args(_joined_dash_values(sys.argv[1:] if argv is None else argv))
        except SystemExit as exit_:  # --help, --version or a usage error (already printed)
            return int(exit_.code or 0)
        if args.command is None:
            parser.print_help()
            return 2
        command = args.command
        if argv is None:
            _stop_on_interrupt(f"inspro {command}")
        try:
            return args.run(args)
        except UsageError as err:
            print(f"inspro {command}: error: {err}", file=sys.stderr)
            return 2
        except ValueError as err:  # the API's own boundary checks
            print(f"inspro {command}: error: {err}", file=sys.stderr)
            return 2
    except KeyboardInterrupt:
        print(f"inspro {command}: interrupted", file=sys.stderr)
        return 130


#: Options whose value may begin with '-' (a column list that skips its first column).
_DASH_VALUES = ("--columns",)


def _joined_dash_values(argv: list[str]) -> list[str]:
    """``--columns -,gx`` as ``--columns=-,gx``: argparse takes a value that begins with '-'
    for an option and reports 'expected one argument'."""
    out: list[str] = []
    for a in argv:
        if out and out[-1] in _DASH_VALUES and a.startswith("-") and (a == "-" or "," in a):
            out[-1] = f"{out[-1]}={a}"
        else:
            out.append(a)
    return out


def _use_compilation_cache() -> None:
    """The command's persistent JAX compilation cache, so a repeat run skips compiling (and
    its largest traced programs, :mod:`inspro._programs`, so it skips tracing them):
    ``$INSPRO_CACHE_DIR``, else ``$XDG_CACHE_HOME/inspro/jax`` (``~/.cache/inspro/jax``);
    ``INSPRO_CACHE_DIR=""`` turns it off. A cache already configured (e.g. by
    ``JAX_COMPILATION_CACHE_DIR``) is left as it is, and so is JAX's configuration whenever
    :func:`main` is called from Python."""
    import jax

    if getattr(jax.config, "jax_compilation_cache_dir"):  # noqa: B009  (untyped flag)
        return
    where = os.environ.get("INSPRO_CACHE_DIR")
    if where == "":
        return
    if where is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        where = os.path.join(base, "inspro", "jax")
    try:
        os.makedirs(where, exist_ok=True)
    except OSError:  # an unwritable home: run without the cache
        return
    jax.config.update("jax_compilation_cache_dir", where)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    from .. import _programs

    _programs.keep_in(os.path.join(where, "programs"))  # traced programs too (jax.export)


def _end(status: int) -> NoReturn:
    """End the process with ``status`` now, skipping the interpreter's teardown: the output
    streams flushed and JAX's pending effects waited for first; every file the command
    writes is complete before it returns (written whole, then renamed). A reader that went
    away (``inspro ... | head``) is no failure; output that could not be written (a full
    disk) is one line on stderr and status 1."""
    jax = sys.modules.get("jax")
    if jax is not None:
        jax.effects_barrier()
    try:
        sys.stdout.flush()
    except BrokenPipeError:  # the reader took what it wanted
        pass
    except (OSError, ValueError) as err:
        os.write(2, f"inspro: error: the output could not be written: {err}\n".encode())
        status = status or 1
    try:
        sys.stderr.flush()
    except (OSError, ValueError):
        pass
    os._exit(status)


def _stop_on_interrupt(name: str) -> None:
    """SIGINT ends the program: one line, the partial files removed, status 130."""
    import signal

    from .._io import remove_partial_files

    def stop(_signum, _frame):
        remove_partial_files()
        os.write(2, f"{name}: interrupted\n".encode())
        os._exit(130)

    signal.signal(signal.SIGINT, stop)


if __name__ == "__main__":
    sys.exit(main())
