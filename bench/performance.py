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

How the per-tick rows are measured (their noise on this shared 2-core VM was +-10 % for one best-of-3
wall-clock figure, more than the 5 % a comparison asks for): worker processes, one per measured tree,
pinned to one CPU (os.sched_setaffinity) with 1 BLAS/OpenMP/numba thread, measure thread CPU time
(time.thread_time) with the garbage collector off; the trees take turns batch by batch; every round
starts fresh workers (a process's memory layout is one draw); a row's figure is its least CPU time per
tick over all batches and rounds. `--self-check` measures this tree twice that way: the ratios are the
bench's resolution (bench/results/performance_self_agreement.md).

Writes bench/results/performance.json and .md; `--compare FILE` prints this run against an earlier one and
writes it to <name>_compare.md; `--steps-only` measures only the per-tick rows (performance_steps.json).
`--ab TREE --ab-commit HASH` measures another tree's library (e.g. `git archive HASH | tar -x -C TREE`,
flat pre-issue-13 layouts included) interleaved with this one: TREE's rows are written as the baseline
(bench/results/performance_baseline.json) and this tree is compared against them (performance_steps_ab.json, .md).
Run: .venv/bin/python bench/performance.py   (about 5 min on 2 cores; --quick for a shorter run)
"""
from __future__ import annotations

import argparse
import gc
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


def _library():
    """The measured library's entry points, in the package layout of the tree on sys.path (this one, or an
    earlier commit's flat layout: `--tree`), so that one set of measuring functions drives either."""
    from wing_sim.wing import load_wing

    try:
        from wing_sim.dynamics.aeroelastic import build_model
        from wing_sim.dynamics.kernel import FastRHS
        from wing_sim.dynamics.runs import simulate
        from wing_sim.dynamics.simulator import Simulator
    except ImportError:  # before issue 13's package tree (e.g. 5ed2481)
        from wing_sim.aeroelastic import build_model
        from wing_sim.fast_rhs import FastRHS
        from wing_sim.simulator import Simulator, simulate
    return {"load_wing": load_wing, "build_model": build_model, "FastRHS": FastRHS, "Simulator": Simulator,
            "simulate": simulate}


def _model(p: int, nonlinear: bool, aero: str):
    lib = _library()
    return lib["build_model"](lib["load_wing"]("hale"), p, p, aero_model=aero, nonlinear_stiffness=nonlinear,
                              nonlinear_inertia=nonlinear, **AERO_OPTIONS[aero])


def _per_call(fn, n: int) -> tuple[float, float]:
    """(thread CPU s, wall s) per call of fn() over one batch of n calls, the garbage collector off
    (CPU time leaves out the time other processes held this CPU)."""
    gc.disable()
    try:
        w0, c0 = time.perf_counter(), time.thread_time()
        for _ in range(n):
            fn()
        c1, w1 = time.thread_time(), time.perf_counter()
    finally:
        gc.enable()
    return (c1 - c0) / n, (w1 - w0) / n


