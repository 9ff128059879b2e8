"""wing-sim flutter: eigen sweep over airspeed, flutter and divergence speeds, V-g / V-omega plot.

Without --speeds the search adapts to the wing (wing_sim.analysis.flutter): 1..100 m/s, extended
in 50 m/s blocks until flutter and divergence are both found, up to Mach 0.6 at sea level (204 m/s);
what was searched is printed with a speed that is not found.
"""
from __future__ import annotations

import math
import sys
import time

import numpy as np

from wing_sim.cli.common import add_model_arguments, many_modes, model_from_args, parse_range, print_json, progress, warn_if_heavy


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    parser.add_argument("--speeds", default=None,
                        help="airspeed grid START:STOP:STEP or a,b,c, m/s (default: 1:100:1, extended in 50 m/s "
                             "blocks until flutter and divergence are found, up to Mach 0.6 = 204 m/s)")
    parser.add_argument("--tol", type=float, default=1e-4, help="flutter/divergence speed tolerance, m/s (default 1e-4)")
    parser.add_argument("--plot", metavar="FILE.png", help="write the V-g / V-omega diagram")
    parser.add_argument("--rerun", metavar="SINK", help="log the sweep to rerun on an 'airspeed' timeline "
                        "(save:FILE.rrd | connect[:URL] | spawn | serve)")


