"""Cost of a node tick with turbulence on against off (issue 14), in one run: ratios, not absolutes.

The node's tick with a gust input is `Simulator.step(U, flaps, gust_input.pair(U, external))`; without
one it is `Simulator.step(U, flaps, external)`. Measured on the node's default model (hale, Wagner,
5+5 modes, nonlinear, 1 kHz) at 36 m/s (the limit cycle of bench/node_timing.py), cases interleaved
and repeated, best of the repeats, as wall time and as the thread's CPU time (which leaves out
preemption by the other processes on a shared machine):

- `off`: no gust input (w_g = 0 held);
- `dryden`, `von_karman`: turbulence on (sigma 1 m/s, L 533.4 m), the generator as shipped (noise
  drawn 1024 rows per call, filtered ahead up to 128 ticks per compiled call);
- `dryden_per_tick`: the same step fed by the generator as it was before (one random draw and one
  compiled filter call per tick, w_g read by a numpy dot product), to show what the buffering saves;
- the pieces alone: `pair` (GustInput.pair, buffered), `per_tick_draw_and_filter` (the former
  generator's per-tick work).

Writes bench/results/gust_step_cost.json and .md.
Run: .venv/bin/python bench/gust_step_cost.py [--ticks 2000] [--repeats 15]   (about 1 min)
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import RESULTS, write_result  # noqa: E402

SPEED_MPS = 36.0


def _cases():
    from wing_sim.disturbances.gust_input import GustInput
    from wing_sim.disturbances.turbulence import TurbulenceGenerator, TurbulenceSpec, _filter_rows
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.dynamics.simulator import Simulator
    from wing_sim.wing import load_wing

    model = build_model(load_wing("hale"), 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True)
    sims = {}

    def simulator():
        sim = Simulator(model, dt_s=0.001)
        sim.kick(0.5)
        sim.warm_up()
        return sim

    flaps = np.zeros(model.n_flaps)
    dryden, von_karman = TurbulenceSpec("dryden", 1.0, 533.4, 7), TurbulenceSpec("von_karman", 1.0, 533.4, 7)
    inputs = {"dryden": GustInput(0.001, dryden), "von_karman": GustInput(0.001, von_karman)}
    # the former generator: per tick one draw of a (1, m) noise row and one compiled call over it
    old = TurbulenceGenerator(dryden, SPEED_MPS, 0.001)
    old_rng = np.random.Generator(np.random.PCG64(7))
    row, out, states = np.empty((1, old.x.size)), np.empty(1), np.empty((1, old.x.size))
    x_old = old.x.copy()

    def per_tick_draw_and_filter():
        old_rng.standard_normal(out=row)
        w0 = float(old._c @ x_old)
        _filter_rows(old._phi, old._gd, old._c, x_old, row, out, states)
        x_old[:] = states[0]
        return w0, float(out[0])

    for name in ("off", "dryden", "von_karman", "dryden_per_tick"):
        sims[name] = simulator()
    cases = {
        "off": lambda: sims["off"].step(SPEED_MPS, flaps, 0.0),
        "dryden": lambda: sims["dryden"].step(SPEED_MPS, flaps, inputs["dryden"].pair(SPEED_MPS, 0.0)),
        "von_karman": lambda: sims["von_karman"].step(SPEED_MPS, flaps, inputs["von_karman"].pair(SPEED_MPS, 0.0)),
        "dryden_per_tick": lambda: sims["dryden_per_tick"].step(SPEED_MPS, flaps, per_tick_draw_and_filter()),
        "pair": lambda: inputs["dryden"].pair(SPEED_MPS, 0.0),
        "per_tick_draw_and_filter": per_tick_draw_and_filter,
    }
    return cases


def measure(ticks: int, repeats: int) -> dict:
    """Best-of-repeats microseconds per call (wall and thread CPU) of every case, interleaved."""
    cases = _cases()
    for fn in cases.values():   # warm: compiled code loaded, buffers allocated
        for _ in range(200):
            fn()
    best = {name: {"wall_us": float("inf"), "cpu_us": float("inf")} for name in cases}
    for _ in range(repeats):
        for name, fn in cases.items():
            w, c = time.perf_counter(), time.thread_time()
            for _ in range(ticks):
                fn()
            c, w = time.thread_time() - c, time.perf_counter() - w
            best[name]["wall_us"] = min(best[name]["wall_us"], 1e6 * w / ticks)
            best[name]["cpu_us"] = min(best[name]["cpu_us"], 1e6 * c / ticks)
    return {name: {k: round(v, 3) for k, v in b.items()} for name, b in best.items()}


def markdown(result: dict) -> str:
    costs, load = result["cost_per_tick"], result["load_average"]
    off = costs["off"]
    lines = ["# Node tick with turbulence on vs off (`bench/gust_step_cost.py`)", "",
             f"Simulator.step of hale 5+5 Wagner nonlinear at 1 kHz, {SPEED_MPS:g} m/s; best of {result['repeats']} "
             f"x {result['ticks']} ticks per case, interleaved; load average before/after {load[0]:.2f} / {load[1]:.2f}; "
             f"commit {result['git_commit']}.", "",
             "| case | wall us/tick | CPU us/tick | wall / off | CPU / off |", "|---|---|---|---|---|"]
    for name, c in costs.items():
        lines.append(f"| {name} | {c['wall_us']:.2f} | {c['cpu_us']:.2f} | {c['wall_us'] / off['wall_us']:.3f} | "
                     f"{c['cpu_us'] / off['cpu_us']:.3f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ticks", type=int, default=2000, help="ticks per case and repeat (default 2000)")
    parser.add_argument("--repeats", type=int, default=15, help="interleaved repeats, best kept (default 15)")
    args = parser.parse_args(argv)
    load0 = os.getloadavg()[0]
    costs = measure(args.ticks, args.repeats)
    import subprocess

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=RESULTS.parent.parent).stdout.strip()
    result = {"ticks": args.ticks, "repeats": args.repeats, "airspeed_mps": SPEED_MPS, "cost_per_tick": costs,
              "load_average": [round(load0, 2), round(os.getloadavg()[0], 2)], "git_commit": commit}
    write_result("gust_step_cost", result)
    text = markdown(result)
    (RESULTS / "gust_step_cost.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
