"""Performance of the model library (issue 7), measured in one run with machine info.

- cost of one fixed step (dt = 1 ms) and the real-time factor for (P, Q) = (1,1), (3,3), (5,5), (8,8),
  linear and nonlinear, Wagner and Peters 2D (N = 8, Z = 5): the compiled kernel alone
  (`FastRHS.step`, wing_sim.dynamics.kernel), the `Simulator.step` a node calls every tick (actuator, checks: Python), and a
  60 s offline `simulate()` run from scratch (constant inputs: the kernel records whole stretches);
- the same simulation with scipy's solve_ivp (RK45, rtol 1e-6 and DOP853, rtol 1e-9) on the same
  compiled right-hand side, as the baseline, and the ratio;
- start-up: numba compilation (cold cache in a fresh directory vs warm), model and tensor assembly;
- flutter speed of hale (5+5, Wagner) to 0.01 m/s after assembly;
- sweep throughput: a 24-point airspeed sweep of 60 s simulations on 1 and 2 dask workers (bench/study_scaling.py
  measures the runner itself).

Writes bench/results/performance.json and .md; `--compare FILE` prints this run against an earlier one and
writes it to <name>_compare.md; `--steps-only` measures only the per-tick rows (performance_steps.json).
Run: .venv/bin/python bench/performance.py   (about 5 min on 2 cores; --quick for a shorter run)
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import RESULTS, write_result  # noqa: E402

CONFIGS = [(p, nl, aero) for aero in ("wagner", "peters2d") for nl in (False, True) for p in (1, 3, 5, 8)]
AERO_OPTIONS = {"wagner": {}, "peters2d": {"states": 8, "elements": 5}}


def _model(p: int, nonlinear: bool, aero: str):
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.wing import load_wing

    return build_model(load_wing("hale"), p, p, aero_model=aero, nonlinear_stiffness=nonlinear,
                       nonlinear_inertia=nonlinear, **AERO_OPTIONS[aero])


def _per_call(fn, n: int, repeats: int = 3) -> float:
    """Best-of-repeats mean seconds per call of fn() over n calls (best: least disturbed by the VM)."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - start) / n)
    return best


def step_costs(config, ticks: int, baseline_s: float, offline_s: float) -> dict:
    """Kernel, Simulator and offline-run cost per 1 ms tick, and the solve_ivp baseline.

    Nonlinear models at 35 m/s (in their LCO), linear ones at 30 m/s (below flutter: above it they
    grow without bound and leave the validity range, which would stop the runs).
    """
    from scipy.integrate import solve_ivp

    from wing_sim.dynamics.kernel import FastRHS
    from wing_sim.dynamics.runs import simulate
    from wing_sim.dynamics.simulator import Simulator

    p, nonlinear, aero = config
    model = _model(*config)
    U = 35.0 if nonlinear else 30.0
    sim = Simulator(model, dt_s=1e-3)
    substeps = sim.substeps
    fast = FastRHS(model)
    x = np.zeros(model.n_states)
    x[0] = 0.05  # a small bending deflection: the LCO grows from it at 35 m/s
    u = np.zeros(model.n_inputs)
    fast.step(x, U, u, 1e-3, substeps)
    kernel = _per_call(lambda: fast.step(x, U, u, 1e-3, substeps), ticks)
    sim.kick(0.5)
    cmd = np.zeros(sim.n_flaps)
    simulator = _per_call(lambda: sim.step(U, cmd), ticks)
    start = time.perf_counter()
    history = simulate(model, offline_s, U, sample_dt_s=0.005)  # Simulator construction included
    offline = (time.perf_counter() - start) / round(offline_s / 1e-3)
    x0 = np.zeros(model.n_states)
    x0[0] = 0.05
    baselines = {}
    for method, rtol in (("RK45", 1e-6), ("DOP853", 1e-9)):
        start = time.perf_counter()
        sol = solve_ivp(lambda t, y: fast.derivative(y, U, u), (0.0, baseline_s), x0, method=method, rtol=rtol,
                        atol=rtol * 1e-3)
        baselines[method] = {"s_per_sim_s": (time.perf_counter() - start) / baseline_s, "rtol": rtol,
                             "rhs_evaluations": int(sol.nfev), "ok": bool(sol.success)}
    assert history.valid and sim.valid, f"{config}: left the validity range ({history.reason or sim.reason})"
    return {"P": p, "Q": p, "nonlinear": nonlinear, "aero": aero, "airspeed_mps": U, "n_states": model.n_states,
            "substeps": substeps,
            "kernel_us_per_tick": kernel * 1e6, "simulator_us_per_tick": simulator * 1e6,
            "offline_us_per_tick": offline * 1e6, "real_time_factor_kernel": 1e-3 / kernel,
            "real_time_factor_simulator": 1e-3 / simulator, "real_time_factor_offline": 1e-3 / offline,
            "solve_ivp": baselines,
            "speedup_vs_solve_ivp_rk45": baselines["RK45"]["s_per_sim_s"] / (offline * 1e3),
            "speedup_vs_solve_ivp_dop853": baselines["DOP853"]["s_per_sim_s"] / (offline * 1e3)}


