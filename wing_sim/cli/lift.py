"""wing-sim lift: section lift and inflow along the span in prescribed harmonic motion, 2D strip vs Peters-He 3D.

  wing-sim lift --ar 6 --k 0.5 --motion pitch [--json] [--plot FILE.png]

Prints (or writes as JSON, keys of `UnsteadyLift.to_dict`) the complex section lift coefficient
c_l = L/(rho U^2 b) per radian of pitch amplitude and the inflow lambda_0/U, for Theodorsen strip theory
and for the Peters-He 3D model (seed §3.6).
"""
from __future__ import annotations

import numpy as np

from wing_sim.cli.common import print_json


def add_arguments(parser) -> None:
    from wing_sim.aero.peters3d import DEFAULT_HARMONICS, DEFAULT_RADIAL
    from wing_sim.analysis.unsteady_lift import MOTIONS

    parser.add_argument("--ar", type=float, default=6.0, help="aspect ratio L/b of the full wing (default 6)")
    parser.add_argument("--k", type=float, default=0.5, help="reduced frequency omega b / U (default 0.5)")
    parser.add_argument("--motion", default="pitch", choices=tuple(MOTIONS),
                        help="pitch: theta = x; pitch+heave: theta = (3x - x^3)/2, W = (15x^2 - 5x^4 + x^6)/11")
    parser.add_argument("--axis", type=float, default=-0.5,
                        help="pitch axis a, semichords aft of mid-chord (default -0.5: quarter chord)")
    parser.add_argument("--heave-amplitude", type=float, default=1.0,
                        help="heave amplitude h/b per radian of pitch, in phase, up (default 1)")
    parser.add_argument("--harmonics", type=int, default=DEFAULT_HARMONICS, help="Peters-He harmonics M (default 8)")
    parser.add_argument("--radial", type=int, default=DEFAULT_RADIAL, help="Peters-He highest radial index N (default 9)")
    parser.add_argument("--stations", type=int, default=96, help="Gauss stations along the semi-span (default 96)")
    parser.add_argument("--point-loads", action="store_true",
                        help="lifting line with point loads (no chordwise averaging, J0 factors off)")
    parser.add_argument("--no-reflection", action="store_true",
                        help="one blade without its image: a half wing with a free root (all sine states)")
    parser.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    parser.add_argument("--plot", metavar="FILE.png", help="write real/imag lift and inflow along the span")


def plot_lift(result, path: str) -> None:
    """Real and imaginary parts of c_l and lambda_0/U along the span, 2D and 3D."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, sharex=True, figsize=(9, 6.5))
    for col, part, name in ((0, "real", "Re"), (1, "imag", "Im")):
        get = lambda z: getattr(z, part)
        ax = axes[0, col]
        ax.plot(result.x, get(result.lift_2d), "k--", label="2D strip (Theodorsen)")
        ax.plot(result.x, get(result.lift_3d), "b-", label=f"3D Peters-He M={result.harmonics}, N={result.radial}")
        ax.set_ylabel(f"{name} c_l per rad")
        ax = axes[1, col]
        ax.plot(result.x, get(result.inflow_2d), "k--")
        ax.plot(result.x, get(result.inflow_3d), "b-")
        ax.set_ylabel(f"{name} lambda_0 / U per rad")
        ax.set_xlabel("x = s / L")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"{result.motion}, AR = {result.aspect_ratio:g}, k = {result.reduced_frequency:g} "
                 f"(k AR = {result.disk_frequency:g})")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args) -> int:
    from wing_sim.analysis.unsteady_lift import unsteady_lift

    result = unsteady_lift(args.ar, args.k, args.motion, pitch_axis_a=args.axis, heave_amplitude=args.heave_amplitude,
                           harmonics=args.harmonics, radial=args.radial, stations=args.stations,
                           reflection=not args.no_reflection, chord_average=not args.point_loads)
    if args.plot:
        plot_lift(result, args.plot)
    if args.json:
        print_json(result.to_dict())
        return 0
    c2, c3 = result.lift_coefficient_2d, result.lift_coefficient_3d
    print(f"{result.motion}: AR = {result.aspect_ratio:g}, k = {result.reduced_frequency:g} (k AR = {result.disk_frequency:g}), "
          f"Peters-He M = {result.harmonics}, N = {result.radial} ({result.n_states} states)")
    print(f"  wing lift coefficient per rad   2D {c2.real:8.4f} {c2.imag:+8.4f}i   3D {c3.real:8.4f} {c3.imag:+8.4f}i")
    print(f"  max |c_l,3D - c_l,2D| / max|c_l,2D| over x <= 0.8: {result.relative_difference(0.8):.3f}")
    needed = 0 if result.reduced_frequency == 0.0 else int(np.ceil(max(2.0 * result.disk_frequency, 0.5 * result.aspect_ratio)))
    if result.harmonics < needed:
        print(f"  note: the states see omega L / U = {result.disk_frequency:g}; M = {result.harmonics} harmonics do not resolve "
              f"the shed wake (about M >= max(2 omega L/U, AR/2) is needed, docs/peters3d.md): try --harmonics {needed} "
              f"--radial {needed + 1}")
    print("       x     c_l 2D (re, im)      c_l 3D (re, im)     lambda0/U 2D         lambda0/U 3D")
    for i in range(0, result.x.size, max(1, result.x.size // 12)):
        z = [result.lift_2d[i], result.lift_3d[i], result.inflow_2d[i], result.inflow_3d[i]]
        print(f"  {result.x[i]:6.3f}" + "".join(f"  {v.real:8.4f} {v.imag:+8.4f}" for v in z))
    return 0
