"""wing-sim sweep: RMS and Poincare-section peaks of the response against airspeed (bifurcation diagram).

Each airspeed is an independent run from rest with the same kick (`wing-sim simulate` semantics),
spread over the machine's cores with multiprocessing (--jobs). Per speed, on the settled final
window (last 25 %, >= 10 s): RMS of tip deflection (m) and twist (deg), the peak values of tip twist
and deflection (local maxima: the Poincare section d/dt = 0 plotted in the seed's Fig. 15 style),
amplitude, dominant frequency, decayed/LCO flags.
"""
from __future__ import annotations

import math
import os
import time

import numpy as np

from wing_sim.cli.common import (
    add_marching_arguments,
    add_model_arguments,
    check_model_options,
    many_modes,
    marching_limits,
    parse_range,
    print_json,
    progress,
    seconds_per_tick,
    warn_if_heavy,
)

__all__ = ["add_arguments", "run", "sweep_speeds"]


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    add_marching_arguments(parser, "simulated time per speed, s (default 60)")
    parser.add_argument("--speeds", default="30:42:0.5", help="airspeeds START:STOP:STEP (inclusive) or a,b,c, m/s")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes, >= 1 (default: all cores)")
    parser.add_argument("--plot", metavar="FILE.png", help="bifurcation diagram (twist peaks) and RMS against airspeed")


_MODELS: dict = {}


def _model(spec: dict):
    key = repr(sorted((k, spec[k]) for k in ("wing", "modes", "aero", "aero_options", "damping",
                                             "nonlinear_stiffness", "nonlinear_inertia")))
    model = _MODELS.get(key)
    if model is None:
        from wing_sim.dynamics.aeroelastic import build_model
        from wing_sim.wing import load_wing

        _MODELS.clear()
        model = _MODELS[key] = build_model(
            load_wing(spec["wing"]), spec["modes"][0], spec["modes"][1], aero_model=spec["aero"],
            nonlinear_stiffness=spec["nonlinear_stiffness"], nonlinear_inertia=spec["nonlinear_inertia"],
            damping_ratio=spec["damping"], **spec["aero_options"])
    return model


def run_speed(task: tuple[dict, float]) -> dict:
    """One airspeed of the sweep: simulate from rest + kick, analyse the settled window (plain dict)."""
    from wing_sim.analysis.lco import analyze
    from wing_sim.dynamics.simulator import simulate

    spec, speed = task
    from wing_sim.dynamics.simulator import ValidityLimits

    history = simulate(_model(spec), spec["duration_s"], speed, None, kick_tip_velocity_mps=spec["kick"],
                       dt_s=spec["dt_s"], sample_dt_s=spec["sample_dt_s"], min_substeps=spec["substeps"],
                       limits=ValidityLimits(math.radians(spec["max_twist_deg"]), spec["max_deflection"]))
    out = {"speed_mps": float(speed), "valid": history.valid, "reason": history.reason,
           "final_time_s": float(history.time_s[-1]), "wall_time_s": history.info["wall_time_s"]}
    if history.time_s.size < 16:
        return {**out, "rms_tip_deflection_m": math.nan, "rms_tip_twist_deg": math.nan, "peaks_tip_twist_deg": [],
                "peaks_tip_deflection_m": [], "amplitude_tip_twist_deg": math.nan, "frequency_hz": math.nan,
                "decayed": False, "lco": False, "period_multiplicity": None, "spectral_width_hz": math.nan}
    d = analyze(history.time_s, history.tip_deflection_m, window_fraction=spec["window"])
    w = analyze(history.time_s, history.tip_twist_rad, window_fraction=spec["window"])
    return {**out, "rms_tip_deflection_m": d.rms, "rms_tip_twist_deg": math.degrees(w.rms),
            "peaks_tip_twist_deg": np.degrees(w.peaks).tolist(), "peaks_tip_deflection_m": d.peaks.tolist(),
            "amplitude_tip_twist_deg": math.degrees(w.amplitude), "amplitude_tip_deflection_m": d.amplitude,
            "frequency_hz": w.frequency_hz, "decayed": bool(w.decayed and d.decayed),
            "lco": bool(history.valid and w.is_lco and d.is_lco), "period_multiplicity": w.period_multiplicity,
            "spectral_width_hz": w.spectral_width_hz, "window_s": list(w.window_s)}


def sweep_speeds(spec: dict, speeds, jobs: int = 0, on_done=None) -> list[dict]:
    """Run `run_speed` for every airspeed, over `jobs` processes (0: all cores); results in speed order.
    on_done(result), if given, is called as each run finishes (progress)."""
    speeds = [float(s) for s in speeds]
    jobs = jobs or os.cpu_count() or 1
    tasks = [(spec, s) for s in speeds]
    done = on_done or (lambda result: None)
    if jobs == 1 or len(speeds) == 1:
        return [_reported(run_speed(t), done) for t in tasks]
    import multiprocessing

    with multiprocessing.get_context("fork").Pool(min(jobs, len(speeds))) as pool:
        return [_reported(r, done) for r in pool.imap(run_speed, tasks, chunksize=1)]