class _Case:
    """One configuration's model, kernel and Simulator in a worker, built once per worker.

    Nonlinear models at 35 m/s (in their LCO), linear ones at 30 m/s (below flutter: above it they
    grow without bound and leave the validity range, which would stop the runs).
    """

    def __init__(self, config):
        lib = _library()
        self.lib, self.config = lib, config
        p, nonlinear, aero = config
        self.model = _model(*config)
        self.U = 35.0 if nonlinear else 30.0
        self.sim = lib["Simulator"](self.model, dt_s=1e-3)
        self.substeps = self.sim.substeps
        self.fast = lib["FastRHS"](self.model)
        self.x = np.zeros(self.model.n_states)
        self.x[0] = 0.05  # a small bending deflection: the LCO grows from it at 35 m/s
        self.u = np.zeros(self.fast.n_inputs)
        self.fast.step(self.x, self.U, self.u, 1e-3, self.substeps)  # loads the compiled code
        self.sim.kick(0.5)
        self.cmd = np.zeros(self.sim.n_flaps)
        self.sim.step(self.U, self.cmd)

    def info(self, _=None) -> dict:
        return {"n_states": int(self.model.n_states), "substeps": int(self.substeps)}

    def kernel(self, ticks: int) -> tuple[float, float]:
        fast, x, U, u, k = self.fast, self.x, self.U, self.u, self.substeps
        return _per_call(lambda: fast.step(x, U, u, 1e-3, k), ticks)

    def simulator(self, ticks: int) -> tuple[float, float]:
        sim, U, cmd = self.sim, self.U, self.cmd
        out = _per_call(lambda: sim.step(U, cmd), ticks)
        assert sim.valid, f"{self.config}: left the validity range ({sim.reason})"
        return out

    def offline(self, offline_s: float) -> tuple[float, float]:
        """A 60 s (offline_s) `simulate()` from scratch, Simulator construction included, per 1 ms tick."""
        ticks = round(offline_s / 1e-3)
        w0, c0 = time.perf_counter(), time.thread_time()
        history = self.lib["simulate"](self.model, offline_s, self.U, sample_dt_s=0.005)
        c1, w1 = time.thread_time(), time.perf_counter()
        assert history.valid, f"{self.config}: left the validity range ({history.reason})"
        return (c1 - c0) / ticks, (w1 - w0) / ticks

    def solve_ivp(self, baseline_s: float) -> dict:
        """scipy's solve_ivp (RK45 rtol 1e-6, DOP853 rtol 1e-9) on the same compiled right-hand side, s per simulated s."""
        from scipy.integrate import solve_ivp

        fast, U, u = self.fast, self.U, self.u
        x0 = np.zeros(self.model.n_states)
        x0[0] = 0.05
        out = {}
        for method, rtol in (("RK45", 1e-6), ("DOP853", 1e-9)):
            start = time.perf_counter()
            sol = solve_ivp(lambda t, y: fast.derivative(y, U, u), (0.0, baseline_s), x0, method=method, rtol=rtol,
                            atol=rtol * 1e-3)
            out[method] = {"s_per_sim_s": (time.perf_counter() - start) / baseline_s, "rtol": rtol,
                           "rhs_evaluations": int(sol.nfev), "ok": bool(sol.success)}
        return out


