"""Command line: a thin layer over the Python API (every number printed comes from it).

One module per command (``drift``, ``budget`` with ``report``, ``stochastic`` for
``covariance`` and ``montecarlo``) over ``common`` (flags in engineering units, one-line
errors, output). Bad input prints one line on stderr, ``inspro <command>: error: <flag>:
<problem>``, and exits with status 2; nothing is written.
"""

from __future__ import annotations

import argparse
import sys

from . import budget, drift, stochastic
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
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``inspro`` command; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # --help, --version or a usage error (already printed)
        return int(exit_.code or 0)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return args.run(args)
    except UsageError as err:
        print(f"inspro {args.command}: error: {err}", file=sys.stderr)
        return 2
    except ValueError as err:  # the API's own boundary checks
        print(f"inspro {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
