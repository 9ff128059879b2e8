"""wing-sim monte-carlo: peak and RMS loads of the wing in seeded continuous turbulence, over many seeds.

Run i flies --duration s at --speed in the --turbulence case with seed = (the case's seed) + i, from
rest (no kick unless --kick), through the study runner (embedded dask LocalCluster, or --scheduler).
Per run, over t >= --settle: peak |y| and RMS of the root bending moment (N m), tip deflection (m) and
tip twist (deg) (`wing_sim.studies.runs.turbulence_run`). Over the runs: means with Student-t
intervals, the 50/95/99 % quantiles of the peaks with order-statistic intervals, and the exceedance
curve P(peak > level) with Clopper-Pearson bounds (`wing_sim.studies.statistics`); next to them the
RMS of the linear wing from the Lyapunov covariance (`analysis.gust_response.lyapunov_rms`), which
the nonlinear runs approach as the turbulence gets lighter. A run that leaves the model's validity
range is a failed run and is left out of the statistics (the count is reported).
"""
from __future__ import annotations

import math

from wing_sim.cli.common import (
    add_marching_arguments,
    add_model_arguments,
    add_study_arguments,
    check_writable,
    marching_limits,
    print_json,
    run_study_from_args,
)

__all__ = ["add_arguments", "run", "plot_exceedance"]

LABELS = {"root_bending_moment_nm": "root bending moment (N m)", "tip_deflection_m": "tip deflection (m)",
          "tip_twist_deg": "tip twist (deg)"}


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    add_marching_arguments(parser, "simulated time per run, s (default 60)")
    parser.set_defaults(kick=0.0)
    parser.add_argument("--speed", type=float, default=25.0, help="airspeed, m/s (default 25)")
    parser.add_argument("--turbulence", default="dryden:sigma=1,length=533.4,seed=0",
                        metavar="dryden|von_karman:sigma=M/S,length=M,seed=N",
                        help="the turbulence case; run i takes seed N + i (default dryden:sigma=1,length=533.4,seed=0)")
    parser.add_argument("--seeds", type=int, default=100, help="number of runs (seeds), >= 2 (default 100)")
    parser.add_argument("--settle", type=float, default=5.0, help="statistics over t >= this, s (default 5)")
    parser.add_argument("--confidence", type=float, default=0.95, help="of the intervals (default 0.95)")
    parser.add_argument("--plot", metavar="FILE.png", help="exceedance curves of the peaks, with their bounds")
    add_study_arguments(parser, None)


def _specs(args) -> list[dict]:
    from dataclasses import asdict

    from wing_sim.cli.common import model_spec_from_args
    from wing_sim.disturbances.turbulence import parse_turbulence
    from wing_sim.studies.specs import simulate_base

    case = parse_turbulence(args.turbulence)
    if args.seeds < 2:
        raise ValueError(f"--seeds: at least 2 runs, got {args.seeds}")
    if not (math.isfinite(args.speed) and args.speed > 0):
        raise ValueError(f"--speed: a positive airspeed in m/s, got {args.speed!r}")
    if not 0 <= args.settle < args.duration:
        raise ValueError(f"--settle: in [0, --duration), got {args.settle!r}")
    if not 0 < args.confidence < 1:
        raise ValueError(f"--confidence: in (0, 1), got {args.confidence!r}")
    marching_limits(args)
    model = model_spec_from_args(args)
    base = simulate_base(model.pop("wing"), **model, duration_s=args.duration, dt_s=args.dt, sample_dt_s=args.sample_dt,
                         substeps=args.substeps, kick_tip_velocity_mps=args.kick, window_fraction=args.window,
                         max_twist_deg=args.max_twist_deg, max_deflection_fraction=args.max_deflection,
                         airspeed_mps=args.speed)
    return [{**base, "settle_s": args.settle, "turbulence": {**asdict(case), "seed": case.seed + i}}
            for i in range(args.seeds)]


