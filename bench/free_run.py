"""Wall time of the free-running demo (`make run`'s wing_sim.ros.demo: node at real_time_factor 0 +
recorder + driver) for two source trees, interleaved over --rounds rounds in one run so that a shared
machine's load hits both alike: the ratio of their real-time factors is the speed-up of the change
between them (e.g. --before a checkout of the commit before it, --after this tree).

Per tree and round: simulated s (--duration), wall s of the run (the demo's
wall_time_s), real-time factor, and what the demo summary says about the bag (ticks, gaps, losses).

    ROS_DOMAIN_ID=111 .venv/bin/python bench/free_run.py --before /tmp/before --duration 42 --rounds 2
Results: bench/results/free_run.json (one entry per --label).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import add_labelled_result  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _commit(tree: Path) -> str:
    out = subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return out.stdout.strip() or "?"


def _demo(tree: Path, duration_s: float, out: Path) -> dict:
    """One demo run from `tree` (its wing_sim first on the path); its summary.json."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tree), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, "-m", "wing_sim.ros.demo", "--duration", str(duration_s), "--out", str(out)],
                          cwd=tree, env=env, capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        raise SystemExit(f"demo from {tree} exited {proc.returncode}: {proc.stderr[-2000:]}")
    return json.loads((out / "summary.json").read_text())


def _row(summary: dict, duration_s: float) -> dict:
    wall = float(summary["wall_time_s"])
    return {"wall_s": wall, "simulated_s": duration_s, "real_time_factor": duration_s / wall,
            "bag": {k: v for k, v in summary.items() if k.startswith("bag") and k != "bag"}}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--before", required=True, help="source tree of the baseline")
    parser.add_argument("--after", default=str(ROOT), help="source tree of the change (default: this one)")
    parser.add_argument("--duration", type=float, default=42.0, help="simulated s per demo run (the demo needs > 40)")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--label", default="node_raw_publish")
    parser.add_argument("--results", default=str(ROOT / "bench" / "results" / "free_run.json"))
    args = parser.parse_args()
    if not os.environ.get("ROS_DOMAIN_ID"):
        raise SystemExit("free_run: set ROS_DOMAIN_ID (a domain of your own)")
    trees = {"before": Path(args.before).resolve(), "after": Path(args.after).resolve()}
    rows: dict[str, list] = {k: [] for k in trees}
    with tempfile.TemporaryDirectory(prefix="free_run_") as tmp:
        for r in range(args.rounds):
            for name, tree in trees.items():
                rows[name].append(_row(_demo(tree, args.duration, Path(tmp) / f"{name}{r}"), args.duration))
                print(f"round {r} {name}: {rows[name][-1]['wall_s']:.1f} s wall, "
                      f"{rows[name][-1]['real_time_factor']:.2f}x real time, load {os.getloadavg()[0]:.1f}", flush=True)
    ratios = [a["real_time_factor"] / b["real_time_factor"] for a, b in zip(rows["after"], rows["before"])]
    result = {"trees": {k: {"path": str(v), "commit": _commit(v)} for k, v in trees.items()}, "rounds": rows,
              "duration_s": args.duration, "load_average_end": os.getloadavg(), "cpus": os.cpu_count(),
              "median_real_time_factor": {k: statistics.median(x["real_time_factor"] for x in v) for k, v in rows.items()},
              "median_ratio_after_before": statistics.median(ratios)}
    m = result["median_real_time_factor"]
    print(f"{args.label}: before {m['before']:.2f}x, after {m['after']:.2f}x real time; after/before "
          f"{result['median_ratio_after_before']:.2f} (median of {len(ratios)} rounds)")
    add_labelled_result(args.results, args.label, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
