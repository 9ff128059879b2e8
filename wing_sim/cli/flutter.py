"""wing-sim flutter: eigen sweep over airspeed, flutter and divergence speeds, V-g / V-omega plot."""
from __future__ import annotations

import sys
import time

from wing_sim.cli.common import add_model_arguments, model_from_args, parse_range, print_json


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    parser.add_argument("--speeds", default="1:100:1", help="coarse airspeed grid START:STOP:STEP, m/s (default 1:100:1)")
    parser.add_argument("--tol", type=float, default=1e-4, help="flutter/divergence speed tolerance, m/s")
    parser.add_argument("--plot", metavar="FILE.png", help="write the V-g / V-omega diagram")
    parser.add_argument("--rerun", metavar="SINK", help="log the sweep to rerun on an 'airspeed' timeline "
                        "(save:FILE.rrd | connect[:URL] | spawn | serve)")


def plot_vg(result, path: str, title: str) -> None:
    """Damping ratio and frequency of the tracked branches against airspeed, flutter point marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweep = result.sweep
    fig, (ax_g, ax_w) = plt.subplots(2, 1, sharex=True, figsize=(7, 7))
    for j, label in enumerate(sweep.branch_labels):
        ax_g.plot(sweep.speeds_mps, sweep.damping_ratio[:, j], label=label)
        ax_w.plot(sweep.speeds_mps, sweep.frequency_rad_s[:, j])
    ax_g.axhline(0.0, color="k", lw=0.5)
    if result.flutter_speed_mps is not None:
        for ax in (ax_g, ax_w):
            ax.axvline(result.flutter_speed_mps, color="r", ls="--", lw=0.8)
        ax_w.plot([result.flutter_speed_mps], [result.flutter_frequency_rad_s], "ro")
    ax_g.set_ylabel("damping ratio zeta (-)")
    ax_w.set_ylabel("frequency (rad/s)")
    ax_w.set_xlabel("airspeed (m/s)")
    ax_g.set_title(title)
    ax_g.legend(fontsize=7, ncol=2)
    ax_g.set_ylim(-0.6, 0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args) -> int:
    from wing_sim.analysis.flutter import flutter_analysis

    speeds = parse_range(args.speeds)
    start = time.perf_counter()
    model = model_from_args(args)
    result = flutter_analysis(model, speeds, tol_mps=args.tol)
    elapsed = time.perf_counter() - start
    aero = model.aero.name
    modes = [model.structure.basis.n_bending, model.structure.basis.n_torsion]
    layout = "typical section (plunge, pitch)" if model.model.kind == "typical_section" else f"P={modes[0]} Q={modes[1]}"
    if args.plot:
        plot_vg(result, args.plot, f"{model.model.name}: {aero}, {layout}")
    if args.rerun:
        from wing_sim.viz.rerun_stream import save_flutter_sweep

        sweep = result.sweep
        save_flutter_sweep(args.rerun, sweep.speeds_mps, sweep.damping_ratio, sweep.frequency_rad_s, sweep.branch_labels)
    if args.json:
        print_json({"flutter_speed_mps": result.flutter_speed_mps, "flutter_frequency_rad_s": result.flutter_frequency_rad_s,
                    "divergence_speed_mps": result.divergence_speed_mps, "aero_model": aero,
                    "unstable_at_lowest_speed": result.unstable_at_lowest_speed,
                    "modes": modes, "aero_states": model.n_aero_states, "sweep": result.sweep.to_dict()})
        return 0
    if aero == "peters3d" and model.model.kind == "wing":
        harmonics = getattr(args, "harmonics", None) or 8
        if harmonics < model.model.semi_span_m / model.model.semi_chord_m / 2:
            print(f"  note: Peters-He 3D with M={harmonics} harmonics resolves wake scales of L/M; for aspect ratio "
                  f"{model.model.semi_span_m / model.model.semi_chord_m:.0f} the unsteady pitch damping needs "
                  "M >= AR/2 (docs/peters3d.md)", file=sys.stderr)
    fmt = lambda v, unit: "not found in range" if v is None else f"{v:.4f} {unit}"
    print(f"{model.model.name}: {aero} aerodynamics ({model.n_aero_states} states), {layout}")
    print(f"  flutter speed      {fmt(result.flutter_speed_mps, 'm/s')}")
    if result.unstable_at_lowest_speed:
        print(f"  warning: an oscillatory root is already unstable at {speeds[0]:g} m/s, the lowest speed of the grid")
    print(f"  flutter frequency  {fmt(result.flutter_frequency_rad_s, 'rad/s')}")
    print(f"  divergence speed   {fmt(result.divergence_speed_mps, 'm/s')}")
    print(f"  ({elapsed:.3f} s)")
    return 0