def startup_costs() -> dict:
    """Numba compile with a cold cache (fresh NUMBA_CACHE_DIR) and warm; assembly of the default model."""
    code = ("import time; t = time.perf_counter(); import numpy as np; from wing_sim.dynamics.simulator import Simulator; "
            "s = Simulator.from_params(dt_s=1e-3); t1 = time.perf_counter(); s.step(35.0, np.zeros(s.n_flaps)); "
            "print(t1 - t, time.perf_counter() - t1)")
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("cold_cache", "warm_cache"):
            res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
            build, first_step = (float(v) for v in res.stdout.split())
            out[label] = {"import_and_build_s": build, "first_step_s": first_step}
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.dynamics.kernel import FastRHS
    from wing_sim.wing import load_wing

    hale = load_wing("hale")
    start = time.perf_counter()
    model = build_model(hale, 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True)
    out["assembly_5x5_nonlinear_s"] = time.perf_counter() - start
    start = time.perf_counter()
    FastRHS(model)
    out["kernel_operands_s"] = time.perf_counter() - start
    return out


def flutter_cost(repeats: int = 5) -> dict:
    from wing_sim.analysis.flutter import flutter_analysis
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.wing import load_wing

    model = build_model(load_wing("hale"), 5, 5)
    runs, speed = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        speed = flutter_analysis(model, speeds_mps=range(5, 61, 5), tol_mps=0.01, track=False).flutter_speed_mps
        runs.append(time.perf_counter() - start)
    return {"flutter_speed_mps": speed, "tolerance_mps": 0.01, "median_s": statistics.median(runs), "max_s": max(runs)}


def sweep_throughput(points: int, duration_s: float) -> dict:
    """The sweep through the study runner on an embedded LocalCluster of 1 and 2 workers (start-up included)."""
    from wing_sim.studies.runner import run_study
    from wing_sim.studies.runs import simulate_run
    from wing_sim.studies.specs import expand_grid, simulate_base

    speeds = np.linspace(30.0, 41.5, points)
    specs = expand_grid(simulate_base("hale", duration_s=duration_s), [("airspeed_mps", speeds.tolist())])
    out = {"points": points, "duration_s": duration_s, "speeds_mps": speeds.tolist()}
    for jobs in (1, 2):
        result = run_study(simulate_run, specs, workers=jobs)
        out[f"jobs_{jobs}"] = {"wall_s": result.wall_s, "runs_per_s": points / result.wall_s,
                               "simulated_s_per_wall_s": sum(r["final_time_s"] for r in result.records) / result.wall_s}
    return out


