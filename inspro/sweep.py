"""Trade studies: one mission or study file, some of its fields swept, each case one analysis,
the answers one table; run in this process, on a local process pool or on a Dask cluster.

A sweep file is an aided mission file (docs/guides/aided.md) or a budget study file
(docs/guides/budgets.md) with a ``[sweep]`` table. Each key of it but ``analysis`` is a
dotted path into the file (an entry of a table array by its index: ``aid.0.sigma``) and the
list of values to put there, written as in the file (units included); the cases are the
product of the lists, the first key varying slowest. A table-array entry swept over
``"on"`` / ``"off"`` is kept or dropped (an aid on or off); ``file``, a list of mission (or
study) files relative to this one, sweeps whole missions: a case reads the file named and
puts the other values in it (the sweep file's own tables are then only its defaults):

```toml
[sweep]
analysis = "covariance"          # missions: "covariance" (default) or "budget"
"imu.gyro.bias" = ["0.1 deg/h", "1 deg/h", "10 deg/h"]
"aid.0.outages" = [[["9 min", "10 min"]], [["8 min", "10 min"]]]
"aid.1" = ["on", "off"]
```

Each case is the file with its values put in, read by the same loader as the file itself
(so a bad value is the loader's message, in that case's row) and analysed: an aided
mission's linear covariance (``covariance``: every requirement's worst value, the R95 at
the end of the worst outage and the source that dominates there) or its budget
(``budget``: :func:`inspro.budget.allocate_aided`), a study's budget
(:func:`inspro.budget.run_study`). A case that fails (bad input, infeasible, a solver that
did not converge) is reported in its row; it does not stop the study.

Executors (:func:`run_sweep`): ``"serial"`` (this process, the default), ``"processes"``
(a local pool of ``workers`` processes) or a ``dask.distributed.Client`` (``pip install
'inspro[dask]'``; a ``LocalCluster``, SSH, Slurm / PBS through dask-jobqueue, Kubernetes).
A case is a pure function of the plan and its index, so the table is the same whichever
runs it, and its rows come in case order. With ``out`` every case is written there as it
completes (one JSON file a case, whole or not at all) and ``resume`` re-runs only the
cases not written yet.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from . import sources as registry
from ._executors import dask_client, execute, in_worker
from ._files import read_toml
from ._io import write_text_atomic
from ._table import Table, column

__all__ = [
    "SweepPlan", "SweepTable", "dask_client", "dominant", "execute", "load_sweep", "monte_carlo",
    "run_case", "run_sweep", "sweep_plan",
]  # fmt: skip

ANALYSES = {"mission": ("covariance", "budget"), "study": ("budget",)}


@dataclasses.dataclass(frozen=True)
class SweepPlan:
    """A sweep: the file's tables without ``[sweep]`` (``raw``), the swept paths and their
    values (``axes``: ``((path, (value, ...)), ...)``), what each case runs (``analysis``),
    whether the file is an aided ``"mission"`` or a budget ``"study"``, where it came from
    (``where``, messages) and the folder its relative paths are relative to (``base``)."""

    kind: str
    analysis: str
    raw: dict
    axes: tuple
    where: str
    base: str
    #: the ``file`` axis' files: ``((value as written, their tables, their folder), ...)``
    files: tuple = ()

    def __len__(self) -> int:
        return math.prod(len(values) for _path, values in self.axes)

    def case(self, index: int) -> dict:
        """``{path: value}`` of case ``index`` (0-based; the first axis varies slowest)."""
        if not 0 <= index < len(self):
            raise ValueError(f"case {index} is not a case of this sweep (0 to {len(self) - 1})")
        out, rest = {}, index
        for path, values in reversed(self.axes):  # mixed radix, the last axis fastest
            rest, k = divmod(rest, len(values))
            out[path] = values[k]
        return {p: out[p] for p, _vals in self.axes}

    def name_of(self, path: str) -> str:
        """``path`` with the type of the aid it is in: ``aid.1 (odometer)``."""
        parts = path.split(".")
        entries = self.raw.get(parts[0])
        if isinstance(entries, list) and len(parts) > 1 and parts[1].isdigit():
            entry = entries[int(parts[1])] if int(parts[1]) < len(entries) else None
            kind = entry.get("type", entry.get("kind")) if isinstance(entry, dict) else None
            if kind:
                return f"{'.'.join(parts[:2])} ({kind}){'.' if parts[2:] else ''}" + ".".join(
                    parts[2:]
                )
        return path

    @property
    def digest(self) -> str:
        """A digest of everything a case depends on (resumed results must match it)."""
        text = json.dumps(
            [self.kind, self.analysis, self.raw, self.axes, self.files], sort_keys=True
        )
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def sweep_plan(path, axes: dict, *, analysis: str | None = None) -> SweepPlan:
    """A :class:`SweepPlan` of a mission or study file ``path`` (any ``[sweep]`` in it is
    replaced) over ``axes`` ``{dotted path: [values as written in the file]}``."""
    raw = read_toml(path, "sweep")
    raw.pop("sweep", None)
    return _plan(raw, dict(axes), analysis, str(path), str(Path(path).parent))


def load_sweep(path) -> SweepPlan:
    """Read a sweep file: a mission or study file with a ``[sweep]`` table (module docstring)."""
    raw = read_toml(path, "sweep")
    table = raw.pop("sweep", None)
    if not isinstance(table, dict) or not table:
        raise ValueError(
            f"{path}: no [sweep] table; add one with the fields to sweep, e.g. "
            '"imu.gyro.bias" = ["0.1 deg/h", "1 deg/h"]'
        )
    table = dict(table)
    analysis = table.pop("analysis", None)
    return _plan(raw, table, analysis, str(path), str(Path(path).parent))


def _kind(raw: dict) -> str:
    return "mission" if "aid" in raw or "trajectory" in raw else "study"


def _plan(raw: dict, axes: dict, analysis, where: str, base: str) -> SweepPlan:
    kind = _kind(raw)
    files = []
    if "file" in axes:  # whole files swept: each read now, relative to this one
        names = axes["file"]
        if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
            raise ValueError(f"{where}: sweep.file = {names!r} must be a list of file names")
        for name in names:
            path = Path(base) / name
            other = read_toml(path, "sweep.file")
            other.pop("sweep", None)
            if _kind(other) != kind:
                raise ValueError(
                    f"{where}: sweep.file {name!r} is a {_kind(other)} file; this one is a "
                    f"{kind} file (a sweep's files are of one kind)"
                )
            files.append((name, other, str(path.parent)))
    choices = ANALYSES[kind]
    analysis = choices[0] if analysis is None else analysis
    if analysis not in choices:
        raise ValueError(
            f"{where}: sweep.analysis = {analysis!r}; a {kind} file's are {', '.join(choices)}"
        )
    if not axes:
        raise ValueError(f"{where}: [sweep] names no field to sweep")
    out = []
    for path, values in axes.items():
        if not isinstance(values, list) or not values:
            raise ValueError(
                f"{where}: sweep.{path!s} = {values!r} must be a list of one or more values"
            )
        if path != "file":  # the path exists in every file swept (checked early)
            for tables in [raw] if not files else [f[1] for f in files]:
                _put(copy.deepcopy(tables), path, values[0], where)
        out.append((str(path), tuple(_frozen(v) for v in values)))
    return SweepPlan(kind, analysis, raw, tuple(out), where, base, tuple(files))


def _frozen(v):
    return tuple(_frozen(x) for x in v) if isinstance(v, list) else v


def _thawed(v):
    return [_thawed(x) for x in v] if isinstance(v, tuple) else v


_DROP = object()


def _put(raw: dict, path: str, value, where: str) -> None:
    """Set ``path`` of ``raw`` to ``value`` ("off" on a table-array entry marks it dropped)."""
    parts = path.split(".")
    node = raw
    for k, part in enumerate(parts):
        last = k == len(parts) - 1
        here = ".".join(parts[: k + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ValueError(
                    f"{where}: sweep path {path!r}: {here!r} needs an index 0 to {len(node) - 1}"
                )
            if last:
                if value not in ("on", "off"):
                    raise ValueError(
                        f"{where}: sweep path {path!r} is a whole [[{'.'.join(parts[:k])}]] "
                        f"entry: its values are 'on' or 'off', got {value!r}"
                    )
                if value == "off":
                    node[int(part)] = _DROP
                return
            node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = _thawed(value)
                return
            if part not in node:
                if k == 0:
                    raise ValueError(f"{where}: sweep path {path!r}: the file has no [{part}]")
                node[part] = {}
            node = node[part]
        else:
            raise ValueError(f"{where}: sweep path {path!r}: {here!r} is a value, not a table")


def _case_tables(plan: SweepPlan, index: int) -> tuple[dict, Path]:
    """(the case's tables, the folder their relative paths are relative to)."""
    case = plan.case(index)
    raw, base = plan.raw, plan.base
    if "file" in case:
        _name, raw, base = next(f for f in plan.files if f[0] == case["file"])
    raw = copy.deepcopy(raw)
    for path, value in case.items():
        if path != "file":
            _put(raw, path, value, plan.where)
    for key, val in list(raw.items()):
        if isinstance(val, list) and any(v is _DROP for v in val):
            raw[key] = [v for v in val if v is not _DROP]
    return raw, Path(base)


# --- one case ---------------------------------------------------------------------------


def run_case(plan: SweepPlan, index: int) -> dict:
    """Case ``index`` of ``plan``: ``{"case": index, "status": "ok" | "failed" |
    "infeasible" | "not converged", "note": ..., each swept path: its value as written,
    then the analysis' columns}``. A ``ValueError`` of the case's input is its row's note."""
    row: dict = {"case": index}
    row |= {p: _text(v) for p, v in plan.case(index).items()}
    where = f"{plan.where} case {index}"
    try:
        raw, base = _case_tables(plan, index)
        if plan.kind == "study":
            return row | _study_budget(raw, where, base)
        from .aided.mission import mission_from_table

        mission = mission_from_table(raw, where, base)
        if plan.analysis == "budget":
            return row | _mission_budget(mission)
        return row | _mission_covariance(mission)
    except ValueError as err:
        return row | {"status": "failed", "note": str(err)}


def _text(v) -> str:
    """A swept value as written in TOML's inline notation (JSON's, for lists and tables)."""
    return json.dumps(_thawed(v)) if isinstance(v, (tuple, dict)) else str(v)


def dominant(shares: dict, order: Iterable[str]) -> tuple[str, float]:
    """(name, share) of the largest share; shares within 1e-9 of it are a tie, which goes
    to the first in ``order`` (the registry's), so no last bit of round-off picks it."""
    top = max(shares.values())
    rank = {name: k for k, name in enumerate(order)}
    tied = [n for n, v in shares.items() if v >= top - 1e-9 * max(abs(top), 1e-300)]
    name = min(tied, key=lambda n: (rank.get(n, len(rank)), n))
    return name, float(shares[name])


def _order() -> list[str]:
    """Every source's names in the registry's order (the ties' rule)."""
    imu = registry.IMU + registry.PARAMETERS
    return [s.label for s in imu] + [s.key for s in imu] + [c.key for c in registry.CHANNEL]


def _mission_covariance(mission) -> dict:
    from .aided.mission import check_requirements

    run = mission.run()
    out: dict = {}
    checks = check_requirements(mission, run)
    for k, c in enumerate(checks):
        out[f"requirement {k} worst [m]"] = c.worst if c.applies else math.nan
        out[f"requirement {k} met"] = bool(c.met)
    if run.outages:
        worst = max(run.outages, key=lambda o: o.r95)
        out["worst outage end [s]"] = float(worst.end)
        out["R95 at its end [m]"] = float(worst.r95)
        at = run.index(worst.end)
    else:
        at = len(run.t) - 1
        out["R95 at the end [m]"] = float(run.r95[at])
    variances = {g: float(v[at]) for g, v in run.horizontal_variance.items()}
    total = sum(variances.values())
    name, share = dominant({g: v / total for g, v in variances.items()}, _order())
    met = all(c.met for c in checks)
    return (
        {"status": "ok", "note": "" if met else "a requirement is not met"}
        | out
        | {
            "dominant source": name,
            "dominant share": share,
        }
    )


def _mission_budget(mission) -> dict:
    from .budget import allocate_aided

    result = allocate_aided(mission)
    alloc = result.allocation
    if not result.converged:
        return {"status": "not converged", "note": f"{result.iterations} filter re-designs"}
    if not result.feasible:
        return {"status": "infeasible", "note": str(alloc.diagnosis or "the re-check failed")}
    return _allocated(alloc, list(mission.sources))


def _study_budget(raw: dict, where: str, base: Path) -> dict:
    from .budget import run_study
    from .budget.study import study_from_table

    study = study_from_table(raw, where, base)
    result = run_study(study, pareto_points=None)
    alloc = result.allocation
    if not alloc.feasible:
        return {"status": "infeasible", "note": str(alloc.diagnosis)}
    return _allocated(alloc, [s for s in study.sources if s in alloc.specs], margin=True)


def _allocated(alloc, sources: list, margin: bool = False) -> dict:
    """A feasible allocation's columns: cost (and margin), each source's spec as shown, the
    source with the largest share at the tightest constraint."""
    out: dict = {"status": "ok", "note": "", "cost": float(alloc.cost)}
    if margin:
        out["margin [m]"] = float(alloc.margin)
    out |= {f"{s} spec": alloc.specs_display[s] for s in sources}
    name, share = dominant(alloc.shares(), _order())
    return out | {"dominant source": name, "dominant share": share}


# --- the executors ----------------------------------------------------------------------


def _case_task(plan: SweepPlan, index: int, cache_dir: str | None) -> dict:
    """One case in a worker process: the caller's compilation cache, then :func:`run_case`."""
    in_worker(cache_dir)
    return run_case(plan, index)


# --- a Monte Carlo by chunks -----------------------------------------------------------


def _chunk_task(key_data, args: tuple, kwargs: dict, indices: list, cache_dir) -> object:
    in_worker(cache_dir)
    import jax.numpy as jnp

    from .montecarlo import monte_carlo as run

    return run(jnp.asarray(key_data), *args, **kwargs, chunks=indices)


def monte_carlo(
    key, imu, t=None, latitude=None, *, n_samples: int, chunk: int = 16384,
    executor="serial", workers: int | None = None, tasks: int | None = None,
    progress=None, **kwargs,
):  # fmt: skip
    """:func:`inspro.montecarlo.monte_carlo` split into tasks of whole chunks and run on
    ``executor`` (as :func:`run_sweep`'s): chunk i draws from ``fold_in(key, i)`` whoever
    runs it and the chunks' sums are added in chunk order (:func:`inspro.montecarlo.
    merge_chunks`), so the result is ``monte_carlo(key, ..., chunk=chunk)``'s to the bit.

    Args:
        key: a raw ``jax.random.PRNGKey`` (or typed key); imu, t, latitude, n_samples and
            ``kwargs``: as :func:`inspro.montecarlo.monte_carlo` (a stationary vehicle).
        chunk: samples a chunk (the unit of the split; it sets which samples are drawn).
        tasks: how many tasks (default: 4 a worker, at most one a chunk).
        progress: an :class:`inspro.progress.ProgressMeter` (one step per task).
    """
    import jax

    from .montecarlo import merge_chunks
    from .progress import as_meter

    if not (isinstance(chunk, int) and chunk >= 1):
        raise ValueError(f"chunk={chunk!r} must be a positive integer")
    if not (isinstance(n_samples, int) and n_samples >= 2):
        raise ValueError(f"n_samples={n_samples!r} must be an integer >= 2")
    if "chunks" in kwargs:
        raise ValueError("chunks: the split is this function's (give tasks= instead)")
    typed = jax.dtypes.issubdtype(getattr(key, "dtype", None), jax.dtypes.prng_key)
    key_data = np.asarray(jax.random.key_data(key) if typed else key)
    n_chunks = -(-n_samples // chunk)
    parallel = 1 if executor == "serial" else (workers or os.cpu_count() or 1)
    n_tasks = min(n_chunks, tasks or 4 * parallel)
    if n_tasks < 1:
        raise ValueError(f"tasks={tasks!r} must be a positive integer")
    per = -(-n_chunks // n_tasks)
    groups = [list(range(a, min(a + per, n_chunks))) for a in range(0, n_chunks, per)]
    items = [(key_data, (imu, t, latitude), dict(kwargs, n_samples=n_samples, chunk=chunk), g)
             for g in groups]  # fmt: skip
    parts: list = []
    meter = as_meter(progress)
    meter.start(len(items), "monte carlo tasks")

    def done(part) -> None:
        parts.append(part)
        meter.update()

    try:
        name = f"inspro-mc-{hashlib.sha256(key_data.tobytes()).hexdigest()[:12]}-{n_samples}"
        execute(_chunk_task, items, executor, workers, done, name)
    finally:
        meter.close()
    return merge_chunks(parts)


# --- the study --------------------------------------------------------------------------


class SweepTable(Table):
    """One row per case, in case order: ``case``, each swept path (its value as written),
    ``status`` (``ok``, ``failed``, ``infeasible``, ``not converged``), ``note`` (why, where
    a case did not give an answer), then the analysis' columns, named with their units
    (NaN or '-' where a case has none). ``diagnoses``: the notes."""

    def failures(self) -> list[tuple[int, str]]:
        """``[(case, note), ...]`` of the cases that gave no answer."""
        status = self.columns["status"]
        return [
            (int(self.columns["case"][i]), self.diagnoses[i])
            for i in range(len(self))
            if status[i] != "ok"
        ]


def run_sweep(
    plan: SweepPlan,
    *,
    executor="serial",
    workers: int | None = None,
    out=None,
    resume: bool = False,
    progress=None,
) -> SweepTable:
    """Run every case of ``plan`` and return the table.

    Args:
        plan: from :func:`load_sweep` or :func:`sweep_plan`.
        executor: ``"serial"`` (this process), ``"processes"`` (a local pool of
            ``workers`` processes, default the core count) or a ``dask.distributed.Client``
            (:func:`dask_client`).
        out: a folder: each case is written there as it completes (``case-N.json``, whole or
            not at all), with ``plan.json`` (the plan's digest).
        resume: take the cases already in ``out`` (of the same plan) and run the rest.
        progress: an :class:`inspro.progress.ProgressMeter` (one step per case).
    """
    from .progress import as_meter

    n = len(plan)
    rows: dict[int, dict] = {}
    folder = Path(out) if out is not None else None
    if resume and folder is None:
        raise ValueError("resume=True needs out= (the folder of the cases already run)")
    if folder is not None:
        rows = _prepare_folder(folder, plan, resume)
    todo = [i for i in range(n) if i not in rows]
    meter = as_meter(progress)
    meter.start(n, "sweep")
    meter.update(len(rows))

    def done(row: dict) -> None:
        rows[row["case"]] = row
        if folder is not None:
            write_text_atomic(folder / f"case-{row['case']}.json", json.dumps(row) + "\n")
        meter.update()

    try:
        items = [(plan, i) for i in todo]
        execute(_case_task, items, executor, workers, done, f"inspro-case-{plan.digest}")
    finally:
        meter.close()
    return _table([rows[i] for i in range(n)])


def _prepare_folder(folder: Path, plan: SweepPlan, resume: bool) -> dict[int, dict]:
    stamp = folder / "plan.json"
    mine = {"digest": plan.digest, "cases": len(plan), "file": plan.where}
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"out={str(folder)!r} is a file, not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    if stamp.exists():
        theirs = json.loads(stamp.read_text())
        if not resume:
            raise ValueError(
                f"out={str(folder)!r} holds a sweep already: resume it, or give a new folder"
            )
        if theirs.get("digest") != plan.digest:
            raise ValueError(
                f"out={str(folder)!r} holds another sweep (plan {theirs.get('digest')}, this "
                f"one {plan.digest}): its cases cannot be resumed here"
            )
    write_text_atomic(stamp, json.dumps(mine) + "\n")
    rows = {}
    for path in sorted(folder.glob("case-*.json")) if resume else ():
        row = json.loads(path.read_text())
        if 0 <= row.get("case", -1) < len(plan):
            rows[int(row["case"])] = row
    return rows


def _table(rows: list[dict]) -> SweepTable:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    numeric = {k for k in keys if any(isinstance(r.get(k), float) for r in rows)}
    columns = {"case": np.array([r["case"] for r in rows], dtype=int)}
    for k in keys[1:]:
        values = [r.get(k) for r in rows]
        if k in numeric:
            values = [math.nan if v is None else v for v in values]
        columns[k] = column(values)
    return SweepTable(columns, tuple(str(r.get("note", "")) for r in rows))
