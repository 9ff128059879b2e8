"""Cost of one `Simulator.step` (plain numpy), the real-time node's tick, for issue 3's budget (< 0.2 ms).

Measures wall time per step (p50, p99, max over --steps ticks after a warm-up) for HALE + Wagner at
dt = 1 ms, in the LCO at 35 m/s (kicked), for: linear 5+5 (at 30 m/s, where it does not diverge), nonlinear 5+5 (both groups), nonlinear
5+5 with the airspeed changing every tick (slewing 35 -> 36 m/s, so the operator is rebuilt each
step), nonlinear 8+8. Also the cost of `AeroelasticModel.derivative` (the lead's RHS) for scale.
The VM is shared: run it alone, and read p50 as the figure of merit.

Usage: PYTHONPATH=. .venv/bin/python studies/nonlinear_step_timing.py [--steps 20000]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from wing_sim.dynamics.simulator import Simulator


def time_steps(sim: Simulator, steps: int, speed) -> np.ndarray:
    sim.kick(0.5)
    for k in range(3000):  # into the LCO, warm caches
        sim.step(speed(k))
    cmd = np.zeros(sim.n_flaps)
    out = np.empty(steps)
    clock = time.perf_counter
    for k in range(steps):
        t0 = clock()
        sim.step(speed(k), cmd)
        out[k] = clock() - t0
    assert sim.valid, sim.reason
    return out * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    args = parser.parse_args()
    cases = [
        ("linear 5+5 (30 m/s: below flutter)", dict(nonlinear_stiffness=False, nonlinear_inertia=False), lambda k: 30.0),
        ("nonlinear 5+5", {}, lambda k: 35.0),
        ("nonlinear 5+5, airspeed changing every tick", {}, lambda k: 35.0 + 1e-4 * (k % 10000)),
        ("nonlinear 8+8", dict(bending_modes=8, torsion_modes=8), lambda k: 35.0),
    ]
    print(f"Simulator.step, HALE, Wagner, dt = 1 ms, {args.steps} steps (microseconds)")
    print("| case | RK4 sub-steps | p50 | p99 | max |\n|---|---|---|---|---|")
    for name, options, speed in cases:
        sim = Simulator.from_params(**options)
        us = time_steps(sim, args.steps, speed)
        print(f"| {name} | {sim.substeps} | {np.percentile(us, 50):.1f} | {np.percentile(us, 99):.1f} | {us.max():.0f} |")
    sim = Simulator.from_params()
    x = sim.x.copy()
    x[0], x[5] = 0.02, 0.1
    n = 2000
    t0 = time.perf_counter()
    for _ in range(n):
        sim.model.derivative(x, 35.0)
    t1 = time.perf_counter()
    for _ in range(n):
        sim.kernel.derivative(x, 35.0)
    t2 = time.perf_counter()
    print(f"\nright-hand side, nonlinear 5+5: AeroelasticModel.derivative {(t1 - t0) / n * 1e6:.1f} us, "
          f"FastRHS.derivative (compiled, with its argument checks) {(t2 - t1) / n * 1e6:.1f} us")


if __name__ == "__main__":
    main()