def markdown(data: dict) -> str:
    rows = ["| aero | P=Q | nonlinear | U m/s | states | sub-steps | kernel us/tick | Simulator.step us | 60 s run us/tick | "
            "RT factor (kernel / Simulator / offline) | solve_ivp RK45 s per sim s | offline vs RK45 | vs DOP853 |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in data["steps"]:
        rows.append(f"| {r['aero']} | {r['P']} | {r['nonlinear']} | {r['airspeed_mps']:.0f} | {r['n_states']} | {r['substeps']} | "
                    f"{r['kernel_us_per_tick']:.1f} | {r['simulator_us_per_tick']:.1f} | {r['offline_us_per_tick']:.1f} | "
                    f"{r['real_time_factor_kernel']:.0f} / {r['real_time_factor_simulator']:.0f} / "
                    f"{r['real_time_factor_offline']:.0f} | {r['solve_ivp']['RK45']['s_per_sim_s']:.3f} | "
                    f"{r['speedup_vs_solve_ivp_rk45']:.1f}x | {r['speedup_vs_solve_ivp_dop853']:.1f}x |")
    s, f, w = data["startup"], data["flutter"], data["sweep"]
    rows += ["", f"Start-up: import + build default Simulator {s['cold_cache']['import_and_build_s']:.2f} s, first step "
             f"(numba compile, cold cache) {s['cold_cache']['first_step_s']:.2f} s; warm cache "
             f"{s['warm_cache']['import_and_build_s']:.2f} s + {s['warm_cache']['first_step_s'] * 1e3:.0f} ms. "
             f"Assembly 5+5 nonlinear {s['assembly_5x5_nonlinear_s'] * 1e3:.0f} ms, kernel operands "
             f"{s['kernel_operands_s'] * 1e3:.1f} ms.",
             f"Flutter speed (hale 5+5 Wagner, to {f['tolerance_mps']} m/s) after assembly: median "
             f"{f['median_s'] * 1e3:.1f} ms, max {f['max_s'] * 1e3:.1f} ms ({f['flutter_speed_mps']:.3f} m/s).",
             f"Sweep of {w['points']} x {w['duration_s']:.0f} s simulations: 1 process {w['jobs_1']['wall_s']:.1f} s "
             f"({w['jobs_1']['runs_per_s']:.2f} runs/s), 2 processes {w['jobs_2']['wall_s']:.1f} s "
             f"({w['jobs_2']['runs_per_s']:.2f} runs/s)."]
    return "\n".join(rows) + "\n"


COMPARED = ("kernel_us_per_tick", "simulator_us_per_tick", "offline_us_per_tick")


def compare(current: dict, earlier_path: Path, tolerance: float = 0.05) -> list[str]:
    """Print each config's kernel, Simulator.step and offline cost per tick against an earlier run.

    Returns the rows more than `tolerance` (5 %) slower than before (also marked in the table).
    """
    earlier = json.loads(earlier_path.read_text())
    old = {(r["aero"], r["P"], r["nonlinear"]): r for r in earlier.get("steps", [])}
    slower = []
    print("| aero | P=Q | nonlinear | " + " | ".join(f"{k} now / before (ratio)" for k in COMPARED) + " |")
    print("|---|---|---|" + "---|" * len(COMPARED))
    for r in current["steps"]:
        e = old.get((r["aero"], r["P"], r["nonlinear"]))
        if not e:
            continue
        cells = []
        for key in COMPARED:
            ratio = r[key] / e[key]
            flag = " SLOWER" if ratio > 1.0 + tolerance else ""
            if flag:
                slower.append(f"{r['aero']} P={r['P']} nonlinear={r['nonlinear']} {key}")
            cells.append(f"{r[key]:.2f} / {e[key]:.2f} ({ratio:.2f}){flag}")
        print(f"| {r['aero']} | {r['P']} | {r['nonlinear']} | " + " | ".join(cells) + " |")
    print(f"rows more than {tolerance:.0%} slower: {len(slower)}" + (": " + "; ".join(slower) if slower else ""))
    return slower


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer ticks, shorter sweep (a smoke run)")
    parser.add_argument("--compare", type=Path, help="an earlier results JSON to compare against")
    parser.add_argument("--steps-only", action="store_true",
                        help="only the per-tick rows (the ones --compare compares); writes performance_steps.json")
    args = parser.parse_args()
    if args.compare and not args.compare.is_file():
        parser.error(f"--compare: {args.compare} is not a file")
    earlier = args.compare.read_text() if args.compare else None
    ticks, baseline_s = (2000, 0.5) if args.quick else (20000, 2.0)
    offline_s = 10.0 if args.quick else 60.0
    data = {"steps": [step_costs(c, ticks, baseline_s, offline_s) for c in CONFIGS]}
    if not args.steps_only:
        data.update(startup=startup_costs(), flutter=flutter_cost(),
                    sweep=sweep_throughput(24 if not args.quick else 4, 60.0 if not args.quick else 5.0))
    name = "performance_quick" if args.quick else "performance_steps" if args.steps_only else "performance"
    path = write_result(name, data)
    if not args.steps_only:
        (RESULTS / f"{name}.md").write_text(markdown(data))
        print(markdown(data))
    print(f"written {path}")
    if earlier:
        tmp = Path(tempfile.mkstemp(suffix=".json")[1])
        tmp.write_text(earlier)
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            compare(data, tmp)
        print(out.getvalue(), end="")
        before = json.loads(earlier).get("machine", {})
        now = json.loads(path.read_text())["machine"]
        head = (f"# {name} against {args.compare}\n\nnow: commit {now.get('git_commit')}, {now['date_utc']}, load "
                f"{', '.join(f'{x:.2f}' for x in now['load_average'])}; before: commit {before.get('git_commit')}, "
                f"{before.get('date_utc')}, load {before.get('load_average')}. us per 1 ms tick, best of 3.\n\n")
        (RESULTS / f"{name}_compare.md").write_text(head + out.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())
