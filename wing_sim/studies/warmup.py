"""Warm the numba cache of a dask worker once, before its first run.

`WarmNumba` is a worker plugin the study runner registers on every worker of its cluster (those
that join later included); `dask worker --preload wing_sim.studies.warmup` does the same on a
worker started by hand. The warm-up marches the default wing for 10 ms, which compiles the kernel
or loads it from numba's on-disk cache (NUMBA_CACHE_DIR, default: __pycache__ beside the source).
"""
from __future__ import annotations

import time

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["warm", "WarmNumba", "dask_setup"]


def warm() -> float:
    """Compile (or load from the cache) the time-marching kernel; returns the seconds it took."""
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.dynamics.runs import simulate
    from wing_sim.wing import load_wing

    start = time.perf_counter()
    model = build_model(load_wing("hale"), 1, 1, nonlinear_stiffness=True, nonlinear_inertia=True)
    simulate(model, 0.01, 20.0)
    return time.perf_counter() - start


class WarmNumba(WorkerPlugin):
    """Runs `warm` once per worker process when the plugin is registered or the worker starts."""

    name = "wing-sim-warm-numba"

    def setup(self, worker) -> None:
        worker.wing_sim_warm_s = warm()


def dask_setup(worker) -> None:
    """Entry point of `dask worker --preload wing_sim.studies.warmup`."""
    worker.wing_sim_warm_s = warm()
