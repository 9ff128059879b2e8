"""wing-sim simulate: nonlinear time response, LCO amplitude, frequency and spectrum.

The run starts from rest with a tip-velocity kick through the first bending mode (--kick, m/s) and
marches for --duration s with the fixed-step RK4 of the real-time node (--dt) or the adaptive
reference integrator. The LCO is measured on the settled final window (last 25 % of the record,
at least 10 s; `wing_sim.analysis.lco`). Airspeed and flap command may be constant or piecewise-linear
schedules 'T0:V0,T1:V1,...' (s:m/s, s:rad).
"""
from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np

from wing_sim.analysis.gust_response import response_peaks
from wing_sim.analysis.lco import lco_summary
from wing_sim.cli.common import (
    add_marching_arguments,
    add_model_arguments,
    check_writable,
    many_modes,
    marching_limits,
    model_from_args,
    print_json,
    progress,
    seconds_per_tick,
    warn_if_heavy,
)

__all__ = ["add_arguments", "run", "parse_schedule"]


def parse_schedule(text: str, name: str):
    """'35' -> 35.0; 'T0:V0,T1:V1,...' -> piecewise-linear function of t (held beyond the ends)."""
    try:
        if ":" not in text:
            return float(text)
        pairs = [tuple(float(v) for v in item.split(":")) for item in text.split(",")]
        if any(len(p) != 2 for p in pairs):
            raise ValueError
        times, values = np.array(pairs).T
        if np.any(np.diff(times) <= 0):
            raise ValueError
    except ValueError:
        raise ValueError(f"{name}: expected a number or T0:V0,T1:V1,... with increasing times, got {text!r}") from None
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name}: values must be finite, got {text!r}")
    schedule = lambda t: float(np.interp(t, times, values))
    schedule.values = values   # the corner values (the schedule lies between them)
    return schedule


def _extremes(schedule) -> tuple[float, float]:
    """Smallest and largest value a parse_schedule result takes."""
    values = getattr(schedule, "values", None)
    values = np.atleast_1d(schedule if values is None else values)
    return float(values.min()), float(values.max())


def _warn_saturated(model, flap, text: str) -> None:
    """stderr warning when the --flap command exceeds a flap's deflection limit (it is saturated)."""
    import sys

    low, high = _extremes(flap)
    for k, f in enumerate(model.model.flaps):
        if max(abs(low), abs(high)) > f.limit_rad:
            print(f"wing-sim simulate: warning: --flap {text} exceeds flap {k + 1}'s limit_rad +-{f.limit_rad:g} rad "
                  f"({model.model.name}); the actuator saturates it there", file=sys.stderr)


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    add_marching_arguments(parser, "simulated time, s (default 60)")
    parser.add_argument("--speed", default="35", help="airspeed, m/s: a number or a schedule T0:U0,T1:U1,... (default 35)")
    parser.add_argument("--flap", default="0", help="flap command, rad (all flaps): a number or a schedule T0:B0,...")
    parser.add_argument("--integrator", choices=("fixed", "reference"), default="fixed",
                        help="fixed: RK4 of the real-time node; reference: DOP853 at rtol 1e-10")
    parser.add_argument("--rtol", type=float, default=1e-10, help="reference integrator relative tolerance")
    parser.add_argument("--output", metavar="FILE.csv|FILE.npz", help="write the time history")
    parser.add_argument("--plot", metavar="FILE.png", help="plot tip deflection, twist, modal amplitudes, spectrum")
    parser.add_argument("--rerun", metavar="SINK", help="log the run to rerun on sim_time (save:FILE.rrd | connect[:URL] "
                        "| spawn | serve): the 3D wing, tip, modes, inputs, root moment, gust velocity, its turbulence "
                        "part and the Kuessner gust states")
    parser.add_argument("--bag", metavar="DIR", help="write the rosbag2 (MCAP) bag the node and recorder would "
                        "(every tick, the node's topics; wing_sim.bags.writer); the run then steps like the node")
    parser.add_argument("--kick-times", metavar="T0,T1,..|START:STOP:STEP", default=None,
                        help="with --bag: kick (--kick m/s) at these simulated times, s, instead of once at 0")
    parser.add_argument("--gust", action="append", default=[], metavar="1cos:amplitude=M/S,gradient=M,start=S",
                        help="a 1-cos vertical gust (CS-25.341 shape; amplitude U_ds m/s, gradient H m, start s); "
                             "repeatable")
    parser.add_argument("--turbulence", metavar="dryden|von_karman:sigma=M/S,length=M,seed=N",
                        help="continuous vertical turbulence (rms m/s, length scale m, noise seed)")
    parser.add_argument("--controller", metavar="FILE.npz",
                        help="a discrete controller (wing-sim control design) in the loop: sensors, one-tick delay, "
                             "actuator as in the node (fixed integrator; --dt must be the controller's step)")
    parser.add_argument("--controller-on", type=float, default=0.0, metavar="T",
                        help="time the controller is switched on, s (default 0; negative: never, the same run open loop)")