def _damping_limits(zeta: np.ndarray) -> tuple[float, float]:
    """y-range of the V-g panel: every branch in full (zeta lies in [-1, 1]), zero always inside."""
    finite = zeta[np.isfinite(zeta)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (-0.1, 0.1)
    lo, hi = min(lo, -0.05), max(hi, 0.05)
    pad = 0.05 * (hi - lo)
    return max(lo - pad, -1.05), min(hi + pad, 1.05)


def plot_vg(result, path: str, title: str) -> None:
    """Damping ratio and frequency of the tracked branches against airspeed; flutter and divergence
    marked and labelled, the unstable side (zeta < 0) shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wing_sim.analysis.flutter import INCOMPRESSIBLE_LIMIT_MPS

    sweep = result.sweep
    fig, (ax_g, ax_w) = plt.subplots(2, 1, sharex=True, figsize=(10, 8))
    for j, label in enumerate(sweep.branch_labels):
        ax_g.plot(sweep.speeds_mps, sweep.damping_ratio[:, j], color=f"C{j % 10}", label=label)
        ax_w.plot(sweep.speeds_mps, sweep.frequency_rad_s[:, j], color=f"C{j % 10}")
    lo, hi = _damping_limits(sweep.damping_ratio)
    ax_g.set_ylim(lo, hi)
    ax_g.axhspan(lo, 0.0, color="r", alpha=0.07, lw=0)
    ax_g.axhline(0.0, color="k", lw=0.8)
    ax_g.text(0.01, 0.02, "unstable: zeta < 0 (growing)", transform=ax_g.transAxes, color="firebrick", fontsize=8)
    ax_g.text(0.01, 0.97, "stable: zeta > 0 (decaying)", transform=ax_g.transAxes, va="top", fontsize=8)
    if result.flutter_speed_mps is not None:
        U = result.flutter_speed_mps
        for ax in (ax_g, ax_w):
            ax.axvline(U, color="r", ls="--", lw=1.0,
                       label=f"flutter {U:.2f} m/s, {result.flutter_frequency_rad_s:.2f} rad/s" if ax is ax_g else None)
        ax_w.plot([U], [result.flutter_frequency_rad_s], "ro")
    if result.divergence_speed_mps is not None:
        U = result.divergence_speed_mps
        for ax in (ax_g, ax_w):
            ax.axvline(U, color="k", ls=":", lw=1.2, label=f"divergence {U:.2f} m/s" if ax is ax_g else None)
    if sweep.speeds_mps[-1] > INCOMPRESSIBLE_LIMIT_MPS:
        for ax in (ax_g, ax_w):
            ax.axvspan(INCOMPRESSIBLE_LIMIT_MPS, sweep.speeds_mps[-1], color="0.5", alpha=0.08, lw=0)
        ax_w.text(INCOMPRESSIBLE_LIMIT_MPS + 1.0, 0.97, "Mach > 0.3:\nincompressible aero", transform=ax_w.get_xaxis_transform(),
                  va="top", fontsize=7, color="0.3")
    ax_g.set_ylabel("damping ratio zeta (-)")
    ax_w.set_ylabel("frequency (rad/s)")
    ax_w.set_xlabel("airspeed (m/s)")
    ax_g.set_title(title)
    ax_g.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax_g.grid(alpha=0.3)
    ax_w.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _not_found(result, option_given: bool) -> str:
    lo, hi = result.searched_mps
    if option_given:
        return f"none in {lo:g}-{hi:g} m/s (the --speeds grid)"
    return f"none in {lo:g}-{hi:g} m/s (searched up to Mach 0.6 at sea level, the limit of incompressible aerodynamics)"


def run(args) -> int:
    from wing_sim.analysis.flutter import INCOMPRESSIBLE_LIMIT_MPS, SEA_LEVEL_SOUND_SPEED_MPS, flutter_analysis

    speeds = parse_range(args.speeds) if args.speeds is not None else None
    if speeds is not None and np.any(speeds < 0):
        raise ValueError(f"--speeds: airspeeds must be non-negative, got {args.speeds!r}")
    if not (args.tol > 0 and math.isfinite(args.tol)):
        raise ValueError(f"--tol: must be a positive speed tolerance in m/s, got {args.tol!r}")
    start = time.perf_counter()
    model = model_from_args(args)
    if many_modes(args):
        tick = time.perf_counter()
        model.linear_system(10.0)
        np.linalg.eigvals(model.linear_system(10.0).A)
        grid = 100 if speeds is None else speeds.size   # at least; each speed: eigenvalues, determinant, tracking
        warn_if_heavy(args, 3 * grid * (time.perf_counter() - tick), f"the {'automatic ' if speeds is None else ''}search")
    with progress(args, total=None if speeds is None else speeds.size, desc="flutter search", unit=" speeds") as bar:
        result = flutter_analysis(model, speeds, tol_mps=args.tol, on_speed=lambda U: bar.update(1))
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
                    "searched_mps": list(result.searched_mps), "automatic_search": result.adaptive,
                    "modes": modes, "aero_states": model.n_aero_states, "sweep": result.sweep.to_dict()})
        return 0
    if aero == "peters3d" and model.model.kind == "wing":
        harmonics = getattr(args, "harmonics", None) or 8
        if harmonics < model.model.semi_span_m / model.model.semi_chord_m / 2:
            print(f"  note: Peters-He 3D with M={harmonics} harmonics resolves wake scales of L/M; for aspect ratio "
                  f"{model.model.semi_span_m / model.model.semi_chord_m:.0f} the unsteady pitch damping needs "
                  "M >= AR/2 (docs/peters3d.md)", file=sys.stderr)
    missing = _not_found(result, args.speeds is not None)
    fmt = lambda v, unit: missing if v is None else f"{v:.4f} {unit}"
    print(f"{model.model.name}: {aero} aerodynamics ({model.n_aero_states} states), {layout}")
    print(f"  flutter speed      {fmt(result.flutter_speed_mps, 'm/s')}")
    if result.unstable_at_lowest_speed:
        print(f"  warning: an oscillatory root is already unstable at {result.searched_mps[0]:g} m/s, "
              "the lowest speed of the grid")
    if result.flutter_speed_mps is not None:
        print(f"  flutter frequency  {result.flutter_frequency_rad_s:.4f} rad/s")
    print(f"  divergence speed   {fmt(result.divergence_speed_mps, 'm/s')}")
    for name, speed in (("flutter", result.flutter_speed_mps), ("divergence", result.divergence_speed_mps)):
        if speed is not None and speed > INCOMPRESSIBLE_LIMIT_MPS:
            mach = speed / SEA_LEVEL_SOUND_SPEED_MPS
            print(f"  note: the {name} speed is Mach {mach:.2f} at sea level; the aerodynamics are incompressible "
                  f"(Prandtl-Glauert factor {1 / math.sqrt(1 - mach**2):.2f} left out)")
    print(f"  ({elapsed:.3f} s)")
    return 0
