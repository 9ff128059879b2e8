"""Real-time closed loop (not lockstep): wing_sim_node at real_time_factor 1, 1 kHz, 36 m/s (above the
32.66 m/s flutter speed), with wing_sim_controller (config/controllers/flutter_lqg_36.npz) in a
second process. The node starts paused; once the controller is connected it runs 2 s, is kicked
(kick_tip_velocity 0.5 m/s, the kick that grows into the 7.9 deg LCO open loop) and runs --duration
simulated seconds more. Reported: the tip twist after the kick (peak, and the largest over the
last 5 s), the loop latency the node measures (publishing the state of tick k -> arrival of the
command stamped k, `command_latency_ms_*` of its /diagnostics, 1 s windows), the achieved
real-time factor, overruns, and the controller's commands, saturations and dropped ticks.

    flock /tmp/wing_sim_heavy.lock .venv/bin/python bench/control_loop_realtime.py [--duration 20] [--fifo 20]

--fifo P runs both processes under SCHED_FIFO P (root; chrt), the probe at P - 1. Results: bench/results/control_loop_realtime.json
and .md (--output).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import RESULTS, machine_info  # noqa: E402

from wing_sim.ros.demo import take_all  # noqa: E402
from wing_sim_msgs_py import conversions as cv  # noqa: E402
from wing_sim_msgs_py import qos, topics  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
SETTLE_S = 2.0          # simulated s stepped before the kick
AIRSPEED_MPS = 36.0


def _child_env() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return env


def _spawn(args: list[str], fifo: int) -> subprocess.Popen:
    prefix = ["chrt", "-f", str(fifo)] if fifo else []
    return subprocess.Popen(prefix + [sys.executable, *args], env=_child_env())


class _Probe:
    """Subscriptions of the run (tip states, applied inputs, /diagnostics) spun on a thread."""

    def __init__(self, name: str):
        self.node = Node(f"rt_probe_{os.getpid()}")
        self.fq = lambda e: topics.fully_qualified(e, name)
        self.tips, self.inputs, self.diags = [], [], []
        # each callback also takes what is waiting: one executor round per message cannot keep up with 2 kHz
        take_all(self.node.create_subscription(JointState, self.fq(topics.TIP_STATE), self.tips.append,
                                               qos.profile("recording")))
        take_all(self.node.create_subscription(JointState, self.fq(topics.APPLIED_INPUTS), self.inputs.append,
                                               qos.profile("recording")))
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, self.diags.append,
                                      qos.profile(topics.DIAGNOSTICS))
        self.kick = self.node.create_client(Trigger, self.fq(topics.KICK))
        self.pause = self.node.create_client(SetBool, self.fq(topics.PAUSE))
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self._executor.spin_once(timeout_sec=0.01)

    def wait_for(self, condition, timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if condition():
                return True
            time.sleep(0.02)
        return condition()

    def call(self, client, request) -> None:
        future = client.call_async(request)
        if not self.wait_for(future.done, 10.0):
            raise RuntimeError(f"service call {client.srv_name}: no answer within 10 s")
        if not future.result().success:
            raise RuntimeError(f"service call {client.srv_name} refused: {future.result().message}")

    def sim_time_s(self) -> float:
        """The node's simulated time as far as received (s; -1 before the first tip state)."""
        return cv.seconds(self.tips[-1]) if self.tips else -1.0

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        self._executor.shutdown(0.1)
        self.node.destroy_node()


def _records(diags, status: str):
    return [r for d in diags for r in cv.diagnostics_from_msg(d) if r.name == status]


