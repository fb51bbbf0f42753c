"""Where a study's tasks run (private): this process, a local process pool or a Dask
client, one dispatch for :mod:`inspro.sweep`'s cases and Monte Carlo chunks. Knows nothing
of navigation: a task is a module-level function and its arguments (both pickled)."""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable

__all__ = ["RETRIES", "dask_client", "execute", "in_worker"]

#: Retries of a task whose worker died (Dask re-runs it elsewhere; an exception is not
#: retried: it is the task's answer).
RETRIES = 3


def in_worker(cache_dir: str | None) -> None:
    """A worker process compiles into the caller's persistent compilation cache."""
    if cache_dir:
        import jax

        if not getattr(jax.config, "jax_compilation_cache_dir"):  # noqa: B009
            jax.config.update("jax_compilation_cache_dir", cache_dir)
            jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)


def _cache_dir() -> str | None:
    import jax

    return getattr(jax.config, "jax_compilation_cache_dir") or None  # noqa: B009


def execute(task: Callable, items: list, executor, workers: int | None, done, name: str) -> None:
    """``done(task(*item, cache_dir))`` for every item, as each completes, on ``executor``
    (``"serial"``, ``"processes"`` with ``workers``, or a Dask client; ``name`` and the
    item's index make its Dask key). ``task`` is a module-level function (it is pickled)."""
    cache = _cache_dir()
    if executor == "serial":
        for item in items:
            done(task(*item, None))
    elif executor == "processes":
        import concurrent.futures
        import multiprocessing

        context = multiprocessing.get_context("spawn")  # JAX's threads do not survive a fork
        n = workers or os.cpu_count() or 1
        with concurrent.futures.ProcessPoolExecutor(n, mp_context=context) as pool:
            futures = [pool.submit(task, *item, cache) for item in items]
            try:
                for fut in concurrent.futures.as_completed(futures):
                    done(fut.result())
            except BaseException:
                for fut in futures:
                    fut.cancel()
                raise
    elif hasattr(executor, "map") and hasattr(executor, "submit"):
        from distributed import as_completed

        run = uuid.uuid4().hex[:8]  # a key of its own each run: a finished run's are released
        futures = [
            executor.submit(
                task, *item, cache, key=f"{name}-{run}-{k}", retries=RETRIES, pure=False
            )
            for k, item in enumerate(items)
        ]
        try:
            for fut in as_completed(futures):
                done(fut.result())
        except BaseException:
            executor.cancel(futures)  # interrupted: nothing left running for this run
            raise
    else:
        raise ValueError(f"executor={executor!r}; expected 'serial', 'processes' or a dask Client")


def dask_client(workers: int | None = None, scheduler: str | None = None):
    """A ``dask.distributed.Client``: on the scheduler at ``scheduler`` (an address), or on a
    new ``LocalCluster`` of ``workers`` processes, one thread each, on the loopback interface
    only (close it with ``client.close(); client.cluster.close()``)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ValueError(
            "Dask is not installed: pip install 'inspro[dask]' (dask.distributed) to run a "
            "sweep on workers or a cluster"
        ) from None
    if scheduler is not None:
        return Client(scheduler)
    # no dashboard; the scheduler's own HTTP routes on a free loopback port (its default,
    # 8787, is taken when two sweeps run at once, and then it warns)
    cluster = LocalCluster(
        n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
        host="127.0.0.1", dashboard_address=None,
        scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
    )  # fmt: skip
    return Client(cluster)
