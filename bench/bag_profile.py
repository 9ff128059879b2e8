"""Where `wing-sim simulate --bag` spends its time: cProfile of the bench/bag_speed.py case (hale,
Wagner, 5+5 modes, nonlinear, 30 m/s, kicked 0.5 m/s at 0, 1 kHz), cumulative time per part in us
per tick, median over --rounds runs after a warm-up run. Works on this tree and on older ones (the
parts are matched by file and function name, rosbags' chunk writer included).

    .venv/bin/python bench/bag_profile.py                          # this tree
    .venv/bin/python bench/bag_profile.py --root /path/to/old/tree  # another checkout, same venv
Figures under cProfile are inflated where many Python calls are made; compare trees with it, and
take speeds from bench/bag_speed.py.
"""
from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import os
import pstats
import statistics
import sys
import tempfile
from pathlib import Path

PARTS = {
    "run_to_bag (all of the bag run)": [("bags/writer.py", "run_to_bag")],
    "stepping (Simulator.record/record_gust/step)": [("simulator.py", n) for n in ("record", "record_gust", "step")],
    "tick outputs into the block": [("bags/writer.py", "add_recorded"), ("bags/writer.py", "add")],
    "wing_shape/diagnostics built and serialized by rosbags": [("layouts.py", "wing_shape"), ("layouts.py", "diagnostics"),
                                                              ("typesys/store.py", "serialize_cdr")],
    "block values (layouts *_values)": [("layouts.py", n) for n in (
        "tip_state_values", "modal_state_values", "tip_pose_values", "root_loads_values", "applied_inputs_values",
        "wing_shape_values")],
    "CDR template fill": [("cdr.py", "fill")],
    "MCAP message records and indexes, chunks included": [("bags/writer.py", "write_ticks"), ("bags/writer.py", "write_bytes"),
                                                          ("mcap_blocks.py", "write_ticks"), ("mcap_blocks.py", "write_bytes")],
    "  of which chunk close (records joined, chunk record, message indexes, file write)": [
        ("storage_mcap.py", "close_chunk"), ("mcap_blocks.py", "_close_chunk")],
    "bag close (summary, metadata.yaml)": [("bags/writer.py", "close"), ("mcap_blocks.py", "close")],
    "linear_stability_speeds (the diagnostics' flutter speed, once per run)": [("parameters.py", "linear_stability_speeds")],
}


def _part_seconds(stats: dict, functions: list) -> float:
    """Cumulative s of the matching functions, not counting calls made from another matching one."""
    match = lambda f, name: any(f.endswith(s) and name == n for s, n in functions)      # noqa: E731
    return sum(ct for (f, _, name), (_, _, _, ct, callers) in stats.items()
               if match(f, name) and not any(match(cf, cn) for cf, _, cn in callers))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--root", default=str(Path(__file__).resolve().parent.parent), help="source tree to profile")
    parser.add_argument("--duration", type=float, default=20.0, help="simulated s per run")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    sys.path.insert(0, args.root)
    from wing_sim.cli.main import main as wing_sim

    run = ["simulate", "--speed", "30", "--kick", "0.5", "--json", "--duration"]
    per = {k: [] for k in PARTS}
    with tempfile.TemporaryDirectory(prefix="bag_profile_") as tmp:
        with contextlib.redirect_stdout(io.StringIO()):
            wing_sim(run + ["1", "--bag", str(Path(tmp) / "warm")])
        for r in range(args.rounds):
            profile = cProfile.Profile()
            with contextlib.redirect_stdout(io.StringIO()):
                profile.enable()
                wing_sim(run + [str(args.duration), "--bag", str(Path(tmp) / f"bag{r}")])
                profile.disable()
            stats = pstats.Stats(profile).stats
            for part, functions in PARTS.items():
                per[part].append(_part_seconds(stats, functions))
    ticks = args.duration * 1000.0
    print(f"{args.root} (load {os.getloadavg()[0]:.2f}): {args.rounds} cProfile runs of {args.duration:g} s, "
          "median us per tick")
    for part, seconds in per.items():
        print(f"  {statistics.median(seconds) / ticks * 1e6:8.2f}  {part}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
