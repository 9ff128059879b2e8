"""wing-sim sweep: RMS and Poincare-section peaks of the response against airspeed (bifurcation diagram).

Each airspeed is an independent run from rest with the same kick (`wing-sim simulate` semantics);
`--vary KEY=START:STOP:N` adds a wing-file key or model option as a further axis (full grid). The
runs go through the study runner (`wing_sim.studies`): an embedded dask LocalCluster by default,
`--scheduler tcp://HOST:PORT` for an existing cluster. Per run, on the settled final window (last
25 %, >= 10 s): RMS of tip deflection (m) and twist (deg), the peak values of tip twist and
deflection (local maxima: the Poincare section d/dt = 0 plotted in the seed's Fig. 15 style),
amplitude, dominant frequency, decayed/LCO flags; a run that left the model's validity range is
a failed run (its reason kept, its partial outputs too).
"""
from __future__ import annotations

import math
import os

import numpy as np

from wing_sim.cli.common import (
    add_marching_arguments,
    add_model_arguments,
    add_study_arguments,
    check_writable,
    many_modes,
    marching_limits,
    model_spec_from_args,
    parse_range,
    print_json,
    run_study_from_args,
    seconds_per_tick,
    vary_axes,
    warn_if_heavy,
)

__all__ = ["add_arguments", "run", "simulate_spec", "plot_sweep"]

VARY_OPTIONS = ("bending_modes", "torsion_modes", "kick_tip_velocity_mps", "states", "elements", "harmonics", "radial")


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    add_marching_arguments(parser, "simulated time per run, s (default 60)")
    parser.add_argument("--speeds", default="30:42:0.5", help="airspeeds START:STOP:STEP (inclusive) or a,b,c, m/s")
    parser.add_argument("--plot", metavar="FILE.png", help="bifurcation diagram (twist peaks) and RMS against airspeed")
    parser.add_argument("--bag", metavar="DIR", help="also write each run's rosbag2 (MCAP) bag, as node + recorder would, "
                        "into DIR/runNNN_<speed>mps (wing_sim.bags.writer; in this process, after the study)")
    add_study_arguments(parser, "also sweep")


def simulate_spec(args) -> dict:
    """The base run spec of the marching options (airspeed set per run)."""
    from wing_sim.studies.specs import simulate_base

    marching_limits(args)
    model = model_spec_from_args(args)
    return simulate_base(model.pop("wing"), **model, duration_s=args.duration, dt_s=args.dt,
                         sample_dt_s=args.sample_dt, substeps=args.substeps, kick_tip_velocity_mps=args.kick,
                         window_fraction=args.window, max_twist_deg=args.max_twist_deg,
                         max_deflection_fraction=args.max_deflection)


def _is_valid(r: dict) -> bool:
    return bool(r.get("valid", False)) and "rms_tip_twist_deg" in r


