"""Flutter analysis cost: `wing-sim flutter` end to end, and the flutter speed after model assembly.

Issue 2: `wing-sim flutter` on hale with 5+5 modes end to end (process start, imports, assembly,
sweep, root finding, V-g tracking). Issue 7: flutter speed of hale (5+5, Wagner) to 0.01 m/s after
model assembly. Medians over repeats; writes bench/results/flutter_timing.json.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from machine import write_result  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    from wing_sim.analysis.flutter import flutter_analysis
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.wing import load_wing

    cli = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "wing_sim.cli.main", "flutter", "--wing", "hale", "--modes", "5", "5", "--json"],
                       check=True, capture_output=True)
        cli.append(time.perf_counter() - start)
    hale = load_wing("hale")
    assembly, solve, speeds = [], [], []
    for _ in range(args.repeats):
        start = time.perf_counter()
        model = build_model(hale, 5, 5)
        assembly.append(time.perf_counter() - start)
        start = time.perf_counter()
        result = flutter_analysis(model, speeds_mps=range(5, 61, 5), tol_mps=0.01, track=False)
        solve.append(time.perf_counter() - start)
        speeds.append(result.flutter_speed_mps)
    data = {"cli_flutter_hale_5x5_s": {"median": statistics.median(cli), "max": max(cli), "runs": cli},
            "model_assembly_5x5_s": statistics.median(assembly),
            "flutter_speed_after_assembly_s": {"median": statistics.median(solve), "max": max(solve), "runs": solve},
            "flutter_speed_mps": speeds[-1], "tolerance_mps": 0.01,
            "limits": {"cli_s": 2.0, "flutter_after_assembly_s": 0.1}}
    path = write_result("flutter_timing", data)
    print(f"wing-sim flutter (hale 5+5) end to end: median {data['cli_flutter_hale_5x5_s']['median']:.3f} s "
          f"(max {max(cli):.3f} s; limit 2 s)")
    print(f"flutter speed {speeds[-1]:.4f} m/s to 0.01 m/s after assembly: median {statistics.median(solve) * 1e3:.1f} ms "
          f"(limit 100 ms); assembly {statistics.median(assembly) * 1e3:.1f} ms")
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