def statistics(records: list[dict], confidence: float) -> dict:
    """Per output: summary of the RMS and of the peaks (wing_sim.studies.statistics) and the peaks' exceedance."""
    from wing_sim.studies.runs import TURBULENCE_OUTPUTS
    from wing_sim.studies.statistics import exceedance, summary

    ok = [r for r in records if r["status"] == "ok"]
    out = {}
    for name in TURBULENCE_OUTPUTS:
        peaks = [r[f"peak_{name}"] for r in ok]
        out[name] = {"rms": summary([r[f"rms_{name}"] for r in ok], confidence), "peak": summary(peaks, confidence),
                     "exceedance": exceedance(peaks, confidence)}
    return out


def linear_rms(spec: dict) -> dict:
    """RMS of TURBULENCE_OUTPUTS of the linear wing in the spec's turbulence (Lyapunov covariance)."""
    from wing_sim.analysis.gust_response import lyapunov_rms
    from wing_sim.disturbances.turbulence import TurbulenceSpec
    from wing_sim.studies.runs import model_of

    rms = lyapunov_rms(model_of(spec), spec["airspeed_mps"], TurbulenceSpec(**spec["turbulence"]))
    return {"root_bending_moment_nm": rms["root_bending_moment_nm"], "tip_deflection_m": rms["tip_deflection_m"],
            "tip_twist_deg": math.degrees(rms["tip_twist_rad"])}


def plot_exceedance(stats: dict, path: str, title: str) -> None:
    """P(peak > level) for each output on a log scale, with its Clopper-Pearson band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(stats), figsize=(4.2 * len(stats), 4.2))
    for ax, (name, s) in zip(axes, stats.items()):
        e = s["exceedance"]
        ax.fill_between(e["level"], e["low"], e["high"], step="post", color="C0", alpha=0.25,
                        label=f"{100 * e['confidence']:.0f} % bounds")
        ax.step(e["level"], e["probability"], where="post", color="C0", label=f"{e['n']} runs")
        ax.set_yscale("log")
        ax.set_ylim(max(0.2 / max(e["n"], 1), 1e-4), 1.0)
        ax.set_xlabel(f"peak {LABELS[name]}")
        ax.grid(True, which="both", lw=0.3)
    axes[0].set_ylabel("P(peak > level)")
    axes[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args) -> int:
    from wing_sim.studies.runs import turbulence_run

    specs = _specs(args)
    check_writable(args.plot, "--plot")
    result = run_study_from_args(args, turbulence_run, specs, "monte-carlo")
    if result is None:
        return 130
    stats = statistics(result.records, args.confidence)
    linear = linear_rms(specs[0])
    title = (f"{args.wing} {args.aero} P={args.modes[0]} Q={args.modes[1]}, {args.speed:g} m/s, {args.turbulence}: "
             f"{len(result.records) - len(result.failed)} of {result.n_runs} runs x {args.duration:g} s")
    if args.plot:
        plot_exceedance(stats, args.plot, title)
    if args.json:
        print_json({"statistics": stats, "linear_rms": linear, "runs": result.n_runs, "failed": len(result.failed),
                    "failed_reasons": [r["reason"] for r in result.failed], "workers": result.workers,
                    "wall_time_s": result.wall_s})
        return 0
    print(f"{title}; {result.wall_s:.1f} s on {result.workers} worker(s) ({result.where})")
    print(f"  {'':28s} {'mean RMS':>28s} {'linear RMS':>11s} {'mean peak':>28s} {'p99 peak':>28s}")
    for name, s in stats.items():
        print(f"  {LABELS[name]:28s} {_ci(s['rms']['mean']):>28s} {linear[name]:11.4g} {_ci(s['peak']['mean']):>28s} "
              f"{_ci(s['peak']['p99']):>28s}")
    if result.failed:
        print(f"  {len(result.failed)} run(s) failed, left out; first: {result.failed[0]['reason']}")
    return 0


def _ci(e: dict) -> str:
    return f"{e['value']:.4g} [{e['low']:.4g}, {e['high']:.4g}]"
