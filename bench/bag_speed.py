"""Speed of `wing-sim simulate --bag` against `wing-sim simulate` (no bag) for the same run, in one
process, interleaved over --rounds rounds so that a shared machine's load hits both alike: hale,
Wagner, 5+5 modes, nonlinear, 30 m/s, kicked 0.5 m/s at 0, fixed integrator at 1 kHz.

Per mode: real-time factor (simulated s / wall s) and simulated s per CPU s of this process; the
ratio bag / offline per round and its median. The first call of each mode is a warm-up (numba cache
load, rosbags typestore import) and is not counted.

    .venv/bin/python bench/bag_speed.py                       # 5 rounds x 20 s simulated
    .venv/bin/python bench/bag_speed.py --duration 5 --rounds 2 --label before
Results: bench/results/bag_speed.json (one entry per --label) and bag_speed.md.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import add_labelled_result  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT)]

RUN = ["simulate", "--speed", "30", "--kick", "0.5", "--json"]


def _once(duration_s: float, bag: Path | None) -> dict:
    """One in-process `wing-sim simulate` run; wall and CPU seconds of the call."""
    from wing_sim.cli.main import main

    argv = RUN + ["--duration", str(duration_s)] + (["--bag", str(bag)] if bag else [])
    out = io.StringIO()
    wall0, cpu0 = time.perf_counter(), time.process_time()
    with contextlib.redirect_stdout(out):
        code = main(argv)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    if code != 0:
        raise SystemExit(f"wing-sim {' '.join(argv)} exited {code}")
    result = json.loads(out.getvalue())
    simulated = float(result["final_time_s"])
    return {"wall_s": wall, "cpu_s": cpu, "simulated_s": simulated, "real_time_factor": simulated / wall,
            "per_cpu_s": simulated / cpu}


def _commit() -> str:
    try:
        return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


def measure(duration_s: float, rounds: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="bag_speed_") as tmp:
        _once(1.0, None), _once(1.0, Path(tmp) / "warm")
        rows = []
        for r in range(rounds):
            offline = _once(duration_s, None)
            bag = _once(duration_s, Path(tmp) / f"bag{r}")
            rows.append({"offline": offline, "bag": bag,
                         "ratio_wall": bag["real_time_factor"] / offline["real_time_factor"],
                         "ratio_cpu": bag["per_cpu_s"] / offline["per_cpu_s"]})
    med = lambda key, mode: statistics.median(r[mode][key] for r in rows)      # noqa: E731
    return {"rounds": rows, "duration_s": duration_s, "commit": _commit(), "load_average": os.getloadavg(),
            "machine": platform.node(), "cpus": os.cpu_count(),
            "median": {"offline_real_time_factor": med("real_time_factor", "offline"),
                       "bag_real_time_factor": med("real_time_factor", "bag"),
                       "offline_per_cpu_s": med("per_cpu_s", "offline"), "bag_per_cpu_s": med("per_cpu_s", "bag"),
                       "ratio_wall": statistics.median(r["ratio_wall"] for r in rows),
                       "ratio_cpu": statistics.median(r["ratio_cpu"] for r in rows)}}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=20.0, help="simulated s per run")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--label", default="after", help="key of this measurement in the results file")
    parser.add_argument("--results", default=str(ROOT / "bench" / "results" / "bag_speed.json"))
    args = parser.parse_args()
    result = measure(args.duration, args.rounds)
    m = result["median"]
    print(f"{args.label} ({result['commit']}, load {result['load_average'][0]:.2f}): offline "
          f"{m['offline_real_time_factor']:.1f}x real time, --bag {m['bag_real_time_factor']:.1f}x; "
          f"bag/offline {m['ratio_wall']:.3f} (wall), {m['ratio_cpu']:.3f} (CPU); --bag "
          f"{m['bag_per_cpu_s']:.1f} simulated s per CPU s")
    add_labelled_result(args.results, args.label, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