def _zoom_window(t: np.ndarray, frequency_hz: float | None, periods: int = 4) -> tuple[float, float]:
    """The last `periods` cycles of the record (s), or its last 10 % (at least 1 s) without a frequency."""
    span = periods / frequency_hz if frequency_hz and np.isfinite(frequency_hz) and frequency_hz > 0 else None
    span = span if span is not None and span < 0.5 * (t[-1] - t[0]) else max(1.0, 0.1 * (t[-1] - t[0]))
    return max(float(t[0]), float(t[-1]) - span), float(t[-1])


def _envelope(ax, t: np.ndarray, y: np.ndarray, color: str, period_s: float | None) -> None:
    """A long oscillating record as its band: max and min over bins of two periods (1/200 of the
    record without a period), filled; a record of fewer than 60 such bins is drawn as a line."""
    width = 2.0 * period_s if period_s else (t[-1] - t[0]) / 200.0
    bins = int((t[-1] - t[0]) / width) if width > 0 else 0
    if bins < 60:
        ax.plot(t, y, lw=0.7, color=color)
        return
    edges = np.linspace(0, t.size, bins + 1).astype(int)
    centre = np.array([t[a:b].mean() for a, b in zip(edges[:-1], edges[1:])])
    hi = np.array([y[a:b].max() for a, b in zip(edges[:-1], edges[1:])])
    lo = np.array([y[a:b].min() for a, b in zip(edges[:-1], edges[1:])])
    ax.fill_between(centre, lo, hi, color=color, alpha=0.45, lw=0, label="envelope (max/min)")
    ax.plot(centre, hi, color=color, lw=0.6)
    ax.plot(centre, lo, color=color, lw=0.6)


