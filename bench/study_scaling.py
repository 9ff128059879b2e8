"""Scaling of the study runner (wing_sim.studies, dask.distributed) on this machine, in one run.

The workload: the 24-run airspeed sweep of bench/performance.py (hale, 5+5 modes, Wagner, nonlinear,
60 s of simulated time per run, 30..41.5 m/s). Measured in the same run, each after the numba cache
is warm:
- baseline, the sweep's execution before the runner: in-process serial for one process and a fork
  `multiprocessing.Pool(2).imap(task, specs, chunksize=1)` for two (what cli/sweep.py did);
- the runner on an embedded LocalCluster of 1 and 2 workers, start-up (cluster + numba warm-up) and
  shut-down included (what `wing-sim sweep --jobs N` costs), and the compute phase alone (the same
  study submitted to the already running cluster through its address);
- per-task overhead: 400 no-op tasks through the runner on the running 2-worker cluster (wall / task)
  against the same no-ops called in process.
Every execution must give the same records as the serial one (checked). Load averages are recorded
before and after (2 cores shared with other jobs: compare the ratios, not the absolute figures).

Writes bench/results/study_scaling.json and .md.
Run: flock /tmp/wing_sim_heavy.lock .venv/bin/python bench/study_scaling.py   (--quick: 6 runs of 10 s)
"""
from __future__ import annotations

import argparse
import logging
import multiprocessing
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import RESULTS, write_result  # noqa: E402

from wing_sim.studies.runner import run_study  # noqa: E402
from wing_sim.studies.runs import simulate_run  # noqa: E402
from wing_sim.studies.specs import expand_grid, simulate_base  # noqa: E402


def noop(spec: dict) -> dict:
    """A task that does nothing: its cost through the runner is the runner's own."""
    return {"status": "ok", "reason": ""}


def sweep_specs(points: int, duration_s: float) -> list[dict]:
    speeds = np.linspace(30.0, 41.5, points).tolist()
    return expand_grid(simulate_base("hale", duration_s=duration_s), [("airspeed_mps", speeds)])


def baseline(specs: list[dict], processes: int) -> tuple[float, list[dict]]:
    """The pre-dask execution: serial in process, or a fork Pool with imap (chunksize 1)."""
    start = time.perf_counter()
    if processes == 1:
        outs = [simulate_run(s) for s in specs]
    else:
        with multiprocessing.get_context("fork").Pool(processes) as pool:
            outs = list(pool.imap(simulate_run, specs, chunksize=1))
    return time.perf_counter() - start, outs


def as_records(outs: list[dict]) -> list[dict]:
    """Task outputs in the runner's record form (index, status, reason first)."""
    return [{"index": i, "status": o.pop("status"), "reason": o.pop("reason"), **o} for i, o in enumerate(outs)]


def measure(points: int, duration_s: float, noops: int) -> dict:
    from distributed import Client, LocalCluster

    specs = sweep_specs(points, duration_s)
    simulate_run(specs[0])  # numba cache warm in this process (and, by fork, in the Pool's)
    out = {"points": points, "duration_s": duration_s, "load_before": os.getloadavg()}
    reference = None
    for processes in (1, 2):
        wall, outs = baseline(specs, processes)
        records = as_records(outs)
        reference = reference or records  # the serial execution's records
        assert records == reference, f"baseline with {processes} process(es) differs"
        out[f"baseline_{processes}"] = {"wall_s": wall, "runs_per_s": points / wall}
    for workers in (1, 2):
        result = run_study(simulate_run, specs, workers=workers)
        assert result.records == reference, f"LocalCluster({workers}) differs"
        entry = {"wall_s": result.wall_s, "runs_per_s": points / result.wall_s}
        start = time.perf_counter()
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
        entry["cluster_start_s"] = time.perf_counter() - start
        with cluster, Client(cluster) as client:
            from wing_sim.studies.warmup import WarmNumba

            start = time.perf_counter()
            client.register_plugin(WarmNumba())
            entry["warm_up_s"] = time.perf_counter() - start
            compute = run_study(simulate_run, specs, scheduler=cluster.scheduler_address)
            assert compute.records == reference
            entry["compute_wall_s"] = compute.wall_s
            entry["compute_runs_per_s"] = points / compute.wall_s
            entry["mean_run_wall_s"] = float(np.mean([t["wall_s"] for t in compute.timings]))
            if workers == 2:
                noop_specs = [{} for _ in range(noops)]
                run_study(noop, noop_specs[:20], scheduler=cluster.scheduler_address)  # connections, imports
                empty = run_study(noop, noop_specs, scheduler=cluster.scheduler_address)
                start = time.perf_counter()
                for s in noop_specs:
                    noop(s)
                inline = time.perf_counter() - start
                out["per_task_overhead"] = {"tasks": noops, "wall_s": empty.wall_s, "per_task_ms": 1e3 * empty.wall_s / noops,
                                            "inline_per_task_us": 1e6 * inline / noops}
        out[f"dask_{workers}"] = entry
    out["load_after"] = os.getloadavg()
    return out


def markdown(d: dict) -> str:
    b1, b2, d1, d2, o = d["baseline_1"], d["baseline_2"], d["dask_1"], d["dask_2"], d["per_task_overhead"]
    rows = [f"{d['points']} runs x {d['duration_s']:g} s (hale 5+5 Wagner, nonlinear), load average "
            f"{d['load_before'][0]:.1f} before / {d['load_after'][0]:.1f} after (1-min), 2 cores.", "",
            "| execution | wall s | runs/s | vs baseline, same workers |", "|---|---|---|---|",
            f"| baseline, 1 process (serial in process) | {b1['wall_s']:.1f} | {b1['runs_per_s']:.3f} | 1 |",
            f"| baseline, multiprocessing Pool(2) | {b2['wall_s']:.1f} | {b2['runs_per_s']:.3f} | 1 |"]
    for n, e, b in ((1, d1, b1), (2, d2, b2)):
        rows.append(f"| dask LocalCluster, {n} worker(s), start-up included | {e['wall_s']:.1f} | {e['runs_per_s']:.3f} | "
                    f"{e['runs_per_s'] / b['runs_per_s']:.2f} |")
        rows.append(f"| dask LocalCluster, {n} worker(s), compute only | {e['compute_wall_s']:.1f} | "
                    f"{e['compute_runs_per_s']:.3f} | {e['compute_runs_per_s'] / b['runs_per_s']:.2f} |")
    rows += ["", f"Cluster start {d1['cluster_start_s']:.1f} s (1 worker) / {d2['cluster_start_s']:.1f} s (2), numba "
             f"warm-up of the workers {d1['warm_up_s']:.1f} s / {d2['warm_up_s']:.1f} s. 2 workers vs 1, compute only: "
             f"{d2['compute_runs_per_s'] / d1['compute_runs_per_s']:.2f}x.",
             f"Per-task overhead: {o['tasks']} no-op tasks through the runner on 2 workers {o['wall_s']:.2f} s, "
             f"{o['per_task_ms']:.2f} ms per task (in process: {o['inline_per_task_us']:.2f} us); a 60 s run costs "
             f"{d2['mean_run_wall_s']:.2f} s of worker time here.",
             "Every execution gave the serial run's records (checked in the run)."]
    return "\n".join(rows) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="6 runs of 10 s, 100 no-ops (a smoke run)")
    args = parser.parse_args()
    data = measure(6, 10.0, 100) if args.quick else measure(24, 60.0, 400)
    name = "study_scaling_quick" if args.quick else "study_scaling"
    path = write_result(name, data)
    (RESULTS / f"{name}.md").write_text(markdown(data))
    print(markdown(data))
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