def plot_sweep(results: list[dict], path: str, title: str, groups: list[str] | None = None) -> None:
    """Peaks of tip twist against airspeed (bifurcation diagram) above RMS of twist and deflection.

    groups: one label per result (the --vary values); results sharing a label form one curve. Runs
    that left the model's validity range (stopped early) are drawn apart, as red crosses at their
    last peaks and grey RMS markers, and kept out of the curves: they are not model results.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = groups or [""] * len(results)
    fig, (ax_p, ax_r) = plt.subplots(2, 1, sharex=True, figsize=(8, 7.5))
    ax_r2 = ax_r.twinx()
    for k, label in enumerate(dict.fromkeys(groups)):
        rows = [r for r, g in zip(results, groups) if g == label]
        color = f"C{k % 10}" if label else "k"
        for r in rows:
            peaks = r.get("peaks_tip_twist_deg") or []
            if _is_valid(r):
                ax_p.plot(np.full(len(peaks), r["speed_mps"]), peaks, ".", color=color, ms=3)
        valid = [r for r in rows if _is_valid(r)]
        speeds = [r["speed_mps"] for r in valid]
        ax_r.plot(speeds, [r["rms_tip_twist_deg"] for r in valid], "o-", color=f"C{k % 10}",
                  label=label or "RMS tip twist (deg)")
        ax_r2.plot(speeds, [r["rms_tip_deflection_m"] for r in valid], "s--", color=f"C{k % 10}",
                   alpha=0.6 if label else 1.0, label=None if label else "RMS tip deflection (m)")
    invalid = [r for r in results if not _is_valid(r)]
    if invalid:
        reason = next((r.get("reason") for r in invalid if r.get("reason")), "")
        for i, r in enumerate(invalid):
            peaks = r.get("peaks_tip_twist_deg") or []
            ax_p.plot(np.full(len(peaks), r["speed_mps"]), peaks, "x", color="r", ms=5, mew=1.2,
                      label="run left the validity range (not a model result)" if i == 0 else None)
            ax_p.axvspan(r["speed_mps"] - 0.2, r["speed_mps"] + 0.2, color="r", alpha=0.08, lw=0)
            ax_r.plot([r["speed_mps"]], [r.get("rms_tip_twist_deg", math.nan)], "x", color="0.5", ms=6,
                      label="left the validity range" if i == 0 else None)
        ax_p.legend(fontsize=7, loc="upper left", title=("stopped: " + reason.split(" at t =")[0]) if reason else None,
                    title_fontsize=6)
    ax_r2.set_ylabel("RMS tip deflection (m), dashed")
    ax_p.set_ylabel("tip twist peaks (deg)")
    ax_p.set_xlabel("airspeed (m/s)")
    ax_p.tick_params(labelbottom=True)
    ax_r.set_ylabel("RMS tip twist (deg), solid")
    ax_r.set_xlabel("airspeed (m/s)")
    lines = ax_r.get_legend_handles_labels()
    lines2 = ax_r2.get_legend_handles_labels()
    ax_r.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=7, loc="upper left")
    for ax in (ax_p, ax_r):
        ax.grid(alpha=0.3)
    ax_p.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _no_frequency_when_decayed(results: list[dict]) -> None:
    """A decayed run has no oscillation left to have a frequency: its spectral peak (e.g. 0.06 Hz of
    the decay's tail) is dropped (None in JSON, '-' in the table)."""
    for r in results:
        if r.get("decayed") and not r.get("lco"):
            r["frequency_hz"] = None


def _write_bags(directory: str, specs: list[dict], results: list[dict]) -> None:
    """The bag of every run (same model, airspeed, kick, duration and step; stepped like the node by
    wing_sim.bags.writer.run_to_bag); its path goes into the run's record as "bag"."""
    from pathlib import Path

    from wing_sim.bags.writer import RunInputs, run_to_bag
    from wing_sim.dynamics.simulator import Simulator, ValidityLimits
    from wing_sim.studies.runs import model_of

    out = Path(directory)
    if out.exists():
        raise ValueError(f"--bag: {out} exists already (bags are never overwritten)")
    out.mkdir(parents=True)
    for r in results:
        spec = specs[r["index"]]
        limits = ValidityLimits(math.radians(spec["max_twist_deg"]), spec["max_deflection_fraction"])
        sim = Simulator(model_of(spec), dt_s=spec["dt_s"], limits=limits, min_substeps=spec["substeps"])
        speed, kick = float(spec["airspeed_mps"]), float(spec["kick_tip_velocity_mps"])
        path = out / f"run{r['index']:03d}_{speed:.2f}mps"
        inputs = RunInputs(lambda t, u=speed: u, kicks=((0.0, kick),) if kick else (), steady=True)
        run_to_bag(path, sim, spec["duration_s"], inputs,
                   parameters={"bending_modes": spec["bending_modes"], "torsion_modes": spec["torsion_modes"],
                               "aero_model": spec["aero_model"], "rate_hz": round(1.0 / spec["dt_s"]),
                               "real_time_factor": 0.0})
        r["bag"] = str(path)


def run(args) -> int:
    from wing_sim.studies.runs import simulate_run
    from wing_sim.studies.specs import expand_grid, get_input

    speeds = parse_range(args.speeds)
    if np.any(speeds < 0):
        raise ValueError(f"--speeds: airspeeds must be non-negative, got {args.speeds!r}")
    base = simulate_spec(args)
    axes = vary_axes(args, base, VARY_OPTIONS)
    specs = expand_grid(base, axes + [("airspeed_mps", speeds.tolist())])
    check_writable(args.plot, "--plot")
    if args.bag and os.path.exists(args.bag):
        raise ValueError(f"--bag: {args.bag} exists already (bags are never overwritten)")
    if many_modes(args):
        from wing_sim.cli.common import model_from_args

        tick_s = seconds_per_tick(model_from_args(args), args, float(speeds.max()))
        runs = math.ceil(len(specs) / (args.jobs or os.cpu_count() or 1))
        warn_if_heavy(args, runs * tick_s * args.duration / args.dt, f"{len(specs)} runs of {args.duration:g} s")
    result = run_study_from_args(args, simulate_run, specs, "sweep")
    if result is None:
        return 130
    results, keys = result.records, [k for k, _ in axes]
    for r in results:  # a run that raised has no outputs, its airspeed is still its input's
        r.setdefault("speed_mps", specs[r["index"]]["airspeed_mps"])
    _no_frequency_when_decayed(results)
    if args.bag:
        _write_bags(args.bag, specs, results)
    varied = {k: [get_input(specs[r["index"]], k) for r in results] for k in keys}
    groups = [", ".join(f"{k}={varied[k][i]:g}" for k in keys) for i in range(len(results))]
    p, q = args.modes
    if args.plot:
        plot_sweep(results, args.plot, f"{args.wing} {args.aero} P={p} Q={q}, {args.duration:g} s runs", groups)
    if args.json:
        names = list(dict.fromkeys(k for r in results for k in r if k not in ("speed_mps", "index")))
        print_json({"speeds_mps": [r["speed_mps"] for r in results], **varied,
                    **{k: [r.get(k) for r in results] for k in names}, "modes": [p, q], "aero_model": args.aero,
                    "duration_s": args.duration, "dt_s": args.dt, "nonlinear_stiffness": base["nonlinear_stiffness"],
                    "nonlinear_inertia": base["nonlinear_inertia"], "runs": result.n_runs, "workers": result.workers,
                    "wall_time_s": result.wall_s})
        return 0
    _print_table(args, results, groups, result)
    return 0


def _print_table(args, results, groups, result) -> None:
    p, q = args.modes
    print(f"{args.wing}: {args.aero}, P={p} Q={q}, {result.n_runs} runs x {args.duration:g} s in {result.wall_s:.1f} s "
          f"({result.workers} worker{'s' if result.workers != 1 else ''}, {result.where})")
    print("  speed m/s   RMS twist deg   RMS defl m   twist amp deg   freq Hz   peaks   state")
    for r, group in zip(results, groups):
        if group and (r is results[0] or group != groups[results.index(r) - 1]):
            print(f"  {group}")
        if "rms_tip_twist_deg" not in r:  # the run raised: no outputs
            print(f"  {r.get('speed_mps', math.nan):9.2f}   failed: {r['reason']}")
            continue
        state = "LCO" if r["lco"] else ("decayed" if r["decayed"] else ("invalid" if not r["valid"] else "unsettled"))
        if r["lco"] and r["period_multiplicity"] != 1:
            state += f" (period {r['period_multiplicity']})" if r["period_multiplicity"] else " (not periodic)"
        print(f"  {r['speed_mps']:9.2f}   {r['rms_tip_twist_deg']:13.4f}   {r['rms_tip_deflection_m']:10.4f}   "
              f"{r.get('amplitude_tip_twist_deg', math.nan):13.4f}   {_frequency(r):>7}   "
              f"{len(r['peaks_tip_twist_deg']):5d}   {state}")


def _frequency(r: dict) -> str:
    f = r.get("frequency_hz")
    return "-" if f is None or not math.isfinite(f) else f"{f:.4f}"