def _reported(result: dict, done) -> dict:
    done(result)
    return result


def plot_sweep(results: list[dict], path: str, title: str) -> None:
    """Peaks of tip twist against airspeed (bifurcation diagram) above RMS of twist and deflection."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_p, ax_r) = plt.subplots(2, 1, sharex=True, figsize=(7, 7))
    for r in results:
        peaks = r["peaks_tip_twist_deg"]
        ax_p.plot(np.full(len(peaks), r["speed_mps"]), peaks, "k.", ms=2)
    speeds = [r["speed_mps"] for r in results]
    ax_r.plot(speeds, [r["rms_tip_twist_deg"] for r in results], "o-", label="tip twist (deg)")
    ax_r2 = ax_r.twinx()
    ax_r2.plot(speeds, [r["rms_tip_deflection_m"] for r in results], "s--", color="C1", label="tip deflection (m)")
    ax_r2.set_ylabel("RMS tip deflection (m)", color="C1")
    ax_p.set_ylabel("tip twist peaks (deg)")
    ax_r.set_ylabel("RMS tip twist (deg)", color="C0")
    ax_r.set_xlabel("airspeed (m/s)")
    ax_p.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args) -> int:
    from wing_sim.cli.common import aero_options
    from wing_sim.dynamics.aeroelastic import AERO_MODELS

    speeds = parse_range(args.speeds)
    if np.any(speeds < 0):
        raise ValueError(f"--speeds: airspeeds must be non-negative, got {args.speeds!r}")
    if args.jobs is not None and args.jobs < 1:
        raise ValueError(f"--jobs: at least 1 worker process, got {args.jobs} (leave it out for all cores)")
    if args.aero not in AERO_MODELS:
        raise ValueError(f"--aero: unknown model {args.aero!r}")
    check_model_options(args)
    p, q = args.modes
    from wing_sim.wing import load_wing

    load_wing(args.wing)  # fail here, with the key named, rather than in a worker
    marching_limits(args)
    spec = {"wing": args.wing, "modes": [p, q], "aero": args.aero, "aero_options": aero_options(args),
            "damping": args.damping, "nonlinear_stiffness": not args.no_nonlinear_stiffness,
            "nonlinear_inertia": not args.no_nonlinear_inertia, "duration_s": args.duration, "dt_s": args.dt,
            "sample_dt_s": args.sample_dt, "kick": args.kick, "window": args.window, "substeps": args.substeps,
            "max_twist_deg": args.max_twist_deg, "max_deflection": args.max_deflection}
    if many_modes(args):
        from wing_sim.cli.common import model_from_args

        tick_s = seconds_per_tick(model_from_args(args), args, float(speeds.max()))
        runs = math.ceil(len(speeds) / (args.jobs or os.cpu_count() or 1))
        warn_if_heavy(args, runs * tick_s * args.duration / args.dt, f"{len(speeds)} runs of {args.duration:g} s")
    start = time.perf_counter()
    with progress(args, total=len(speeds), desc="sweep", unit="run") as bar:
        results = sweep_speeds(spec, speeds, args.jobs or 0, on_done=lambda r: bar.update(1))
    elapsed = time.perf_counter() - start
    if args.plot:
        plot_sweep(results, args.plot, f"{args.wing} {args.aero} P={p} Q={q}, {args.duration:g} s runs")
    if args.json:
        keys = [k for k in results[0] if k != "speed_mps"]
        print_json({"speeds_mps": [r["speed_mps"] for r in results], **{k: [r.get(k) for r in results] for k in keys},
                    "modes": [p, q], "aero_model": args.aero, "duration_s": args.duration, "dt_s": args.dt,
                    "nonlinear_stiffness": spec["nonlinear_stiffness"], "nonlinear_inertia": spec["nonlinear_inertia"],
                    "wall_time_s": elapsed})
        return 0
    print(f"{args.wing}: {args.aero}, P={p} Q={q}, {len(speeds)} speeds x {args.duration:g} s in {elapsed:.1f} s")
    print("  speed m/s   RMS twist deg   RMS defl m   twist amp deg   freq Hz   peaks   state")
    for r in results:
        state = "LCO" if r["lco"] else ("decayed" if r["decayed"] else ("invalid" if not r["valid"] else "unsettled"))
        if r["lco"] and r["period_multiplicity"] != 1:
            state += f" (period {r['period_multiplicity']})" if r["period_multiplicity"] else " (not periodic)"
        print(f"  {r['speed_mps']:9.2f}   {r['rms_tip_twist_deg']:13.4f}   {r['rms_tip_deflection_m']:10.4f}   "
              f"{r.get('amplitude_tip_twist_deg', math.nan):13.4f}   {r['frequency_hz']:7.4f}   "
              f"{len(r['peaks_tip_twist_deg']):5d}   {state}")
    return 0