def run(duration_s: float, controller: str, fifo: int) -> dict:
    name = f"wing_sim_rt{os.getpid()}"
    node = _spawn(["-m", "wing_sim.ros.node", "--ros-args", "-r", f"__node:={name}",
                   "-p", f"initial_airspeed:={AIRSPEED_MPS}", "-p", "airspeed_slew_rate:=0.0",
                   "-p", "start_paused:=true", "-p", "real_time_factor:=1.0", "-p", "rate_hz:=1000"], fifo)
    ctrl = _spawn(["-m", "wing_sim.ros.controller", "--ros-args", "-r", f"__node:=c{name}",
                   "-p", f"controller_file:={controller}", "-p", f"wing_node:={name}"], fifo)
    rclpy.init()
    probe = _Probe(name)
    try:
        if not (probe.kick.wait_for_service(60.0) and probe.pause.wait_for_service(60.0)):
            raise RuntimeError("wing_sim_node did not come up within 60 s")
        if not probe.wait_for(lambda: probe.node.count_publishers(probe.fq(topics.CONTROL_SURFACES_STAMPED)) >= 1
                              and probe.node.count_subscribers(probe.fq(topics.TIP_IMU)) >= 1, 60.0):
            raise RuntimeError("wing_sim_controller did not connect within 60 s")
        probe.call(probe.pause, SetBool.Request(data=False))
        if not probe.wait_for(lambda: probe.sim_time_s() >= SETTLE_S, 60.0):
            raise RuntimeError("the node did not step")
        probe.call(probe.kick, Trigger.Request())
        t_kick = probe.sim_time_s()
        if not probe.wait_for(lambda: probe.sim_time_s() >= t_kick + duration_s, 3.0 * duration_s + 30.0):
            raise RuntimeError("the node fell far behind real time")
        status_count = len(probe.diags)
        probe.wait_for(lambda: len(probe.diags) > status_count + 2, 5.0)   # the last window's statuses
    finally:
        probe.close()
        for proc in (ctrl, node):
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
        rclpy.try_shutdown()
    return summarize(probe, name, t_kick, duration_s)


def summarize(probe: _Probe, name: str, t_kick: float, duration_s: float) -> dict:
    """Twist after the kick, latency windows, pacing and controller counters of a finished run."""
    states = sorted((cv.tip_state_from_msg(m) for m in probe.tips), key=lambda s: s.time_s)
    t = np.array([s.time_s for s in states])
    twist_deg = np.degrees(np.array([s.tip_twist_rad for s in states]))
    after = t > t_kick
    last = t > t_kick + duration_s - 5.0
    inputs = sorted((cv.applied_inputs_from_msg(m) for m in probe.inputs), key=lambda a: a.time_s)
    flap_deg = np.degrees(np.array([np.max(np.abs(a.flap_rad)) for a in inputs if a.time_s > t_kick]))
    node_status = _records(probe.diags, f"{name}: {topics.DIAGNOSTIC_NAME}")
    windows = [r for r in node_status if r.number("sim_time_s") > t_kick + 1.0
               and r.values.get("command_latency_ms_p50") not in (None, "none")]
    lat = np.array([(r.number("command_latency_ms_p50"), r.number("command_latency_ms_p99"),
                     r.number("command_latency_ms_max")) for r in windows]).reshape(-1, 3)
    ctrl_status = _records(probe.diags, f"c{name}: controller")
    last_ctrl = ctrl_status[-1].values if ctrl_status else {}
    final = node_status[-1] if node_status else None
    return {
        "airspeed_mps": AIRSPEED_MPS, "kick_at_s": t_kick, "duration_after_kick_s": duration_s,
        "tip_states_received": int(t.size), "ticks_missing": int(round((t[-1] - t[0]) * 1000)) + 1 - int(t.size),
        "tip_twist_peak_after_kick_deg": float(np.abs(twist_deg[after]).max()),
        "tip_twist_max_last_5s_deg": float(np.abs(twist_deg[last]).max()),
        "flap_peak_deg": float(flap_deg.max()) if flap_deg.size else None,
        "latency_windows": int(len(lat)),
        "latency_ms_p50_median": float(np.median(lat[:, 0])) if len(lat) else None,
        "latency_ms_p99_median": float(np.median(lat[:, 1])) if len(lat) else None,
        "latency_ms_p99_worst": float(lat[:, 1].max()) if len(lat) else None,
        "latency_ms_max": float(lat[:, 2].max()) if len(lat) else None,
        "real_time_factor_median": float(np.median([r.number("real_time_factor") for r in windows])) if windows else None,
        "overruns": final.number("overruns") if final else None,
        "schedule_resyncs": final.number("schedule_resyncs") if final else None,
        "lag_ms_p99_worst": float(max(r.number("lag_ms_p99") for r in windows)) if windows else None,
        "node_accepted_flap_commands": final.number("accepted_flap_commands") if final else None,
        "controller_commands_sent": last_ctrl.get("commands_sent"),
        "controller_saturated_commands": last_ctrl.get("saturated_commands"),
        "controller_incomplete_ticks_dropped": last_ctrl.get("incomplete_ticks_dropped"),
    }


