"""wing-sim control: design a flutter-suppression controller (LQG, python-control) and analyse it.

  wing-sim control design --speed 36 -o flutter_lqg.npz     # + flutter_lqg.yaml (summary)
  wing-sim control analyze flutter_lqg.npz --speeds 0:45:0.5 --plots docs/img

The library does the work (`wing_sim.control.design`, `wing_sim.control.analysis`); this is the
command line over it.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from wing_sim.cli.common import add_model_arguments, model_from_args, parse_range, print_json

__all__ = ["add_arguments", "run", "GLA_TURBULENCE", "GLA_ROOT_MOMENT_WEIGHT"]

GLA_TURBULENCE = "dryden:sigma=1,length=533.4"
GLA_ROOT_MOMENT_WEIGHT = 2e-8
"""The gust-load-alleviation design of docs/control.md (1/(N m)^2): flap RMS about 0.1 rad at sigma = 1 m/s."""


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="control_command", metavar="ACTION", required=True)
    d = sub.add_parser("design", help="LQG flutter-suppression or gust-load-alleviation controller (.npz + .yaml)")
    add_model_arguments(d)
    d.add_argument("--objective", choices=("flutter", "gla"), default="flutter",
                   help="flutter: the flutter-suppression weights (default); gla: gust-load alleviation, the "
                        "turbulence filter in the plant and a root-bending-moment weight (defaults: --speed 25, "
                        f"--turbulence {GLA_TURBULENCE}, --root-moment-weight {GLA_ROOT_MOMENT_WEIGHT:g}, "
                        "no tip weights)")
    d.add_argument("--speed", default=None, metavar="U[,U,...]",
                   help="design airspeed, m/s (default 36; 25 for gla); several (e.g. 30,34,36,38,40): a gain-scheduled "
                        "controller, the designs interpolated in airspeed")
    d.add_argument("--turbulence", metavar="dryden:sigma=S,length=L", default=None,
                   help="turbulence model whose shaping filter joins the design plant (Kalman process noise)")
    d.add_argument("--root-moment-weight", type=float, default=None,
                   help=f"LQR weight on the root bending moment, 1/(N m)^2 (default 0; {GLA_ROOT_MOMENT_WEIGHT:g} for gla)")
    d.add_argument("--rate", type=int, default=1000, help="controller rate = the node's rate_hz (default 1000)")
    d.add_argument("--schedule", choices=("dynamic_pressure", "none"), default="dynamic_pressure",
                   help="gain schedule: min(1, (U/U_design)^2) (default), or none (one fixed gain)")
    d.add_argument("--twist-weight", type=float, default=None, help="LQR weight on tip twist, 1/rad^2 (default 100; 0 for gla)")
    d.add_argument("--deflection-weight", type=float, default=None,
                   help="LQR weight on tip deflection, 1/m^2 (default 1; 0 for gla)")
    d.add_argument("--command-weight", type=float, default=1.0, help="LQR weight on the flap command, 1/rad^2")
    d.add_argument("--measurement-noise", type=float, nargs=4, default=None,
                   metavar=("ACC", "RATE_X", "RATE_Y", "MOMENT"),
                   help="Kalman measurement variances: (m/s^2)^2, (rad/s)^2, (rad/s)^2, (N m)^2")
    d.add_argument("-o", "--output", required=True, metavar="FILE.npz")
    a = sub.add_parser("analyze", help="closed loop vs airspeed: poles, margins, kick effort, plots")
    add_model_arguments(a)
    a.add_argument("controller", metavar="CONTROLLER.npz")
    a.add_argument("--speeds", default="0:44:1", help="airspeeds START:STOP:STEP or a,b,c, m/s (default 0:44:1)")
    a.add_argument("--schedule", choices=("file", "dynamic_pressure", "none"), default="file",
                   help="analyse with the file's gain schedule (default) or override it")
    a.add_argument("--plots", metavar="DIR", help="write root locus, margins and V-g plots (PNG) into DIR")
    a.add_argument("--prefix", default="control_", help="plot file name prefix (default control_)")


def run(args) -> int:
    return _design(args) if args.control_command == "design" else _analyze(args)


def _design(args) -> int:
    import yaml

    from wing_sim.control.controller import ScheduledController
    from wing_sim.control.design import LQGWeights, design_lqg
    from wing_sim.disturbances.turbulence import parse_turbulence

    if not str(args.output).endswith(".npz"):
        raise ValueError(f"--output: expected a .npz file name, got {args.output!r}")
    if not 10 <= args.rate <= 10000:
        raise ValueError(f"--rate: must lie in 10..10000 Hz, got {args.rate}")
    gla = args.objective == "gla"
    pick = lambda value, flutter, gust: value if value is not None else (gust if gla else flutter)
    speeds = _speeds(pick(args.speed, "36", "25"))
    text = pick(args.turbulence, None, GLA_TURBULENCE)
    turbulence = parse_turbulence(text) if text else None
    extra = {} if args.measurement_noise is None else {"measurement": tuple(args.measurement_noise)}
    weights = LQGWeights(tip_deflection=pick(args.deflection_weight, 1.0, 0.0), tip_twist=pick(args.twist_weight, 100.0, 0.0),
                         command=args.command_weight, root_bending_moment=pick(args.root_moment_weight, 0.0,
                                                                                GLA_ROOT_MOMENT_WEIGHT), **extra)
    model = model_from_args(args)
    designs = [design_lqg(model, U, 1.0 / args.rate, weights, schedule=args.schedule if len(speeds) == 1 else "none",
                          turbulence=turbulence) for U in speeds]
    for d in designs:
        d.info["objective"] = args.objective
    ctrl = designs[0] if len(designs) == 1 else ScheduledController(designs)
    ctrl.save(args.output)
    summary = {"controller_file": str(args.output), "design_airspeed_mps": ctrl.design_airspeed_mps,
               "dt_s": ctrl.dt_s, "schedule": ctrl.schedule, "states": ctrl.n_states,
               "inputs": list(ctrl.input_names), "outputs": list(ctrl.output_names),
               "command_limit_rad": ctrl.command_limit_rad.tolist(), "weights": ctrl.weights, **ctrl.info}
    if len(designs) > 1:
        summary["design_airspeed_mps"] = list(speeds)
    yaml_path = str(Path(args.output).with_suffix(".yaml"))
    with open(yaml_path, "w") as fh:
        yaml.safe_dump(summary, fh, sort_keys=False)
    summary["summary_file"] = yaml_path
    if args.json:
        print_json(summary)
    else:
        print(f"controller: {ctrl.n_states} states at {1 / ctrl.dt_s:g} Hz, designed at {_fmt(ctrl.design_airspeed_mps)} m/s "
              f"({ctrl.schedule} schedule) -> {args.output}, {yaml_path}")
    return 0


def _speeds(text: str) -> list[float]:
    """'36' or '30,34,36' -> design airspeeds (m/s), positive, distinct."""
    try:
        speeds = [float(v) for v in str(text).split(",")]
    except ValueError:
        raise ValueError(f"--speed: expected airspeeds in m/s separated by commas, got {text!r}") from None
    if not all(math.isfinite(U) and U > 0 for U in speeds) or len(set(speeds)) != len(speeds):
        raise ValueError(f"--speed: airspeeds must be positive, finite and distinct, got {text!r}")
    return sorted(speeds)


def _fmt(speeds) -> str:
    """A design airspeed or a tuple of them as text."""
    return ",".join(f"{U:g}" for U in np.atleast_1d(speeds))


def _analyze(args) -> int:
    from wing_sim.analysis.flutter import flutter_analysis
    from wing_sim.control.analysis import analyze_speed, first_crossing
    from wing_sim.control.controller import load_controller

    ctrl = load_controller(args.controller)
    if args.schedule != "file":
        if ctrl.schedule == "interpolated":
            raise ValueError("--schedule: a gain-scheduled (interpolated) controller keeps its own schedule")
        ctrl.schedule = args.schedule
    speeds = parse_range(args.speeds)
    if np.any(speeds < 0):
        raise ValueError(f"--speeds: airspeeds must be >= 0, got {args.speeds!r}")
    model = model_from_args(args)
    points = [analyze_speed(model, ctrl, float(U)) for U in speeds]
    summary = _summary(points, ctrl, flutter_analysis(model, track=False), first_crossing)
    if args.plots:
        _plots(points, ctrl, Path(args.plots), args.prefix)
        summary["plots"] = args.plots
    if args.json:
        print_json(summary)
        return 0
    print(f"controller {args.controller}: designed at {_fmt(ctrl.design_airspeed_mps)} m/s, schedule {ctrl.schedule}")
    print(f"  open-loop flutter {summary['open_loop_flutter_speed_mps']:.2f} m/s, divergence "
          f"{summary['open_loop_divergence_speed_mps']:.2f} m/s")
    print(f"  closed loop stable over {summary['stable_intervals_mps']} m/s (absolute flutter speed "
          f"{summary['closed_loop_flutter_speed_mps']} m/s)")
    print(f"  robust (GM >= 6 dB, PM >= 45 deg) up to {summary['robust_flutter_speed_mps']} m/s; "
          f"margins met over {summary['robust_intervals_mps']} m/s")
    print(f"  kick 0.5 m/s: peak flap {summary['peak_flap_rad']:.4f} rad, rate {summary['peak_flap_rate_rad_s']:.3f} "
          f"rad/s over the stable speeds")
    print("  U m/s  growth OL/CL 1/s   GM dB  PM deg  disk GM dB  disk PM deg  flap rad  rate rad/s")
    for p in points:
        print(f"  {p.airspeed_mps:5.1f}  {p.open_loop_growth_1_s:+8.3f} {p.closed_loop_growth_1_s:+8.3f}  "
              f"{p.gain_margin_db:6.1f}  {p.phase_margin_deg:6.1f}  {p.disk_gain_margin_db:9.1f}  "
              f"{p.disk_phase_margin_deg:10.1f}  {p.peak_flap_rad:8.4f}  {p.peak_flap_rate_rad_s:9.3f}")
    return 0


def _intervals(speeds, good) -> list[list[float]]:
    """[first, last] speed of every run of consecutive True entries."""
    out, start, prev = [], None, None
    for U, ok in zip(speeds, good):
        if ok and start is None:
            start = U
        if not ok and start is not None:
            out.append([start, prev])
            start = None
        prev = U
    if start is not None:
        out.append([start, prev])
    return out


def _summary(points, ctrl, open_loop, first_crossing) -> dict:
    from wing_sim.control.analysis import MARGINAL_RADIUS

    speeds = [p.airspeed_mps for p in points]
    limit = math.log(MARGINAL_RADIUS) / ctrl.dt_s
    stable = [p.closed_loop_growth_1_s <= limit for p in points]
    robust = [p.gain_margin_db >= 6.0 and p.phase_margin_deg >= 45.0 for p in points]
    growth = [p.closed_loop_growth_1_s for p in points]
    above = [U for U, s in zip(speeds, stable) if not s and U > 0]
    cl_flutter = first_crossing(speeds, growth, limit) if stable[0] else None
    bad_robust = [U for U, r in zip(speeds, robust) if not r]
    stable_points = [p for p, s in zip(points, stable) if s]
    return {
        "controller": {"design_airspeed_mps": np.asarray(ctrl.design_airspeed_mps).tolist(), "schedule": ctrl.schedule,
                       "dt_s": ctrl.dt_s,
                       "states": ctrl.n_states},
        "open_loop_flutter_speed_mps": open_loop.flutter_speed_mps,
        "open_loop_divergence_speed_mps": open_loop.divergence_speed_mps,
        "closed_loop_flutter_speed_mps": cl_flutter if cl_flutter is not None else (above[0] if above else None),
        "stable_intervals_mps": _intervals(speeds, stable),
        "robust_flutter_speed_mps": (bad_robust[0] if bad_robust else None) if robust[0] else speeds[0],
        "robust_intervals_mps": _intervals(speeds, robust),
        "peak_flap_rad": max((p.peak_flap_rad for p in stable_points), default=math.nan),
        "peak_flap_rate_rad_s": max((p.peak_flap_rate_rad_s for p in stable_points), default=math.nan),
        "flap_limit_rad": ctrl.command_limit_rad.tolist(),
        "points": [{"airspeed_mps": p.airspeed_mps, "open_loop_growth_1_s": p.open_loop_growth_1_s,
                    "closed_loop_growth_1_s": p.closed_loop_growth_1_s, "gain_margin_db": p.gain_margin_db,
                    "gain_margin_upper_db": p.gain_margin_upper_db, "gain_margin_lower_db": p.gain_margin_lower_db,
                    "phase_margin_deg": p.phase_margin_deg, "disk_gain_margin_db": p.disk_gain_margin_db,
                    "disk_phase_margin_deg": p.disk_phase_margin_deg, "peak_flap_rad": p.peak_flap_rad,
                    "peak_flap_rate_rad_s": p.peak_flap_rate_rad_s} for p in points],
    }


def _plots(points, ctrl, directory: Path, prefix: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory.mkdir(parents=True, exist_ok=True)
    speeds = np.array([p.airspeed_mps for p in points])
    dt = ctrl.dt_s
    fig, ax = plt.subplots(figsize=(7, 5))
    for p in points:
        z = p.closed_loop_eigenvalues.astype(complex)
        s = np.log(z[np.abs(z) > 1e-12]) / dt
        keep = (np.abs(s.imag) < 80) & (s.real > -15)
        sc = ax.scatter(s.real[keep], s.imag[keep], c=np.full(keep.sum(), p.airspeed_mps), s=6, cmap="viridis",
                        vmin=speeds.min(), vmax=speeds.max())
    ax.axvline(0, color="k", lw=0.6)
    ax.set_xlabel("real part (1/s), s = ln(z)/dt")
    ax.set_ylabel("imaginary part (rad/s)")
    ax.set_title(f"closed-loop root locus vs airspeed (design {_fmt(ctrl.design_airspeed_mps)} m/s, {ctrl.schedule})")
    fig.colorbar(sc, label="airspeed (m/s)")
    fig.tight_layout()
    fig.savefig(directory / f"{prefix}root_locus.png", dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    cap = lambda v: np.minimum(np.array(v, float), 40.0)
    axes[0].plot(speeds, cap([p.gain_margin_db for p in points]), "o-", ms=3, label="gain margin (poles)")
    axes[0].plot(speeds, cap([p.disk_gain_margin_db for p in points]), "s--", ms=3, label="disk gain margin")
    axes[0].axhline(6, color="r", lw=0.8)
    axes[0].set_ylabel("dB (capped at 40)")
    axes[0].legend(fontsize=8)
    axes[1].plot(speeds, np.minimum([p.phase_margin_deg for p in points], 180), "o-", ms=3, label="phase margin (poles)")
    axes[1].plot(speeds, [p.disk_phase_margin_deg for p in points], "s--", ms=3, label="disk phase margin")
    axes[1].axhline(45, color="r", lw=0.8)
    axes[1].set_ylabel("deg")
    axes[1].set_xlabel("airspeed (m/s)")
    axes[1].legend(fontsize=8)
    axes[0].set_title("margins at the flap loop")
    fig.tight_layout()
    fig.savefig(directory / f"{prefix}margins.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(speeds, [p.open_loop_growth_1_s for p in points], "o-", ms=3, label="open loop")
    ax.plot(speeds, [p.closed_loop_growth_1_s for p in points], "s-", ms=3, label="closed loop")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("airspeed (m/s)")
    ax.set_ylabel("largest growth rate (1/s)")
    ax.set_title("V-g: least-damped eigenvalue, open vs closed loop")
    ax.legend()
    fig.tight_layout()
    fig.savefig(directory / f"{prefix}vg.png", dpi=110)
    plt.close(fig)
