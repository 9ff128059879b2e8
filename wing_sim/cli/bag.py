"""wing-sim bag: recorded runs (rosbag2 bags from wing_sim_recorder or ros2 bag).

  info PATH      topics, types, counts, rates, duration
  csv PATH       one CSV per wing topic (contract field names, SI units)
  rrd PATH       a rerun .rrd with the live layout (3D wing, time series on sim_time)
  analyze PATH   LCO amplitude, frequency and spectrum of the recorded tip motion (simulate's keys)
  flutter PATH   flutter speed from a kicked airspeed ramp (damping of the critical mode between kicks)
  recover PATH   rebuild a complete bag from an interrupted (SIGKILLed) recording
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from wing_sim.cli.common import print_json

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="bag_command", metavar="ACTION", required=True)
    p = sub.add_parser("info", help="summary of a bag")
    p.add_argument("path", help="bag directory (or its .mcap file)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")

    p = sub.add_parser("csv", help="export the wing topics to CSV files")
    p.add_argument("path", help="bag directory")
    p.add_argument("-o", "--output", default=None, help="directory for the CSV files (default <bag>_csv)")
    p.add_argument("--topics", nargs="+", default=None, help="recorded topic names (default every wing topic)")
    p.add_argument("--json", action="store_true", help="print the written files as JSON")

    p = sub.add_parser("rrd", help="convert to a rerun recording (.rrd)")
    p.add_argument("path", help="bag directory")
    p.add_argument("-o", "--output", default=None, help="the .rrd file (default <bag>.rrd)")
    p.add_argument("--wing", default=None,
                   help="wing preset or YAML for the 3D view (default: the node's recorded `wing` parameter)")
    p.add_argument("--exaggeration", type=float, default=1.0, help="drawing scale of deflection and twist (default 1)")
    p.add_argument("--wing-rate", type=float, default=30.0, help="3D frames per simulated second (default 30)")
    p.add_argument("--json", action="store_true", help="print the output path as JSON")

    p = sub.add_parser("analyze", help="LCO analysis of the recorded tip deflection and twist")
    p.add_argument("path", help="bag directory")
    p.add_argument("--topic", default=None, help="the tip_state topic (default: found by name)")
    p.add_argument("--window", type=float, default=0.25, help="settled final window, fraction of the record (default 0.25)")
    p.add_argument("--spectrum", metavar="FILE.csv", default=None, help="write the window's amplitude spectrum")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="plot tip history and spectrum")
    p.add_argument("--interpolate", action="store_true",
                   help="fill missing ticks by linear interpolation (default: refuse a record with gaps)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")

    p = sub.add_parser("flutter", help="flutter speed from a kicked airspeed ramp (flight-flutter-test style)")
    p.add_argument("path", help="bag directory")
    p.add_argument("--frequency-hint", type=float, default=None, metavar="RAD_S",
                   help="expected frequency of the critical mode, rad/s (default: the least damped mode of the first window)")
    p.add_argument("--degree", type=int, choices=(1, 2), default=1, help="polynomial degree of the damping fit (default 1)")
    p.add_argument("--fit-below", type=float, default=0.03, metavar="ZETA",
                   help="fit the windows whose damping ratio is below this (default 0.03)")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="damping ratio and frequency vs airspeed")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")

    p = sub.add_parser("recover", help="rebuild a complete bag from a killed recording")
    p.add_argument("path", help="bag directory or .mcap file")
    p.add_argument("-o", "--output", default=None, help="new bag directory (default <bag>_recovered)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def run(args) -> int:
    return {"info": _info, "csv": _csv, "rrd": _rrd, "analyze": _analyze, "recover": _recover,
            "flutter": _flutter}[args.bag_command](args)


def _stamped_per_tick(summary) -> list[str]:
    from wing_sim.bags.reading import endpoint_for
    from wing_sim_msgs_py import topics

    return [t.name for t in summary.topics if endpoint_for(t.name, t.type) in topics.PER_TICK_TOPICS]


def _info(args) -> int:
    from wing_sim.bags.losses import bag_stamp_gaps, losses_from_custom_data
    from wing_sim.bags.reading import summarize

    summary = summarize(args.path)
    lost = losses_from_custom_data(summary.custom_data)
    gaps = bag_stamp_gaps(args.path, _stamped_per_tick(summary))
    if args.json:
        print_json({**summary.to_dict(), "lost_messages": lost, "stamp_gaps": {k: g.to_dict() for k, g in gaps.items()}})
        return 0
    print(f"bag:       {summary.path} ({summary.storage}, written by {summary.ros_distro or '?'})")
    print(f"duration:  {summary.duration_s:.3f} s")
    print(f"messages:  {summary.message_count}")
    width = max((len(t.name) for t in summary.topics), default=5)
    for t in summary.topics:
        rate = f"{t.rate_hz:9.2f} Hz" if t.rate_hz is not None else "        - Hz"
        print(f"  {t.name:<{width}}  {t.type:<36} {t.count:>9}  {rate}")
    dropped = summary.custom_data.get("wing_sim.dropped_messages")
    if dropped is not None:
        print(f"recorder dropped {dropped} messages (full queue)")
    if lost is not None:
        where = ", ".join(f"{n} on {name}" for name, n in lost.items() if n)
        print(f"lost before the recorder: {sum(lost.values())} messages" + (f" ({where})" if where else "")
              + " (publication sequence gaps)")
    else:
        print("lost before the recorder: not counted by the recorder that wrote this bag")
    for name, g in gaps.items():
        if g.missing:
            print(f"stamp gaps: {name}: {g.missing} ticks missing in {g.gaps} gaps (longest {g.longest_s * 1e3:.0f} ms, "
                  f"step {g.step_s * 1e3:g} ms)")
        else:
            print(f"stamp gaps: {name}: none (an unbroken {g.step_s * 1e3:g} ms sequence)")
    return 0


def _csv(args) -> int:
    from wing_sim.bags.tables import write_csv

    out = args.output or str(Path(args.path).resolve()) + "_csv"
    files = write_csv(args.path, out, args.topics)
    if args.json:
        print_json({"files": [str(f) for f in files]})
    else:
        for f in files:
            print(f)
    return 0


def _rrd(args) -> int:
    from wing_sim.bags.rrd import to_rrd

    if not (math.isfinite(args.exaggeration) and args.exaggeration > 0):
        raise ValueError(f"--exaggeration: must be > 0, got {args.exaggeration!r}")
    out = args.output or str(Path(args.path).resolve()) + ".rrd"
    path = to_rrd(args.path, out, wing=args.wing, exaggeration=args.exaggeration, wing_rate_hz=args.wing_rate)
    if args.json:
        print_json({"rrd": str(path)})
    else:
        print(path)
    return 0


def _analyze(args) -> int:
    from wing_sim.bags.analysis import analyze_lco, tip_history

    if not 0 < args.window <= 1:
        raise ValueError(f"--window: a fraction in (0, 1], got {args.window!r}")
    result = analyze_lco(args.path, args.topic, window_fraction=args.window, interpolate=args.interpolate)
    spec = result["spectrum"]
    if args.spectrum:
        data = np.column_stack([spec["frequency_hz"], spec["tip_deflection_m"], spec["tip_twist_rad"]])
        np.savetxt(args.spectrum, data, delimiter=",", header="frequency_hz,tip_deflection_m,tip_twist_rad",
                   comments="")
    if args.plot:
        _plot(tip_history(args.path, args.topic, uniform=True), result, args.plot)
    if args.json:
        if not args.spectrum:
            result = {**result, "spectrum": _spectrum_peaks(spec)}
        else:
            result = {**result, "spectrum": {"file": args.spectrum}}
        print_json(result)
        return 0
    print(f"{result['topic']}: {result['samples']} samples, t = {result['final_time_s']:.3f} s at the end"
          + (f", {result['missing_samples']} missing samples interpolated" if result["missing_samples"] else ""))
    window = result.get("window_s")
    if window:
        print(f"  settled window   {window[0]:.2f} - {window[1]:.2f} s")
    lco = result["lco"]
    if lco is None:
        state = "decayed" if result["decayed"] else "no settled limit cycle"
        print(f"  {state}; amplitude {result['amplitude']['tip_deflection_m']:.4g} m, "
              f"{result['amplitude']['tip_twist_deg']:.4g} deg")
    else:
        print(f"  LCO: tip deflection amplitude {lco['tip_deflection_amplitude_m']:.4f} m, "
              f"tip twist amplitude {lco['tip_twist_amplitude_deg']:.3f} deg, {lco['frequency_hz']:.4f} Hz, "
              f"{'periodic' if lco['periodic'] else 'not periodic'}")
    return 0


def _spectrum_peaks(spec: dict, count: int = 5) -> dict:
    """The `count` largest spectral lines of the twist (local maxima), for JSON output."""
    f = np.asarray(spec["frequency_hz"])
    a = np.asarray(spec["tip_twist_rad"])
    k = np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1
    k = k[np.argsort(a[k])[::-1][:count]]
    return {"tip_twist_peaks": [{"frequency_hz": float(f[i]), "amplitude_rad": float(a[i])} for i in sorted(k)]}


def _plot(hist, result: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    spec = result["spectrum"]
    fig, axes = plt.subplots(3, 1, figsize=(8, 8))
    axes[0].plot(hist.time_s, hist.tip_deflection_m, lw=0.7)
    axes[0].set_ylabel("tip deflection (m)")
    axes[1].plot(hist.time_s, np.degrees(hist.tip_twist_rad), lw=0.7, color="C1")
    axes[1].set_ylabel("tip twist (deg)")
    axes[1].set_xlabel("simulated time (s)")
    axes[2].semilogy(spec["frequency_hz"], np.maximum(np.degrees(spec["tip_twist_rad"]), 1e-8), lw=0.7, color="C1")
    axes[2].set_xlim(0, min(20.0, float(spec["frequency_hz"][-1])))
    axes[2].set_xlabel("frequency (Hz), settled window")
    axes[2].set_ylabel("twist amplitude (deg)")
    axes[0].set_title(f"{result['topic']}: " + ("LCO" if result["lco"] else "no LCO"))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _flutter(args) -> int:
    from wing_sim.bags.flutter import bag_flutter, plot_damping

    if not args.fit_below > 0:
        raise ValueError(f"--fit-below: a damping ratio > 0, got {args.fit_below!r}")
    if args.frequency_hint is not None and not args.frequency_hint > 0:
        raise ValueError(f"--frequency-hint: a frequency > 0 rad/s, got {args.frequency_hint!r}")
    est, rec = bag_flutter(args.path, frequency_hint_rad_s=args.frequency_hint, degree=args.degree,
                           fit_below_damping=args.fit_below)
    if args.plot:
        plot_damping(est, args.plot, f"{Path(args.path).name}: damping of the critical mode between kicks")
    if args.json:
        print_json({**est.to_dict(), "kicks": int(rec.kick_times_s.size), "samples": int(rec.time_s.size)})
        return 0
    print(f"{args.path}: {rec.kick_times_s.size} kicks, {rec.time_s.size} ticks, airspeed "
          f"{rec.airspeed_mps.min():.2f}..{rec.airspeed_mps.max():.2f} m/s")
    print("  airspeed m/s   frequency rad/s   damping ratio")
    for w in est.windows:
        mark = " *" if w.airspeed_mps in est.fit_airspeeds_mps else ""
        print(f"  {w.airspeed_mps:12.2f}   {w.frequency_rad_s:15.3f}   {w.damping_ratio:13.4f}{mark}")
    print(f"flutter speed estimate {est.flutter_speed_mps:.3f} ± {est.flutter_speed_std_mps:.3f} m/s (1σ, "
          f"{len(est.fit_airspeeds_mps)} windows marked * fitted), critical mode at {est.flutter_frequency_rad_s:.2f} rad/s")
    return 0


def _recover(args) -> int:
    from wing_sim.bags.recover import recover_bag

    report = recover_bag(args.path, args.output)
    if args.json:
        print_json(report.to_dict())
        return 0
    print(f"recovered {report.total} messages into {report.output} "
          f"({report.bytes_recovered} of {report.file_size} bytes were complete records)")
    for topic, n in report.messages.items():
        print(f"  {topic:<32} {n:>9}")
    if report.stopped_by:
        print(f"  reading stopped at: {report.stopped_by}")
    return 0