def _f(value, spec: str) -> str:
    """A number in `spec`, or 'none' (no sample: e.g. no command answered a tick still remembered)."""
    return "none" if value is None else format(float(value), spec)


def markdown(result: dict, meta: dict, fifo: int) -> str:
    r = result
    return "\n".join([
        "# Real-time 1 kHz closed loop at 36 m/s (bench/control_loop_realtime.py)", "",
        f"{meta['date_utc']}, commit {meta.get('git_commit', '?')}, load average {meta['load_average_start']} "
        f"(start) / {meta['load_average_end']} (end), {'SCHED_FIFO ' + str(fifo) if fifo else 'SCHED_OTHER'}, "
        f"{meta['cpu_count']} cores.", "",
        "wing_sim_node (real_time_factor 1, 1 kHz) and wing_sim_controller (flutter_lqg_36.npz) in two processes; "
        f"kick {_f(r['kick_at_s'], '.3f')} s, then {_f(r['duration_after_kick_s'], 'g')} s.", "",
        "| quantity | value |", "| --- | --- |",
        f"| tip twist peak after the kick | {_f(r['tip_twist_peak_after_kick_deg'], '.4f')} deg |",
        f"| tip twist, largest over the last 5 s | {_f(r['tip_twist_max_last_5s_deg'], '.5f')} deg |",
        f"| flap peak | {_f(r['flap_peak_deg'], '.3f')} deg |",
        f"| loop latency p50 (median of {r['latency_windows']} 1 s windows) | {_f(r['latency_ms_p50_median'], '.3f')} ms |",
        f"| loop latency p99 (median / worst window) | {_f(r['latency_ms_p99_median'], '.3f')} / {_f(r['latency_ms_p99_worst'], '.3f')} ms |",
        f"| loop latency max | {_f(r['latency_ms_max'], '.3f')} ms |",
        f"| achieved real-time factor (median) | {_f(r['real_time_factor_median'], '.3f')} |",
        f"| pacing lag p99 (worst window), overruns, resyncs | {_f(r['lag_ms_p99_worst'], '.3f')} ms, {_f(r['overruns'], 'g')}, "
        f"{_f(r['schedule_resyncs'], 'g')} |",
        f"| controller: commands sent, saturated, incomplete ticks dropped | {r['controller_commands_sent']}, "
        f"{r['controller_saturated_commands']}, {r['controller_incomplete_ticks_dropped']} |",
        f"| node: stamped commands accepted | {_f(r['node_accepted_flap_commands'], 'g')} |",
        f"| tip states received (missing ticks) | {r['tip_states_received']} ({r['ticks_missing']}) |", "",
        "Latency: wall time from the node publishing the state of tick k to the arrival of the controller's "
        "command stamped k (the node's `command_latency_ms_*`); the command applies at the first tick the "
        "node steps after its arrival (1 tick = 1 ms).", ""])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="simulated s after the kick (default 20)")
    parser.add_argument("--controller", default=str(REPO / "config" / "controllers" / "flutter_lqg_36.npz"))
    parser.add_argument("--fifo", type=int, default=0, help="SCHED_FIFO priority of both processes (0: none)")
    parser.add_argument("--output", default=str(RESULTS / "control_loop_realtime.json"))
    args = parser.parse_args()
    if not args.duration > 5.0:
        parser.error("--duration must be > 5 s (the last 5 s are reported)")
    if args.fifo:     # the probe too: at a high load it would fall behind 2000 messages/s
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(max(1, args.fifo - 1)))
    meta = machine_info()
    meta["load_average_start"] = [round(x, 2) for x in os.getloadavg()]
    result = run(args.duration, args.controller, args.fifo)
    meta["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
    meta["fifo"] = args.fifo
    out = Path(args.output)
    out.write_text(json.dumps({"meta": meta, "result": result}, indent=2) + "\n")
    text = markdown(result, meta, args.fifo)
    out.with_suffix(".md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