def plot_history(history, path: str, title: str, window_fraction: float = 0.25) -> None:
    """Tip deflection and twist over the whole run (envelope) and zoomed on the last cycles, bending
    (m) and torsion (rad) modal amplitudes on separate axes, and the twist spectrum of the settled
    window."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wing_sim.analysis.lco import final_window, spectrum

    t = history.time_s
    twist_deg = np.degrees(history.tip_twist_rad)
    spec = None
    if t.size >= 16:
        win = final_window(t, window_fraction, 10.0)
        spec = spectrum(t[win], twist_deg[win])
        peak = spec.frequency_hz[1:][np.argmax(spec.amplitude[1:])] if spec.frequency_hz.size > 1 else None
    zoom = _zoom_window(t, peak if spec is not None else None)
    inside = (t >= zoom[0]) & (t <= zoom[1])
    fig = plt.figure(figsize=(11, 11))
    grid = fig.add_gridspec(4, 2, width_ratios=(1.4, 1.0))
    full_d, zoom_d = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    full_t, zoom_t = fig.add_subplot(grid[1, 0], sharex=full_d), fig.add_subplot(grid[1, 1], sharex=zoom_d)
    bend, tors = fig.add_subplot(grid[2, 0]), fig.add_subplot(grid[2, 1])
    ax_s = fig.add_subplot(grid[3, :])
    for full, ax_z, y, color, label in ((full_d, zoom_d, history.tip_deflection_m, "C0", "tip deflection (m)"),
                                       (full_t, zoom_t, twist_deg, "C1", "tip twist (deg)")):
        _envelope(full, t, y, color, 1.0 / peak if spec is not None and peak else None)
        full.axvspan(*zoom, color="0.5", alpha=0.15, lw=0)
        full.set_ylabel(label)
        full.set_xlabel("time (s); a long record is drawn as its max/min envelope")
        ax_z.plot(t[inside], y[inside], lw=0.9, color=color)
        ax_z.set_ylabel(label)
        ax_z.set_xlabel(f"time (s), last {zoom[1] - zoom[0]:.2g} s (grey band at left)")
    names = history.mode_names
    for k, name in enumerate(names):
        ax = bend if name.startswith("bending_") else tors
        ax.plot(t[inside], history.eta[inside, k], lw=0.8, label=name)
    bend.set_ylabel("bending modal amplitude (m)")
    tors.set_ylabel("torsion modal amplitude (rad)")
    for ax in (bend, tors):
        ax.set_xlabel(f"time (s), last {zoom[1] - zoom[0]:.2g} s")
        ax.legend(fontsize=6, ncol=5, loc="upper left")
    if spec is not None:
        ax_s.semilogy(spec.frequency_hz, np.maximum(spec.amplitude, 1e-8), lw=0.7, color="C1")
        ax_s.set_xlim(0, min(20.0, spec.frequency_hz[-1]))
        ax_s.set_xlabel(f"frequency (Hz); spectrum of the settled window {t[win][0]:.1f}-{t[-1]:.1f} s")
        ax_s.set_ylabel("twist amplitude (deg)")
    for ax in fig.axes:
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_with_controller(args, model, speed, limits) -> int:
    """simulate --controller: the nonlinear wing with the controller in the loop (`control.closed_loop`)."""
    from wing_sim.control.closed_loop import run_closed_loop
    from wing_sim.control.controller import load_controller
    from wing_sim.dynamics.simulator import Simulator

    if args.integrator != "fixed":
        raise ValueError("--controller: runs with the fixed integrator of the node only")
    if args.flap != "0":
        raise ValueError("--controller: the controller sets the flap; leave --flap out")
    if not math.isfinite(args.controller_on):
        raise ValueError(f"--controller-on: must be a time in s (negative: never), got {args.controller_on}")
    from wing_sim.disturbances.discrete import parse_gust
    from wing_sim.disturbances.gust_input import GustInput
    from wing_sim.disturbances.turbulence import parse_turbulence

    ctrl = load_controller(args.controller)
    gust = GustInput(args.dt, parse_turbulence(args.turbulence) if args.turbulence else None,
                     tuple(parse_gust(text) for text in args.gust))
    sim = Simulator(model, dt_s=args.dt, limits=limits, min_substeps=args.substeps)
    on = None if args.controller_on < 0 else args.controller_on
    history = run_closed_loop(sim, ctrl, args.duration, speed, kicks=((0.0, args.kick),), on_time_s=on,
                              gust=gust if gust.active else None)
    if args.output:
        history.save(args.output)
    summary = lco_summary(history.time_s, history.tip_deflection_m, history.tip_twist_rad, history.valid, args.window,
                          history.sensors[:, 3])
    twist_deg = np.degrees(np.abs(history.tip_twist_rad))
    last = history.time_s >= history.time_s[-1] - 1.0
    limit, rate_limit = sim.actuator.limit_rad, sim.actuator.rate_limit_rad_s
    result = {**summary, "controller": args.controller, "controller_on_s": args.controller_on,
              "final_time_s": float(history.time_s[-1]), "valid": history.valid, "reason": history.reason,
              "speed_mps": float(history.airspeed_mps[-1]), "peak_tip_twist_deg": float(twist_deg.max()),
              "last_second_peak_tip_twist_deg": float(twist_deg[last].max()),
              "peak_flap_rad": np.abs(history.flap_rad).max(0).tolist(),
              "peak_flap_rate_rad_s": np.abs(history.flap_rate_rad_s).max(0).tolist(),
              "flap_limit_rad": limit.tolist(), "flap_rate_limit_rad_s": rate_limit.tolist(),
              "ticks_at_deflection_limit": int(np.sum(np.any(np.abs(history.flap_rad) >= limit, axis=1))),
              "ticks_at_rate_limit": int(np.sum(np.any(np.abs(history.flap_rate_rad_s) >= rate_limit, axis=1))),
              "rms_root_bending_moment_nm": float(np.sqrt(np.mean(history.sensors[:, 3] ** 2))),
              "rms_flap_rad": np.sqrt(np.mean(history.flap_rad ** 2, axis=0)).tolist(),
              "rms_flap_rate_rad_s": np.sqrt(np.mean(history.flap_rate_rad_s ** 2, axis=0)).tolist(),
              "dt_s": args.dt}
    if args.plot:
        _plot_closed_loop(history, args.plot, f"{model.model.name}, U = {result['speed_mps']:g} m/s, controller "
                                              f"{args.controller} on at {args.controller_on:g} s")
    if args.json:
        print_json(result)
        return 0
    print(f"{model.model.name}: closed loop with {args.controller} (on at {args.controller_on:g} s), "
          f"U = {result['speed_mps']:g} m/s, {result['final_time_s']:.3f} s")
    print(f"  tip twist: peak {result['peak_tip_twist_deg']:.4f} deg, "
          f"last second {result['last_second_peak_tip_twist_deg']:.6f} deg; "
          f"flap peak {result['peak_flap_rad']} rad (limit {limit.tolist()}), rate {result['peak_flap_rate_rad_s']} rad/s "
          f"(limit {rate_limit.tolist()}); ticks at the deflection / rate limit {result['ticks_at_deflection_limit']} / "
          f"{result['ticks_at_rate_limit']}")
    if not history.valid:
        print(f"  stopped: {history.reason}")
    return 0


def _plot_closed_loop(history, path: str, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = history.time_s
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    axes[0].plot(t, np.degrees(history.tip_twist_rad), lw=0.7)
    axes[0].set_ylabel("tip twist (deg)")
    axes[1].plot(t, np.degrees(history.flap_rad), lw=0.7, label="flap")
    axes[1].plot(t, np.degrees(history.flap_command_rad), lw=0.5, ls="--", label="command")
    axes[1].set_ylabel("flap (deg)")
    axes[1].legend(fontsize=7)
    axes[2].plot(t, history.flap_rate_rad_s, lw=0.7, color="C2")
    axes[2].set_ylabel("flap rate (rad/s)")
    axes[2].set_xlabel("time (s)")
    axes[0].set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def parse_kick_times(text: str) -> list[float]:
    """'1,3,5' or 'START:STOP:STEP' (inclusive) -> kick instants, s (>= 0, increasing)."""
    try:
        if ":" in text:
            start, stop, step = (float(x) for x in text.split(":"))
            if not (step > 0 and stop >= start):
                raise ValueError
            times = np.arange(start, stop + 0.5 * step, step).tolist()
        else:
            times = [float(x) for x in text.split(",")]
        if any(t < 0 or not math.isfinite(t) for t in times) or any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError
    except ValueError:
        raise ValueError(f"--kick-times: expected T0,T1,... (increasing, >= 0) or START:STOP:STEP, got {text!r}") from None
    return times


def bag_parameters(args, model) -> dict:
    """The node parameters a recorder would store (wing_sim.param.<name>) for these options."""
    return {"wing": args.wing, "aero_model": model.aero.name, "bending_modes": args.modes[0],
            "torsion_modes": args.modes[1], "rate_hz": round(1.0 / args.dt), "real_time_factor": 0.0,
            "nonlinear_stiffness": not args.no_nonlinear_stiffness, "nonlinear_inertia": not args.no_nonlinear_inertia,
            "structural_damping": -1.0 if args.damping is None else args.damping}


def _run_bag(args, model, speed, flap_command, limits, gusts=(), turbulence=None) -> tuple:
    """The run of --bag: stepped like the node (w_g of the 1-cos gusts and the seeded turbulence on
    the run's clock, as the node's), written by wing_sim.bags.writer; (history view, info)."""
    from wing_sim.bags.writer import RunInputs, run_to_bag
    from wing_sim.disturbances.gust_input import GustInput
    from wing_sim.dynamics.simulator import Simulator

    kicks = parse_kick_times(args.kick_times) if args.kick_times else [0.0]
    sim = Simulator(model, dt_s=args.dt, limits=limits, min_substeps=args.substeps)
    inputs = RunInputs(speed if callable(speed) else (lambda t: speed),
                       flap_command if callable(flap_command) else (lambda t: flap_command),
                       tuple((t, args.kick) for t in kicks if args.kick), GustInput(args.dt, turbulence, gusts),
                       steady=not (callable(speed) or callable(flap_command)))
    import time

    start = time.perf_counter()
    out = run_to_bag(args.bag, sim, args.duration, inputs, parameters=bag_parameters(args, model))
    wall = time.perf_counter() - start
    tip = out["tip"]
    view = (tip[:, 0], tip[:, 1], tip[:, 2], out["valid"])
    info = {"substeps": sim.substeps, "h_lambda_max": sim.stability.h_lambda_max, "wall_time_s": wall,
            "nonlinear_stiffness": not args.no_nonlinear_stiffness, "nonlinear_inertia": not args.no_nonlinear_inertia,
            "valid": out["valid"], "reason": out["reason"], "final_time_s": float(tip[-1, 0]) if len(tip) else 0.0,
            "speed_mps": float(speed(float(tip[-1, 0]) if len(tip) else 0.0)) if callable(speed) else float(speed),
            "bag": {"path": str(args.bag), "counts": out["counts"],
                    "real_time_factor": (float(tip[-1, 0]) / wall) if len(tip) else 0.0}}
    return view, info


def run(args) -> int:
    from wing_sim.dynamics.runs import simulate

    limits = marching_limits(args)
    if args.kick_times is not None and not args.bag:
        raise ValueError("--kick-times: only with --bag (the offline run kicks once, at 0)")
    if args.bag and (args.output or args.plot or args.integrator != "fixed"):
        raise ValueError("--bag: the bag is the output; not with --output, --plot or --integrator reference")
    if args.output and not str(args.output).endswith((".csv", ".npz")):
        raise ValueError(f"--output: expected a .csv or .npz file name, got {args.output!r}")
    check_writable(args.output, "--output")
    if args.rerun:
        if args.bag or args.controller:
            raise ValueError("--rerun: not with --bag or --controller (`wing-sim bag rrd` converts a bag)")
        _check_rerun(args.rerun)
    speed = parse_schedule(args.speed, "--speed")
    flap = parse_schedule(args.flap, "--flap")
    if _extremes(speed)[0] < 0:
        raise ValueError(f"--speed: airspeeds must be non-negative, got {args.speed!r}")
    if not (args.rtol > 0 and math.isfinite(args.rtol)):
        raise ValueError(f"--rtol: must be a positive relative tolerance, got {args.rtol!r}")
    model = model_from_args(args, nonlinear_stiffness=not args.no_nonlinear_stiffness,
                            nonlinear_inertia=not args.no_nonlinear_inertia)
    if args.controller:
        return run_with_controller(args, model, speed, limits)
    _warn_saturated(model, flap, args.flap)
    if many_modes(args) and args.integrator == "fixed":
        tick_s = seconds_per_tick(model, args, _extremes(speed)[1])
        warn_if_heavy(args, tick_s * args.duration / args.dt, f"{args.duration:g} s of simulated time")
    n_flaps = model.n_flaps
    flap_command = (lambda t: np.full(n_flaps, flap(t))) if callable(flap) else np.full(n_flaps, flap)
    from wing_sim.disturbances.discrete import parse_gust
    from wing_sim.disturbances.turbulence import parse_turbulence

    gusts = tuple(parse_gust(text) for text in args.gust)
    turbulence = parse_turbulence(args.turbulence) if args.turbulence else None
    if (gusts or turbulence) and args.integrator != "fixed":
        raise ValueError("--gust / --turbulence: need --integrator fixed (the gust velocity is given per tick)")
    if args.bag:
        return _print_bag_run(args, model, *_run_bag(args, model, speed, flap_command, limits, gusts, turbulence))
    with progress(args, total=round(args.duration, 3), desc="simulate", unit=" s") as bar:
        advance = lambda t_s: bar.update(round(t_s - bar.n, 3))
        history = simulate(model, args.duration, speed, flap_command, kick_tip_velocity_mps=args.kick,
                           integrator=args.integrator, dt_s=args.dt, sample_dt_s=args.sample_dt, rtol=args.rtol,
                           atol=1e-12, limits=limits, min_substeps=args.substeps, gusts=gusts, turbulence=turbulence,
                           on_progress=None if bar.disable else advance)
    if args.output:
        history.save(args.output)
    if args.rerun:
        _log_rerun(args.rerun, model, history)
    summary = lco_summary(history.time_s, history.tip_deflection_m, history.tip_twist_rad, history.valid, args.window,
                          history.root_bending_moment_nm)
    info = history.info
    result = {**summary, "final_time_s": float(history.time_s[-1]), "valid": history.valid, "reason": history.reason,
              "speed_mps": float(history.airspeed_mps[-1]), "modes": list(args.modes), "aero_model": model.aero.name,
              "integrator": args.integrator, "dt_s": args.dt, "substeps": info["substeps"],
              "h_lambda_max": info["h_lambda_max"], "nonlinear_stiffness": info["nonlinear_stiffness"],
              "nonlinear_inertia": info["nonlinear_inertia"], "kick_tip_velocity_mps": args.kick,
              "wall_time_s": info["wall_time_s"], "peaks": response_peaks(history),
              "gusts": [asdict(g) for g in gusts], "turbulence": asdict(turbulence) if turbulence else None}
    if args.plot:
        label = f"{model.model.name} {model.aero.name} P={args.modes[0]} Q={args.modes[1]}, U = {result['speed_mps']:g} m/s"
        plot_history(history, args.plot, label, args.window)
    if args.json:
        print_json(result)
        return 0
    print(f"{model.model.name}: {model.aero.name}, P={args.modes[0]} Q={args.modes[1]}, U = {result['speed_mps']:g} m/s, "
          f"{args.integrator} integrator (dt {args.dt:g} s x {info['substeps']} sub-steps), "
          f"{result['final_time_s']:.3f} s simulated in {info['wall_time_s']:.1f} s")
    if not history.valid:
        print(f"  stopped: {history.reason}")
    if gusts or turbulence:
        pk = result["peaks"]
        print("  peaks: " + ", ".join(f"{name} {pk[name]['min']:.4g}..{pk[name]['max']:.4g}" for name in pk if pk[name]))
    if summary["window_s"] is not None:
        w = summary["window_s"]
        print(f"  settled window {w[0]:.2f}-{w[1]:.2f} s: growth ratio (twist) {summary['growth_ratio']['tip_twist']:.4f}")
    lco = summary["lco"]
    if lco is not None:
        print(f"  LCO: tip deflection amplitude {lco['tip_deflection_amplitude_m']:.4f} m, tip twist amplitude "
              f"{lco['tip_twist_amplitude_deg']:.3f} deg, {lco['frequency_hz']:.4f} Hz, "
              f"{'periodic' if lco['periodic'] else 'not periodic'}"
              + (f" (period {lco['period_multiplicity']})" if lco["period_multiplicity"] else ""))
    elif summary["decayed"]:
        print("  decayed: no LCO")
    else:
        print("  not settled (still growing, or stopped): no LCO measured")
    return 0


def _check_rerun(spec: str) -> None:
    """--rerun refused before the run: an unknown sink or an unwritable save path."""
    from wing_sim.viz.sink import check_save_path, parse_sink

    try:
        sink = parse_sink(spec)
        if sink.kind == "save":
            check_save_path(sink.path)
    except (ValueError, OSError) as exc:
        raise ValueError(f"--rerun: {str(exc).removeprefix('rerun: ')}") from None


def _log_rerun(spec: str, model, history) -> None:
    """The offline run on a rerun sink with the node's layout (`WingStream.log_history`)."""
    from wing_sim.viz.rerun_stream import open_sink

    basis = model.structure.basis
    stream = open_sink(spec, wing=model.model, n_bending=basis.n_bending, n_torsion=basis.n_torsion)
    if stream is not None:
        with stream:
            stream.log_history(history, model.gust_states)


