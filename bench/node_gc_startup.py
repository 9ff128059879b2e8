"""Garbage collections in the first seconds of a fresh wing_sim node's loop (issue 18).

A fresh process builds the node (hale, Wagner, 5+5, nonlinear, 1000 Hz, 36 m/s, kicked) and runs
it in this process for --duration wall seconds from its first wake-up; every collection after that
first wake-up is timed through gc.callbacks (count and longest pause per generation, ms), with
the ticks run and the load average. bench/node_timing.py measures after a warm-up; this one measures
the start, where the first step loads numba's code (~57 000 Python objects) and, without
wing_sim.realtime.collector, the collector then runs inside the loop.

--code-tree PATH runs another checkout's code (e.g. a commit before the policy, exported with
`git archive`), for a before/after comparison in the same session.

    .venv/bin/python bench/node_gc_startup.py --runs 3
    .venv/bin/python bench/node_gc_startup.py --runs 3 --code-tree /tmp/before --output /tmp/before.json
Results: bench/results/node_gc_startup.json and .md.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent

CHILD = r"""
import gc, json, sys, time
import rclpy
from rclpy.parameter import Parameter
from wing_sim.ros.node import WingSimNode
duration = float(sys.argv[1])
ctx = rclpy.Context(); rclpy.init(context=ctx)
node = WingSimNode(context=ctx, parameter_overrides=[Parameter("initial_airspeed", value=36.0)])
node.simulator.kick(0.5)
pauses, started, first = {0: [], 1: [], 2: []}, [0.0], []
def callback(phase, info):
    if phase == "start":
        started[0] = time.perf_counter()
    elif first:
        pauses[info["generation"]].append(1e3 * (time.perf_counter() - started[0]))
gc.callbacks.append(callback)
def until(n):
    if not first:
        first.append((time.monotonic(), n.ticks))
    return time.monotonic() >= first[0][0] + duration
node.run(until=until)
out = {"ticks": node.ticks - first[0][1], "node_module": sys.modules["wing_sim.ros.node"].__file__}
out.update({f"gen{g}": {"collections": len(v), "max_ms": round(max(v), 3) if v else 0.0} for g, v in pauses.items()})
node.destroy_node(); rclpy.try_shutdown(context=ctx)
print(json.dumps(out))
"""


def run_once(code_tree: Path, duration_s: float) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    env["PYTHONPATH"] = str(code_tree)
    load0 = os.getloadavg()[0]
    proc = subprocess.run([sys.executable, "-c", CHILD, str(duration_s)], env=env, capture_output=True, text=True,
                          timeout=300, cwd=str(code_tree))
    if proc.returncode != 0:
        raise RuntimeError(f"node_gc_startup child failed: {proc.stderr[-2000:]}")
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    result.update(load_1min_before=round(load0, 2), load_1min_after=round(os.getloadavg()[0], 2))
    return result


def markdown(doc: dict) -> str:
    lines = [f"# GC collections in the first {doc['duration_s']:g} s of a fresh node's loop ({doc['date']})", "",
             f"Command: `{doc['command']}`; code: {doc['code_tree']}. 1000 Hz, hale 5+5 Wagner nonlinear at 36 m/s.", "",
             "| run | ticks | gen0 count / max ms | gen1 count / max ms | gen2 count / max ms | load before -> after |",
             "|---|---|---|---|---|---|"]
    for i, r in enumerate(doc["runs"], 1):
        g = lambda k: f"{r[k]['collections']} / {r[k]['max_ms']:.3f}"
        lines.append(f"| {i} | {r['ticks']} | {g('gen0')} | {g('gen1')} | {g('gen2')} | "
                     f"{r['load_1min_before']} -> {r['load_1min_after']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=10.0, help="wall seconds from the first wake-up (default 10)")
    parser.add_argument("--runs", type=int, default=3, help="fresh processes (default 3)")
    parser.add_argument("--code-tree", default=str(ROOT), help="checkout whose wing_sim is run (default this one)")
    parser.add_argument("--output", default=str(BENCH / "results" / "node_gc_startup.json"))
    args = parser.parse_args(argv)
    os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 101 + 1))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    tree = Path(args.code_tree).resolve()
    runs = [run_once(tree, args.duration) for _ in range(args.runs)]
    doc = {"date": time.strftime("%Y-%m-%d %H:%M"), "duration_s": args.duration, "code_tree": str(tree),
           "command": "bench/node_gc_startup.py " + " ".join(argv if argv is not None else sys.argv[1:]), "runs": runs}
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=2) + "\n")
    out.with_suffix(".md").write_text(markdown(doc))
    print(markdown(doc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
