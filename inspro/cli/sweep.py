"""``inspro sweep STUDY.toml``: a mission or study file's ``[sweep]``, case by case, one table."""

from __future__ import annotations

import json
import math
from pathlib import Path

from .common import UsageError, csv_path, emit, plot_path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="a trade study: a mission or study file's [sweep] fields, every combination "
        "analysed, one table (serial, local processes or a Dask cluster)",
        description=(
            "Run every case of a sweep file: an aided mission or a budget study file with a "
            "[sweep] table of dotted paths into the file and the values to put there (schema "
            "in docs/guides/sweeps.md). Each case is one aided covariance analysis or budget; "
            "a case that fails is reported in its row. Exit status 1 when a case gave no "
            "answer or a requirement is not met."
        ),
    )
    p.add_argument("sweep", help="sweep TOML file (see examples/*-sweep.toml)")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument("--csv", default=None, metavar="FILE", help="write the table as CSV")
    p.add_argument(
        "--plot",
        default=None,
        metavar="FILE",
        help="write the result over the first two swept fields (a heat map, one panel per "
        "value of a third) with each case's dominant source",
    )
    p.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="write each case there as it completes (one JSON file a case)",
    )
    p.add_argument(
        "--resume", action="store_true", help="take the cases already in --out, run the rest"
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--processes", type=int, default=None, metavar="N", help="run on N local processes"
    )
    where.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="run on a Dask LocalCluster of N worker processes (pip install 'inspro[dask]')",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on the Dask cluster whose scheduler is at ADDRESS (tcp://host:8786)",
    )
    p.set_defaults(run=_run_sweep)


def _run_sweep(args) -> int:
    from .. import sweep
    from .._io import write_csv
    from ..progress import TqdmProgress

    plot, csv = plot_path(args), csv_path(args)
    for flag in ("--processes", "--workers"):
        n = getattr(args, flag[2:])
        if n is not None and n < 1:
            raise UsageError(f"{flag}: {n} must be 1 or more")
    if args.resume and args.out is None:
        raise UsageError("--resume needs --out DIR (the folder of the cases already run)")
    if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():
        raise UsageError(f"--out: {args.out!r} is a file, not a folder")
    plan = sweep.load_sweep(args.sweep)
    client = None
    executor: object = "serial"
    if args.processes is not None:
        executor = "processes"
    elif args.workers is not None or args.scheduler is not None:
        client = sweep.dask_client(args.workers, args.scheduler)
        executor = client
    try:
        table = sweep.run_sweep(
            plan, executor=executor, workers=args.processes, out=args.out, resume=args.resume,
            progress=TqdmProgress(),
        )  # fmt: skip
    finally:
        if client is not None:
            cluster = client.cluster if args.workers is not None else None
            client.close()
            if cluster is not None:
                cluster.close()
    if csv is not None:
        write_csv(csv, table.columns)
    if plot is not None:
        from .._io import save_figure
        from ..plots import sweep_map

        save_figure(sweep_map(table, plan), plot)
    emit(args, plot, lambda: _json(plan, table), lambda: _text(plan, table), csv)
    ok = all(s == "ok" for s in table.columns["status"]) and not any(table.diagnoses)
    return 0 if ok else 1


def _text(plan, table) -> str:
    shown = {k: v for k, v in table.columns.items() if k != "note"}
    from .._table import Table

    lines = [
        f"inspro sweep: {plan.where}: {len(plan)} cases of {plan.kind} {plan.analysis} over "
        + ", ".join(f"{p} ({len(v)})" for p, v in plan.axes),
        "",
        Table(shown, table.diagnoses).text(),
    ]
    notes = [(int(c), n) for c, n in zip(table.columns["case"], table.diagnoses, strict=True) if n]
    if notes:
        lines += ["", "notes:"] + [f"  case {c}: {n}" for c, n in notes]
    return "\n".join(lines)


def _json(plan, table) -> dict:
    rows = []
    for i in range(len(table)):
        row = {}
        for k, v in table.columns.items():
            x = v[i].item() if hasattr(v[i], "item") else v[i]
            row[k] = None if isinstance(x, float) and not math.isfinite(x) else x
        rows.append(row)
    return {
        "file": plan.where, "kind": plan.kind, "analysis": plan.analysis,
        "axes": {p: json.loads(json.dumps(list(v), default=list)) for p, v in plan.axes},
        "cases": rows,
    }  # fmt: skip