def _print_bag_run(args, model, view, info) -> int:
    summary = lco_summary(*view, window_fraction=args.window)
    result = {**summary, "final_time_s": info["final_time_s"], "valid": info["valid"], "reason": info["reason"],
              "speed_mps": info["speed_mps"], "modes": list(args.modes), "aero_model": model.aero.name,
              "integrator": "fixed", "dt_s": args.dt, "substeps": info["substeps"], "h_lambda_max": info["h_lambda_max"],
              "nonlinear_stiffness": info["nonlinear_stiffness"], "nonlinear_inertia": info["nonlinear_inertia"],
              "kick_tip_velocity_mps": args.kick, "wall_time_s": info["wall_time_s"], "bag": info["bag"]}
    if args.json:
        print_json(result)
        return 0
    bag = info["bag"]
    print(f"{model.model.name}: {model.aero.name}, P={args.modes[0]} Q={args.modes[1]}, {result['final_time_s']:.3f} s "
          f"simulated in {info['wall_time_s']:.1f} s ({bag['real_time_factor']:.1f}x real time), bag {bag['path']}: "
          f"{sum(bag['counts'].values())} messages on {len(bag['counts'])} topics")
    if not info["valid"]:
        print(f"  stopped: {info['reason']}")
    lco = summary["lco"]
    if lco is not None:
        print(f"  LCO: tip deflection amplitude {lco['tip_deflection_amplitude_m']:.4f} m, tip twist amplitude "
              f"{lco['tip_twist_amplitude_deg']:.3f} deg, {lco['frequency_hz']:.4f} Hz")
    elif summary["decayed"]:
        print("  decayed: no LCO")
    return 0