def _worker() -> int:
    """`--worker`: pin to the CPU given, build every configuration, then answer JSON requests on stdin
    ({"config": [P, nonlinear, aero], "what": "kernel" | "simulator" | "offline" | "solve_ivp", "arg": n})."""
    import wing_sim

    cpu = int(os.environ["WING_SIM_BENCH_CPU"])
    os.sched_setaffinity(0, {cpu})
    cases = {tuple(c): _Case(c) for c in CONFIGS}
    print(json.dumps({"ready": True, "wing_sim": str(Path(wing_sim.__file__).parent), "cpu": cpu}), flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        p, nonlinear, aero = req["config"]
        result = getattr(cases[(p, nonlinear, aero)], req["what"])(req["arg"])
        print(json.dumps({"result": result}), flush=True)
    return 0


THREAD_ENV = {name: "1" for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")}


class _WorkerProcess:
    """A `--worker` subprocess measuring the library of `tree` (None: this tree), pinned to `cpu`."""

    def __init__(self, tree: Path | None, cpu: int):
        env = {**os.environ, **THREAD_ENV, "WING_SIM_BENCH_CPU": str(cpu)}
        if tree is not None:
            env["PYTHONPATH"] = os.pathsep.join([str(tree)] + [v for v in [os.environ.get("PYTHONPATH")] if v])
        self.proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--worker"], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        hello = json.loads(self.proc.stdout.readline() or "{}")
        if not hello.get("ready"):
            raise RuntimeError(f"benchmark worker for {tree or 'this tree'} did not start")
        self.library_path = hello["wing_sim"]

    def ask(self, config, what: str, arg):
        self.proc.stdin.write(json.dumps({"config": list(config), "what": what, "arg": arg}) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"benchmark worker died measuring {what} of {config}")
        return json.loads(line)["result"]

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=60)


MEASURED = ("kernel", "simulator", "offline")


def measure_trees(trees: dict, rounds: int, ticks: int, batches: int, offline_s: float, baseline_s: float | None,
                  cpu: int) -> dict:
    """Per-tick rows of every tree in `trees` ({label: path or None}), interleaved.

    Each round starts fresh worker processes (one per tree, all pinned to `cpu`, one measuring at a
    time: a process's memory layout is one draw, so every round draws again). Per configuration the
    trees take turns batch by batch (`batches` batches of `ticks` kernel steps, then of Simulator.steps;
    then one offline run each), the order alternating from one batch, configuration and round to the
    next, so that a drift of the machine (or being second) reaches every tree alike. A row's figure is
    the least thread CPU time per tick over all its batches (offline: over the rounds); every sample is
    kept, with the wall-clock least.
    """
    samples = {label: {c: {w: [] for w in MEASURED} for c in CONFIGS} for label in trees}
    ivp, info, paths = {}, {}, {}
    labels = list(trees)
    for r in range(rounds):
        workers = {label: _WorkerProcess(trees[label], cpu) for label in labels}
        try:
            paths = {label: w.library_path for label, w in workers.items()}
            for i, config in enumerate(CONFIGS):
                for what in MEASURED:
                    turns = 1 if what == "offline" else batches
                    for j in range(turns):
                        for label in (labels if (r + i + j) % 2 == 0 else labels[::-1]):
                            arg = offline_s if what == "offline" else ticks
                            samples[label][config][what].append(workers[label].ask(config, what, arg))
                if r == 0:
                    for label in labels:
                        info[(label, config)] = workers[label].ask(config, "info", None)
                        if baseline_s:
                            ivp[(label, config)] = workers[label].ask(config, "solve_ivp", baseline_s)
        finally:
            for w in workers.values():
                w.close()
    out = {}
    for label in labels:
        rows = []
        for config in CONFIGS:
            p, nonlinear, aero = config
            row = {"P": p, "Q": p, "nonlinear": nonlinear, "aero": aero, "airspeed_mps": 35.0 if nonlinear else 30.0,
                   **info[(label, config)]}
            for what in MEASURED:
                cpu_s = [c for c, _ in samples[label][config][what]]
                row[f"{what}_us_per_tick"] = min(cpu_s) * 1e6
                row[f"{what}_wall_us_per_tick"] = min(w for _, w in samples[label][config][what]) * 1e6
                row[f"{what}_samples_us"] = [round(c * 1e6, 4) for c in cpu_s]
            for what in MEASURED:
                row[f"real_time_factor_{what}"] = 1e3 / row[f"{what}_us_per_tick"]
            if (label, config) in ivp:
                b = row["solve_ivp"] = ivp[(label, config)]
                row["speedup_vs_solve_ivp_rk45"] = b["RK45"]["s_per_sim_s"] / (row["offline_us_per_tick"] * 1e-3)
                row["speedup_vs_solve_ivp_dop853"] = b["DOP853"]["s_per_sim_s"] / (row["offline_us_per_tick"] * 1e-3)
            rows.append(row)
        out[label] = {"steps": rows, "library": paths[label]}
    return out


def paired_ratios(current: list[dict], earlier: list[dict]) -> dict:
    """For rows measured interleaved in one run: per (aero, P, nonlinear, row) the median over the
    sample pairs (taken seconds apart) of current / earlier, a drift-cancelling second estimate."""
    old = {_key(r): r for r in earlier}
    out = {}
    for r in current:
        e = old[_key(r)]
        for what in MEASURED:
            a, b = np.array(r[f"{what}_samples_us"]), np.array(e[f"{what}_samples_us"])
            out[(*_key(r), f"{what}_us_per_tick")] = float(np.median(a / b))
    return out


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


def _key(row) -> tuple:
    return row["aero"], row["P"], row["nonlinear"]


def compare_rows(current: list[dict], earlier: list[dict], tolerance: float = 0.05,
                 paired: dict | None = None) -> tuple[list[str], list[str]]:
    """Markdown table of each config's kernel, Simulator.step and offline cost per tick now against
    earlier, and the rows more than `tolerance` (5 %) slower (also marked SLOWER in the table).
    paired: `paired_ratios` of an interleaved run, shown beside each ratio."""
    old = {_key(r): r for r in earlier}
    slower = []
    lines = ["| aero | P=Q | nonlinear | " + " | ".join(f"{k} now / before (ratio)" for k in COMPARED) + " |",
             "|---|---|---|" + "---|" * len(COMPARED)]
    for r in current:
        e = old.get(_key(r))
        if not e:
            continue
        cells = []
        for key in COMPARED:
            ratio = r[key] / e[key]
            flag = " SLOWER" if ratio > 1.0 + tolerance else ""
            if flag:
                slower.append(f"{r['aero']} P={r['P']} nonlinear={r['nonlinear']} {key} ({ratio:.3f})")
            pair = f", paired {paired[(*_key(r), key)]:.3f}" if paired else ""
            cells.append(f"{r[key]:.2f} / {e[key]:.2f} ({ratio:.3f}{pair}){flag}")
        lines.append(f"| {r['aero']} | {r['P']} | {r['nonlinear']} | " + " | ".join(cells) + " |")
    lines.append(f"rows more than {tolerance:.0%} slower: {len(slower)}" + (": " + "; ".join(slower) if slower else ""))
    return lines, slower


def ratio_summary(current: list[dict], earlier: list[dict], paired: dict | None = None) -> str:
    """The ratios now / before of every compared cell: least, median, largest, and how many within 2 % and 5 %
    (for the ratios of the least figures; with `paired`, also for the paired medians)."""
    old = {_key(r): r for r in earlier}
    ratios = np.array([r[k] / old[_key(r)][k] for r in current if _key(r) in old for k in COMPARED])
    text = _summary("ratio of the least figures", ratios)
    if paired:
        text += "\n\n" + _summary("paired median ratio", np.array(list(paired.values())))
    return text


def _summary(what: str, ratios: np.ndarray) -> str:
    dev = np.abs(ratios - 1.0)
    return (f"{what}, {ratios.size} cells: min {ratios.min():.3f}, median {np.median(ratios):.3f}, max {ratios.max():.3f}; "
            f"|ratio - 1| median {np.median(dev):.3f}, max {dev.max():.3f}; within 2 %: {int((dev <= 0.02).sum())}, "
            f"within 5 %: {int((dev <= 0.05).sum())}")


def compare(current: dict, earlier_path: Path, tolerance: float = 0.05) -> list[str]:
    """Print the comparison of `current` with the results JSON at earlier_path; return the slower rows."""
    earlier = json.loads(earlier_path.read_text())
    lines, slower = compare_rows(current["steps"], earlier.get("steps", []), tolerance)
    print("\n".join(lines))
    return slower


def _method(rounds: int, ticks: int, batches: int, offline_s: float, cpu: int) -> dict:
    return {"clock": "thread CPU time (time.thread_time); wall-clock figures in *_wall_us_per_tick",
            "rounds": rounds, "ticks_per_batch": ticks, "batches_per_round": batches, "offline_run_s": offline_s,
            "estimator": "least over all batches of all rounds (each round: fresh worker processes; offline: one "
                         "run per round), trees taking turns batch by batch, the order alternated",
            "pinned_cpu": cpu, "threads": THREAD_ENV, "gc": "off while timing kernel and Simulator.step"}


def _header(title: str, data: dict, earlier: dict, earlier_name: str) -> str:
    now, before = data["machine"], earlier.get("machine", {})
    m = earlier.get("method", {})
    same = m.get("clock") == data["method"]["clock"]
    return (f"# {title}\n\nnow: commit {now.get('git_commit')} ({data.get('library')}), {data['window_utc']}, load "
            f"{data['load_start']} -> {data['load_end']}; before ({earlier_name}): commit "
            f"{earlier.get('measured_commit', before.get('git_commit'))}, {earlier.get('window_utc', before.get('date_utc'))}, "
            f"load {earlier.get('load_start', before.get('load_average'))}. us per 1 ms tick, "
            f"{data['method']['clock'].split(';')[0]}, least of {data['method']['rounds']} rounds."
            + ("" if same else " The earlier file used another clock or estimator (best of 3, wall): the ratios mix methods.")
            + "\n\n")


def _load() -> str:
    return ", ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer ticks and rounds, shorter sweep (a smoke run)")
    parser.add_argument("--compare", type=Path, help="an earlier results JSON to compare against")
    parser.add_argument("--steps-only", action="store_true",
                        help="only the per-tick rows (the ones --compare compares); writes performance_steps.json")
    parser.add_argument("--rounds", type=int, help="rounds of fresh worker processes (default 6, --quick 2; even: each tree goes first as often)")
    parser.add_argument("--cpu", type=int, help="the CPU the workers are pinned to (default: the last one allowed)")
    parser.add_argument("--ab", type=Path, metavar="TREE",
                        help="also measure the library in TREE (e.g. `git archive` of an earlier commit), interleaved "
                             "with this tree; TREE's rows go to --ab-out and this tree is compared against them")
    parser.add_argument("--ab-commit", help="the commit TREE holds (recorded with its rows)")
    parser.add_argument("--ab-out", type=Path, default=RESULTS / "performance_baseline.json",
                        help="where TREE's rows go (default bench/results/performance_baseline.json)")
    parser.add_argument("--note", default="", help="why this run was made (recorded with the rows)")
    parser.add_argument("--self-check", action="store_true",
                        help="measure this tree twice, interleaved: the ratios are the bench's resolution")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        return _worker()
    if args.compare and not args.compare.is_file():
        parser.error(f"--compare: {args.compare} is not a file")
    if args.ab and not (args.ab / "wing_sim" / "__init__.py").is_file():
        parser.error(f"--ab: {args.ab} holds no wing_sim package")
    if (args.ab or args.self_check) and not args.steps_only:
        parser.error("--ab / --self-check: measure the per-tick rows only (add --steps-only)")
    if args.rounds is not None and args.rounds < 1:
        parser.error(f"--rounds: must be at least 1, got {args.rounds}")
    earlier = json.loads(args.compare.read_text()) if args.compare else None
    ticks, batches, baseline_s = (500, 4, 0.5) if args.quick else (1000, 8, 2.0)
    offline_s = 10.0 if args.quick else 60.0
    rounds = args.rounds or (2 if args.quick else 6)
    cpu = args.cpu if args.cpu is not None else max(os.sched_getaffinity(0))
    trees = {"this": None}
    if args.ab:
        trees = {"ab": args.ab.resolve(), "this": None}
    elif args.self_check:
        trees = {"this": None, "this_again": None}
    load_start, t0 = _load(), time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    measured = measure_trees(trees, rounds, ticks, batches, offline_s, None if args.steps_only else baseline_s, cpu)
    window = f"{t0} - {time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}"
    common = {"method": _method(rounds, ticks, batches, offline_s, cpu), "window_utc": window, "load_start": load_start,
              "load_end": _load(), "note": args.note}
    data = {**common, **measured["this"]}
    if not args.steps_only:
        data.update(startup=startup_costs(), flutter=flutter_cost(),
                    sweep=sweep_throughput(24 if not args.quick else 4, 60.0 if not args.quick else 5.0))
    name = "performance_quick" if args.quick else "performance_steps" if args.steps_only else "performance"
    if args.self_check:
        name = "performance_self_agreement"
    elif args.ab:
        name = f"{name}_ab"  # this tree's rows of the interleaved run, beside the baseline
    path = write_result(name, data)
    if not args.steps_only:
        (RESULTS / f"{name}.md").write_text(markdown(data))
        print(markdown(data))
    print(f"written {path}")
    reports = []
    if args.self_check:
        again = measured["this_again"]["steps"]
        data["again"] = again
        path.write_text(json.dumps({**json.loads(path.read_text()), "again": again}, indent=2) + "\n")
        paired = paired_ratios(again, data["steps"])
        lines, _ = compare_rows(again, data["steps"], paired=paired)
        reports.append((name, "Self-agreement: this tree measured twice, interleaved (second / first)",
                        "the first worker", data, lines, ratio_summary(again, data["steps"], paired)))
    if args.ab:
        base = {**common, "measured_commit": args.ab_commit, **measured["ab"]}
        args.ab_out.parent.mkdir(parents=True, exist_ok=True)
        machine = json.loads(path.read_text())["machine"]
        machine = {**machine, "git_commit": args.ab_commit, "bench_commit": machine.get("git_commit"),
                   "measured_tree": str(args.ab)}
        args.ab_out.write_text(json.dumps({"machine": machine, **base}, indent=2, default=float) + "\n")
        print(f"written {args.ab_out} (the rows of {args.ab}, commit {args.ab_commit})")
        paired = paired_ratios(data["steps"], base["steps"])
        lines, _ = compare_rows(data["steps"], base["steps"], paired=paired)
        reports.append((name, f"This tree against {args.ab_commit or args.ab}, interleaved in one run",
                        f"tree {args.ab}", base, lines, ratio_summary(data["steps"], base["steps"], paired)))
    if earlier:
        lines, _ = compare_rows(data["steps"], earlier.get("steps", []))
        reports.append((f"{name}_compare", f"{name} against {args.compare}", str(args.compare), earlier, lines,
                        ratio_summary(data["steps"], earlier.get("steps", []))))
    saved = json.loads(path.read_text())
    for stem, title, before_label, before, lines, summary in reports:
        text = _header(title, {**saved, **common}, before, before_label) + "\n".join(lines) + "\n\n" + summary + "\n"
        (RESULTS / f"{stem}.md").write_text(text)
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
