"""Execute a study: a list of run specs through one task function, serially or on dask.distributed.

`run_study(task, specs, scheduler=...)`: scheduler None starts an embedded LocalCluster (worker
processes with one thread each, `workers` of them, default one per core) and closes it at the end;
"tcp://HOST:PORT" uses an existing `dask scheduler` (its workers must have this package installed);
"serial" runs every spec in this process, one after another (the reference). Every run is a task
keyed by its index in `specs`; the records are collected by that key, so a task the scheduler
re-runs after a worker died is counted once. A task that raises becomes a failed record with the
error as its reason; the study goes on. Records come back in index order; each carries `index`,
`status` and `reason` next to the task's outputs. Ctrl-C cancels what is left and raises
`StudyInterrupted` with the records finished so far. `on_done(record)` is called as each run
finishes (in completion order), e.g. to advance a progress bar.
"""
from __future__ import annotations

import logging
import os
import signal
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field

__all__ = ["StudyResult", "StudyInterrupted", "run_study", "execute"]


@dataclass
class StudyResult:
    """records: one per finished run, in index order; timings: per-run {wall_s, worker} (same order);
    n_runs: runs submitted; wall_s: the study's wall time (s), cluster start-up included;
    workers: worker count at the start; where: "serial", "local" or the scheduler address."""

    records: list[dict]
    timings: list[dict]
    n_runs: int
    wall_s: float
    workers: int
    where: str
    interrupted: bool = False
    duplicates: int = 0
    info: dict = field(default_factory=dict)

    @property
    def failed(self) -> list[dict]:
        return [r for r in self.records if r["status"] != "ok"]


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during a study: `result` holds the runs finished before it (interrupted=True)."""

    def __init__(self, result: StudyResult):
        super().__init__(f"study interrupted after {len(result.records)} of {result.n_runs} runs")
        self.result = result


def execute(task: Callable[[dict], dict], index: int, spec: dict) -> tuple[dict, dict]:
    """Run one spec: (record with index/status/reason, timing {wall_s, worker}); an exception fails the run."""
    start = time.perf_counter()
    try:
        out = task(spec)
    except Exception as exc:  # any error of one run is that run's failure, not the study's
        out = {"status": "failed", "reason": f"{type(exc).__name__}: {exc}"}
    wall = time.perf_counter() - start
    record = {"index": index, "status": out.pop("status", "ok"), "reason": out.pop("reason", ""), **out}
    return record, {"wall_s": wall, "worker": _worker_name()}


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"pid {os.getpid()}"


@contextmanager
def _client(scheduler: str | None, workers: int):
    from distributed import Client, LocalCluster

    if scheduler is None:
        with _sigint_ignored():  # the worker processes inherit it: Ctrl-C reaches this process alone
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR,  # no dashboard, and the
                                   scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})  # HTTP routes on a free port
        with cluster, Client(cluster) as client:
            yield client
        return
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise OSError(f"cannot connect to the dask scheduler at {scheduler} ({exc})") from None
    with client:
        yield client


@contextmanager
def _sigint_ignored():
    """SIGINT ignored while the LocalCluster spawns its workers (a no-op outside the main thread)."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def run_study(task: Callable[[dict], dict], specs: list[dict], scheduler: str | None = None, workers: int = 0,
              on_done: Callable[[dict], None] | None = None, label: str = "study") -> StudyResult:
    """Run `task` on every spec (see the module docstring); label: the prefix of the task keys."""
    start = time.perf_counter()
    on_done = on_done or (lambda record: None)
    if scheduler == "serial":
        return _run_serial(task, specs, on_done, start)
    with _client(scheduler, workers) as client:
        return _run_dask(client, task, specs, on_done, label, start, scheduler or "local")


def _finish(done: dict, n: int, start: float, workers: int, where: str, interrupted=False, duplicates=0, info=None):
    order = sorted(done)
    result = StudyResult([done[i][0] for i in order], [done[i][1] for i in order], n, time.perf_counter() - start,
                         workers, where, interrupted, duplicates, info or {})
    if interrupted:
        raise StudyInterrupted(result)
    return result


def _run_serial(task, specs, on_done, start) -> StudyResult:
    done = {}
    try:
        for i, spec in enumerate(specs):
            done[i] = execute(task, i, spec)
            on_done(done[i][0])
    except KeyboardInterrupt:
        return _finish(done, len(specs), start, 1, "serial", interrupted=True)
    return _finish(done, len(specs), start, 1, "serial")


def _has_plugin(name: str, dask_scheduler=None) -> bool:
    return name in dask_scheduler.worker_plugins


def _run_dask(client, task, specs, on_done, label, start, where) -> StudyResult:
    from dask.base import tokenize
    from distributed import as_completed

    from wing_sim.studies.warmup import WarmNumba

    if not client.run_on_scheduler(_has_plugin, WarmNumba.name):  # once per cluster, not per study
        client.register_plugin(WarmNumba())
    n_workers = len(client.scheduler_info().get("workers", {}))
    prefix = f"wing-sim-{label}-{tokenize(getattr(task, '__qualname__', repr(task)), specs)[:10]}"
    keys = [f"{prefix}-{i}" for i in range(len(specs))]
    index_of = dict(zip(keys, range(len(specs))))
    done, duplicates, futures = {}, 0, []
    try:
        futures = client.map(execute, [task] * len(specs), range(len(specs)), specs, key=keys)
        for future, value in as_completed(futures, with_results=True, raise_errors=False):  # results fetched in bulk
            i = index_of[future.key]
            if i in done:
                duplicates += 1
                continue
            if future.status == "error":  # the task could not finish (e.g. its workers kept dying)
                value = ({"index": i, "status": "failed", "reason": f"{type(value).__name__}: {value}"}, {})
            done[i] = value
            future.release()
            on_done(done[i][0])
    except KeyboardInterrupt:
        client.cancel([f for f in futures if not f.done()])
        return _finish(done, len(specs), start, n_workers, where, interrupted=True)
    return _finish(done, len(specs), start, n_workers, where, duplicates=duplicates)
