"""wing_sim_demo (`make run`): the node on the default wing with an airspeed schedule that crosses
the flutter speed, recorded, with a short summary. `--scenario flutter-suppression` (`make run
ARGS="--scenario flutter-suppression"`) runs the closed-loop scenario instead
(wing_sim.ros.suppression_demo: wing_sim_controller in lockstep, LCO, capture, gust-load alleviation).

What runs (a small ROS graph of three processes plus this driver):
- `wing_sim_node` with config/wing_sim.yaml, real_time_factor 0 (as fast as the machine allows),
  started paused, publishing /clock (publish_clock), writing a rerun recording
  (out/demo/wing_sim.rrd) when rerun_stream is available;
- `wing_sim_recorder --use-sim-time` writing the rosbag2 bag out/demo/bag (MCAP): its message times
  are simulated time (the latest /clock at reception), as the message headers are;
- this driver node: once the recorder is subscribed it resumes the node, then follows the
  simulated time (stamps of ~/tip_state, its only per-tick subscription) and publishes the airspeed
  schedule on ~/airspeed and calls ~/kick at the kick times. It reads no clock of its own, so it
  does not subscribe to /clock (use_sim_time stays false): every reader of a per-tick topic makes
  each of the node's writes dearer (docs/recording.md, "What limits the free run").
Every time of the demo is thus the simulated one (docs/ros_interface.md, "Simulated time").

Schedule (simulated time): 25 m/s until 5 s, linear ramp to 36 m/s at 40 s, hold to the end
(60 s by default); a 0.2 m/s tip-velocity kick every 2 s until the hold starts, so that each kick
shows decay below the flutter speed and growth above it. 36 m/s stays below the linear divergence
speed of hale (about 37 m/s), so the end state is a clean limit cycle.

Summary (printed and out/demo/summary.json): the linear flutter/divergence speeds of the model, the
flutter speed identified from the bag as in a flight flutter test (wing_sim.bags.flutter: damping of
the critical mode between kicks, extrapolated to zero, with its standard error), what the bag holds
(ticks, losses), the LCO tip twist and deflection amplitudes (half peak-to-peak over the last 8 s)
from the received data and from the bag (wing_sim.bags.tools.analyze_lco), and the library's
offline LCO at the hold airspeed.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from wing_sim.presets import params_file

ROOT = Path(__file__).resolve().parents[2]

__all__ = ["AirspeedSchedule", "kick_times", "take_all", "take_waiting", "fresh_outputs", "main"]

AIRSPEED_STEP_MPS = 0.01
"""The driver sends the scheduled airspeed rounded to this (a new command every ~32 ms of the ramp;
the node slews between them at airspeed_slew_rate). At 0.001 m/s it sent one every ~3 ticks: each
send and its intake by the node and the recorder cost more CPU than any other message of the run."""
PASS_S = 0.005
"""Wall seconds per pass of the driver's loop: each pass takes every tip_state message that arrived
since (no executor wake-up per message)."""
EXECUTOR_S = 0.02
"""Wall seconds between the driver loop's executor rounds (kick answers, /diagnostics, the
recorder's progress); the passes between take tip_state without one (a round builds the wait set of
every entity of the node)."""


class AirspeedSchedule:
    """Piecewise-linear airspeed (m/s) of simulated time t (s): hold u0 until t_ramp_s, ramp to u1
    at t_hold_s, hold u1."""

    def __init__(self, u0_mps=25.0, u1_mps=36.0, t_ramp_s=5.0, t_hold_s=40.0):
        if not (0 <= u0_mps and 0 <= u1_mps and 0 <= t_ramp_s < t_hold_s):
            raise ValueError("schedule: need speeds >= 0 and 0 <= t_ramp_s < t_hold_s")
        self.u0, self.u1, self.t0, self.t1 = float(u0_mps), float(u1_mps), float(t_ramp_s), float(t_hold_s)

    def __call__(self, t_s: float) -> float:
        return float(np.interp(t_s, [self.t0, self.t1], [self.u0, self.u1]))


def kick_times(first_s: float, every_s: float, until_s: float) -> list[float]:
    """Kick instants (simulated s): first_s, first_s + every_s, ... before until_s."""
    return [float(t) for t in np.arange(first_s, until_s, every_s)]


class _TailWatch:
    """Before the recorder is stopped: the node's final simulated time (its first /diagnostics status
    saying paused) and the recorder's progress reports. The last messages of a fast run can still be
    on their way (a reliable DDS writer repairs lost samples on its heartbeat, seconds later); the
    recorder is stopped only once it reports every per-tick topic written up to the final time."""

    def __init__(self, node, fq):
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import TimeReference

        from wing_sim_msgs_py import conversions as cv
        from wing_sim_msgs_py import qos, topics

        self.final_s = None
        self.written_s = None
        self.recorders = 0         # recorders the node says it hears (its /diagnostics)

        def on_diag(msg):
            for rec in cv.diagnostics_from_msg(msg):
                if rec.values.get("paused") == "true" and "sim_time_s" in rec.values:
                    self.final_s = rec.number("sim_time_s")
                if "recorders" in rec.values:
                    self.recorders = int(rec.number("recorders"))

        def on_progress(msg):
            self.written_s = cv.recorder_progress_from_msg(msg).written_time_s

        node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, on_diag, qos.profile(topics.DIAGNOSTICS))
        node.create_subscription(TimeReference, fq(topics.RECORDER_PROGRESS), on_progress, qos.profile(topics.RECORDER_PROGRESS))

    def wait(self, executor, timeout_s: float) -> bool:
        """Spin until the recorder has written up to the node's final time (True) or timeout_s (False).
        Call after the pause request has been answered: only statuses from then on count."""
        self.final_s = None
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
            if self.final_s is not None and self.written_s is not None and self.written_s >= self.final_s - 1e-9:
                return True
        return False


def take_all(subscription) -> None:
    """Make each callback of `subscription` also take every message already waiting (one executor
    pass per message cannot keep up with a free-running node)."""
    callback = subscription.callback

    def each(msg):
        callback(msg)
        for _ in range(1000):
            with subscription.handle:
                taken = subscription.handle.take_message(subscription.msg_type, False)
            if taken is None:
                break
            callback(taken[0])

    subscription.callback = each


def take_waiting(subscriptions) -> int:
    """Take every message the subscriptions already hold (up to 1000 each) and hand each to its
    callback (CDR bytes for a raw subscription), without an executor pass; returns how many were taken."""
    n = 0
    for sub in subscriptions:
        for _ in range(1000):
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                break
            sub.callback(taken[0])
            n += 1
    return n


def fresh_outputs(out_dir: Path, bag: str, rrd: str) -> tuple[Path, Path, Path]:
    """(out_dir, bag folder, .rrd path): out_dir created and made absolute, the bag folder and the
    .rrd of a previous run in it removed."""
    out_dir.mkdir(parents=True, exist_ok=True)
    out_dir = out_dir.resolve()
    bag_dir, rrd_path = out_dir / bag, out_dir / rrd
    if bag_dir.exists():
        shutil.rmtree(bag_dir)
    rrd_path.unlink(missing_ok=True)
    return out_dir, bag_dir, rrd_path


def _child_env() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("CI", "1")   # no rerun analytics
    return env


def _available(module: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(module) is not None


def _stop(proc: subprocess.Popen | None, name: str, timeout_s: float = 20.0) -> int | None:
    if proc is None or proc.poll() is not None:
        return None if proc is None else proc.returncode
    proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout_s)
    except subprocess.TimeoutExpired:
        print(f"demo: {name} did not stop in {timeout_s} s; killing it", file=sys.stderr)
        proc.kill()
        return proc.wait()


def run_demo(out_dir: Path, duration_s: float, real_time_factor: float, record: bool, rerun: bool) -> dict:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    from std_srvs.srv import SetBool, Trigger

    from wing_sim.realtime.pacing import ExecutorPoll
    from wing_sim_msgs_py import conversions as cv
    from wing_sim_msgs_py import qos, topics

    schedule = AirspeedSchedule()
    every_s = 2.0
    kicks = kick_times(1.0, every_s, schedule.t1)
    out_dir, bag_dir, rrd_path = fresh_outputs(out_dir, "bag", "wing_sim.rrd")
    env = _child_env()
    node_cmd = [sys.executable, "-m", "wing_sim.ros.node", "--ros-args", "--params-file", str(params_file()),
                "-p", "publish_clock:=true",
                "-p", f"real_time_factor:={float(real_time_factor)}", "-p", f"initial_airspeed:={schedule(0.0)}",
                "-p", "start_paused:=true", "-p", "diagnostics_rate_hz:=2.0"]
    if rerun:
        node_cmd += ["-p", f"rerun:=save:{rrd_path}"]
    fq = lambda e: topics.fully_qualified(e)

    rclpy.init()
    driver = rclpy.create_node("wing_sim_demo")
    airspeed_pub = driver.create_publisher(Float64, fq(topics.AIRSPEED), qos.profile(topics.AIRSPEED))
    kick = driver.create_client(Trigger, fq(topics.KICK))
    pause = driver.create_client(SetBool, fq(topics.PAUSE))
    lock = threading.Lock()
    samples: list[tuple[float, float, float, float]] = []   # t, airspeed commanded, twist, deflection
    latest = {"t": -1.0, "airspeed": float("nan"), "twist": 0.0, "deflection": 0.0}

    # raw subscriptions decoded by rosbags' compiled CDR reader: a third of rclpy's cost per message
    from rosbags.typesys import Stores, get_typestore

    decode = get_typestore(Stores.ROS2_JAZZY).deserialize_cdr

    def on_tip(data):
        s = cv.tip_state_from_msg(decode(data, topics.TIP_STATE.type))
        with lock:
            latest.update(t=s.time_s, twist=s.tip_twist_rad, deflection=s.tip_deflection_m)
            samples.append((s.time_s, latest["airspeed"], s.tip_twist_rad, s.tip_deflection_m))

    per_tick = [driver.create_subscription(JointState, fq(topics.TIP_STATE), on_tip, qos.profile("recording"), raw=True)]
    tail = _TailWatch(driver, fq)
    executor = SingleThreadedExecutor()
    executor.add_node(driver)
    procs: dict[str, subprocess.Popen] = {}
    result: dict = {}
    try:
        print(f"demo: starting wing_sim_node (real_time_factor {real_time_factor}, paused until everyone is connected)")
        procs["node"] = subprocess.Popen(node_cmd, env=env)
        if record:
            procs["recorder"] = subprocess.Popen([sys.executable, "-m", "wing_sim.ros.recorder", "-o", str(bag_dir),
                                                  "--use-sim-time"], env=env)
        subscribers = 2 if record else 1
        deadline = time.monotonic() + 60.0
        while not (pause.service_is_ready() and kick.service_is_ready()
                   and driver.count_subscribers(fq(topics.TIP_STATE)) >= subscribers
                   and (not record or tail.recorders >= 1)      # the node hears the recorder: it waits for it
                   and driver.count_subscribers(fq(topics.DIAGNOSTICS)) >= subscribers - 1
                   and airspeed_pub.get_subscription_count() > 0):
            executor.spin_once(timeout_sec=0.05)
            for name, proc in procs.items():
                if proc.poll() is not None:
                    raise RuntimeError(f"{name} exited with code {proc.returncode} during start-up")
            if time.monotonic() > deadline:
                raise RuntimeError("the node/recorder did not come up within 60 s")
        time.sleep(0.3)   # let the recorder's subscriptions match every topic
        future = pause.call_async(SetBool.Request(data=False))
        executor.spin_until_future_complete(future, 10.0)
        print(f"demo: running {duration_s:.0f} s of simulated time: 25 m/s, ramp to 36 m/s over 5..40 s, hold; kicks every 2 s")
        wall0 = time.monotonic()
        next_kick, last_cmd, last_print, poll = 0, None, -10.0, ExecutorPoll(EXECUTOR_S)
        while True:
            started = time.monotonic()
            if poll.due(started):
                executor.spin_once(timeout_sec=0.0)
            take_waiting(per_tick)
            with lock:
                t = latest["t"]
            if t >= duration_s:
                break
            if procs["node"].poll() is not None:
                raise RuntimeError(f"wing_sim_node exited with code {procs['node'].returncode}")
            command = round(round(schedule(max(t, 0.0)) / AIRSPEED_STEP_MPS) * AIRSPEED_STEP_MPS, 6)
            if command != last_cmd:
                airspeed_pub.publish(cv.airspeed_msg(command))
                last_cmd = command
                with lock:
                    latest["airspeed"] = command   # what the node applies, slewing at most 2 ms behind
            if next_kick < len(kicks) and t >= kicks[next_kick]:
                kick.call_async(Trigger.Request())
                next_kick += 1
            if t - last_print >= 10.0 and np.isfinite(latest["airspeed"]):
                last_print = t
                with lock:
                    print(f"demo: t = {t:5.1f} s  airspeed {latest['airspeed']:.2f} m/s"
                          f"  tip twist {np.degrees(latest['twist']):+6.2f} deg"
                          f"  tip deflection {latest['deflection']:+.3f} m", flush=True)
            time.sleep(max(0.0, PASS_S - (time.monotonic() - started)))
        wall = time.monotonic() - wall0
        future = pause.call_async(SetBool.Request(data=True))
        executor.spin_until_future_complete(future, 10.0)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
            take_waiting(per_tick)
        if record:
            result["recorder_caught_up"] = tail.wait(executor, 30.0)
        result["wall_time_s"] = round(wall, 2)
    finally:
        codes = {name: _stop(procs.get(name), name) for name in ("recorder", "node")}
        executor.shutdown(1.0)
        driver.destroy_node()
        rclpy.try_shutdown()
    result["exit_codes"] = codes
    with lock:
        data = np.array(samples).reshape(-1, 4)
    order = np.argsort(data[:, 0])
    data = data[order]
    result.update(summarize(data, schedule, kicks, every_s, duration_s))
    if record and bag_dir.exists():
        result["bag"] = str(bag_dir)
        try:
            from wing_sim.bags.tools import analyze_lco

            lco = analyze_lco(bag_dir, window_fraction=8.0 / duration_s)
            result["bag_lco"] = {k: lco[k] for k in ("lco", "decayed", "final_time_s", "samples", "missing_samples") if k in lco}
        except Exception as exc:  # the summary still stands on the received data
            result["bag_lco_error"] = f"{type(exc).__name__}: {exc}"
        result.update(_bag_findings(bag_dir, out_dir))
    if rerun and rrd_path.exists():
        result["rrd"] = str(rrd_path)
    return result


def _bag_findings(bag_dir: Path, out_dir: Path) -> dict:
    """What the bag holds (tip_state ticks, stamp gaps, counted losses) and the flutter speed
    identified from it (damping-vs-airspeed plot next to the bag)."""
    out: dict = {}
    try:
        from wing_sim.bags.flutter import bag_flutter, plot_damping
        from wing_sim.bags.losses import bag_stamp_gaps, losses_from_custom_data
        from wing_sim.bags.tools import bag_custom_data, find_topic, summarize
        from wing_sim_msgs_py import topics

        tip = find_topic(bag_dir, topics.TIP_STATE)
        count = {t.name: t.count for t in summarize(bag_dir).topics}.get(tip, 0)
        gaps = bag_stamp_gaps(bag_dir, [tip])[tip]
        lost = losses_from_custom_data(bag_custom_data(bag_dir))
        out["bag_tip_state"] = {"ticks": count, "missing": gaps.missing, "gaps": gaps.gaps,
                                "lost_before_recorder": None if lost is None else sum(lost.values())}
        est, _ = bag_flutter(bag_dir)
        plot_damping(est, out_dir / "flutter_damping.png", "demo bag: damping of the critical mode between kicks")
        out["bag_flutter"] = {"flutter_speed_mps": est.flutter_speed_mps, "flutter_speed_std_mps": est.flutter_speed_std_mps,
                              "flutter_frequency_rad_s": est.flutter_frequency_rad_s,
                              "windows_fitted": len(est.fit_airspeeds_mps), "plot": str(out_dir / "flutter_damping.png")}
    except Exception as exc:  # the rest of the summary still stands
        out["bag_flutter_error"] = f"{type(exc).__name__}: {exc}"
    return out


def summarize(data: np.ndarray, schedule: AirspeedSchedule, kicks, every_s: float, duration_s: float) -> dict:
    """Onset and LCO amplitudes from received samples (columns t, airspeed, twist, deflection)."""
    from wing_sim.analysis.flutter import flutter_analysis
    from wing_sim.dynamics.runs import simulate
    from wing_sim.dynamics.simulator import Simulator

    t, u, twist, deflection = data.T if data.size else (np.zeros(0),) * 4
    sim = Simulator.from_params()
    linear = flutter_analysis(sim.model, track=False)
    out = {"samples_received": int(t.size), "final_time_s": float(t[-1]) if t.size else 0.0,
           "linear_flutter_speed_mps": linear.flutter_speed_mps,
           "linear_flutter_frequency_rad_s": linear.flutter_frequency_rad_s,
           "linear_divergence_speed_mps": linear.divergence_speed_mps}
    window = t >= duration_s - 8.0
    if np.count_nonzero(window) > 100:
        out["lco"] = {"window_s": [round(duration_s - 8.0, 3), round(float(t[-1]), 3)],
                      "airspeed_mps": float(np.median(u[window])),
                      "tip_twist_amplitude_deg": float(np.degrees(0.5 * np.ptp(twist[window]))),
                      "tip_deflection_amplitude_m": float(0.5 * np.ptp(deflection[window]))}
    offline = simulate(sim.model, 12.0, schedule.u1, kick_tip_velocity_mps=0.5, sample_dt_s=0.001)
    w = offline.time_s >= 4.0
    out["offline_lco"] = {"airspeed_mps": schedule.u1, "window_s": [4.0, 12.0],
                          "tip_twist_amplitude_deg": float(np.degrees(0.5 * np.ptp(offline.tip_twist_rad[w]))),
                          "tip_deflection_amplitude_m": float(0.5 * np.ptp(offline.tip_deflection_m[w]))}
    return out


def print_summary(result: dict) -> None:
    print("\n=== wing_sim demo summary ===")
    print(f"linear flutter speed {result['linear_flutter_speed_mps']:.2f} m/s "
          f"({result['linear_flutter_frequency_rad_s']:.2f} rad/s), divergence {result['linear_divergence_speed_mps']:.2f} m/s")
    f = result.get("bag_flutter")
    if f:
        print(f"flutter speed identified from the bag: {f['flutter_speed_mps']:.2f} ± {f['flutter_speed_std_mps']:.2f} m/s "
              f"(1σ; damping of the {f['flutter_frequency_rad_s']:.1f} rad/s mode between kicks, {f['windows_fitted']} "
              f"windows fitted; plot {f['plot']})")
    elif "bag_flutter_error" in result:
        print(f"flutter identification from the bag failed: {result['bag_flutter_error']}")
    b = result.get("bag_tip_state")
    if b:
        lost = "not counted" if b["lost_before_recorder"] is None else b["lost_before_recorder"]
        print(f"bag: {b['ticks']} tip_state ticks, {b['missing']} missing in {b['gaps']} stamp gaps, "
              f"{lost} messages lost before the recorder")
    lco, ref = result.get("lco"), result["offline_lco"]
    if lco:
        print(f"LCO at {lco['airspeed_mps']:.2f} m/s over t = {lco['window_s'][0]:.0f}..{lco['window_s'][1]:.0f} s: "
              f"tip twist amplitude {lco['tip_twist_amplitude_deg']:.2f} deg, "
              f"tip deflection {lco['tip_deflection_amplitude_m']:.3f} m")
    print(f"offline library run (wing_sim.dynamics.runs.simulate) at {ref['airspeed_mps']:.1f} m/s: "
          f"tip twist {ref['tip_twist_amplitude_deg']:.2f} deg, "
          f"tip deflection {ref['tip_deflection_amplitude_m']:.3f} m")
    bag = result.get("bag_lco", {}).get("lco")
    if bag:
        print(f"from the bag (wing_sim.bags.tools.analyze_lco): tip twist {bag['tip_twist_amplitude_deg']:.2f} deg, "
              f"tip deflection {bag['tip_deflection_amplitude_m']:.3f} m, {bag['frequency_hz']:.3f} Hz")
    elif "bag_lco_error" in result:
        print(f"bag analysis failed: {result['bag_lco_error']}")
    print(f"received {result['samples_received']} tip states up to t = {result['final_time_s']:.2f} s "
          f"in {result.get('wall_time_s', float('nan')):.1f} s wall")
    for key in ("bag", "rrd"):
        if key in result:
            print(f"{key}: {result[key]}")


def main(argv=None) -> int:
    from wing_sim import package_version

    description, _, details = __doc__.partition("\n\n")
    parser = argparse.ArgumentParser(prog="wing_sim_demo", description=" ".join(description.split()), epilog=details,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    parser.add_argument("--scenario", choices=("flutter-onset", "flutter-suppression"), default="flutter-onset",
                        help="flutter-onset: the airspeed ramp through the flutter speed (default); "
                             "flutter-suppression: the controller in lockstep (LCO, capture, turbulence with/without)")
    parser.add_argument("--phases", default=None, metavar="OPEN,ON,SETTLE,TURBULENCE",
                        help="flutter-suppression: simulated seconds of its phases (default 6,8,2,30)")
    parser.add_argument("--duration", type=float, default=60.0, help="simulated seconds (default 60)")
    parser.add_argument("--real-time-factor", type=float, default=0.0, help="0 = as fast as possible (default)")
    parser.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    parser.add_argument("--no-record", action="store_true", help="do not run wing_sim_recorder")
    parser.add_argument("--no-rerun", action="store_true", help="do not write the rerun recording")
    args = parser.parse_args(argv)
    if args.scenario == "flutter-suppression":
        return _suppression(parser, args)
    if args.phases is not None:
        parser.error("--phases: only with --scenario flutter-suppression")
    if not args.duration > 40.0:
        parser.error("--duration must be > 40 s (the ramp ends at 40 s)")
    record = not args.no_record and _available("wing_sim.ros.recorder")
    rerun = not args.no_rerun and _available("wing_sim.viz.rerun_stream")
    if not args.no_record and not record:
        print("demo: wing_sim.ros.recorder not available: no bag recorded")
    if not args.no_rerun and not rerun:
        print("demo: wing_sim.viz.rerun_stream not available: no .rrd written")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("CI", "1")
    out = Path(args.out)
    result = run_demo(out, args.duration, args.real_time_factor, record, rerun)
    (out / "summary.json").write_text(json.dumps(result, indent=2, default=float) + "\n")
    print_summary(result)
    print(f"summary: {out / 'summary.json'}")
    ok = result.get("lco") is not None and all(c in (0, None) for c in result["exit_codes"].values())
    return 0 if ok else 1


def _suppression(parser, args) -> int:
    """`--scenario flutter-suppression` (wing_sim.ros.suppression_demo)."""
    from wing_sim.ros.suppression_demo import Phases, print_scenario_summary, run_scenario

    try:
        values = [float(x) for x in args.phases.split(",")] if args.phases else []
        phases = Phases(*values) if len(values) in (0, 4) else None
    except ValueError as exc:
        parser.error(f"--phases: {exc}")
    if phases is None:
        parser.error(f"--phases: four durations OPEN,ON,SETTLE,TURBULENCE in s, got {args.phases!r}")
    record = not args.no_record and _available("wing_sim.ros.recorder")
    rerun = not args.no_rerun and _available("wing_sim.viz.rerun_stream")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("CI", "1")
    out = Path(args.out)
    result = run_scenario(out, phases, record, rerun, _child_env(), take_all, _stop)
    (out / "summary_flutter_suppression.json").write_text(json.dumps(result, indent=2, default=float) + "\n")
    print_scenario_summary(result)
    print(f"summary: {out / 'summary_flutter_suppression.json'}")
    return 0 if all(c in (0, None) for c in result["exit_codes"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
