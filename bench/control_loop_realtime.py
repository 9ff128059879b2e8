"""Real-time closed loop (not lockstep): wing_sim_node at real_time_factor 1, 1 kHz, 36 m/s, with
wing_sim_controller in a second process. Kicks the tip, records 20 s of simulated time; reports the
tip twist after the kick and the loop latency the node measures (publishing tick k -> arrival of the
command stamped k; `command_latency_ms_*` diagnostics) and the lockstep-free command lag in ticks.

    flock /tmp/wing_sim_heavy.lock .venv/bin/python bench/control_loop_realtime.py [--duration 20]
"""
from __future__ import annotations

import argparse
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
from std_srvs.srv import Trigger

from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import qos, topics

REPO = Path(__file__).resolve().parent.parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="simulated s after the kick")
    parser.add_argument("--controller", default=str(REPO / "config" / "controllers" / "flutter_lqg_36.npz"))
    args = parser.parse_args()
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    name = f"wing_sim_rt{os.getpid()}"
    node = subprocess.Popen([sys.executable, "-m", "wing_sim.ros.node", "--ros-args", "-r", f"__node:={name}",
                             "-p", "initial_airspeed:=36.0", "-p", "airspeed_slew_rate:=0.0"], env=env)
    ctrl = subprocess.Popen([sys.executable, "-m", "wing_sim.ros.controller", "--ros-args", "-r", f"__node:=c{name}",
                             "-p", f"controller_file:={args.controller}", "-p", f"wing_node:={name}"], env=env)
    rclpy.init()
    probe = Node("rt_probe")
    fq = lambda e: topics.fully_qualified(e, name)
    tips, diags, inputs = [], [], []
    probe.create_subscription(JointState, fq(topics.TIP_STATE), tips.append, qos.profile("recording"))
    probe.create_subscription(JointState, fq(topics.APPLIED_INPUTS), inputs.append, qos.profile("recording"))
    probe.create_subscription(DiagnosticArray, "/diagnostics", diags.append, qos.profile(topics.DIAGNOSTICS))
    kick = probe.create_client(Trigger, fq(topics.KICK))
    executor = SingleThreadedExecutor()
    executor.add_node(probe)
    stop = threading.Event()
    thread = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.01) for _ in iter(stop.is_set, True)])
    thread.start()
    try:
        assert kick.wait_for_service(30.0)
        deadline = time.monotonic() + 30.0
        while probe.count_subscribers(fq(topics.TIP_IMU)) < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(2.0)
        kick.call_async(Trigger.Request())
        t_kick = cv.seconds(tips[-1])
        while cv.seconds(tips[-1]) < t_kick + args.duration:
            time.sleep(0.1)
        time.sleep(1.5)                      # one more diagnostics status
    finally:
        stop.set()
        thread.join()
        for proc in (ctrl, node):
            proc.send_signal(signal.SIGINT)
            proc.wait(10)
        rclpy.try_shutdown()
    states = sorted((cv.tip_state_from_msg(m) for m in tips), key=lambda s: s.time_s)
    t = np.array([s.time_s for s in states])
    twist = np.degrees(np.array([s.tip_twist_rad for s in states]))
    after = t > t_kick
    last = t > t_kick + args.duration - 5.0
    records = [r for d in diags for r in cv.diagnostics_from_msg(d) if r.name == f"{name}: {topics.DIAGNOSTIC_NAME}"]
    lat = [(r.number("command_latency_ms_p50"), r.number("command_latency_ms_p99"), r.number("command_latency_ms_max"))
           for r in records if r.number("sim_time_s") > t_kick + 1.0]
    lat = np.array(lat)
    print(f"kick at {t_kick:.3f} s; tip twist peak after it {np.abs(twist[after]).max():.4f} deg, "
          f"last 5 s {np.abs(twist[last]).max():.5f} deg")
    print(f"command latency per 1 s status: p50 median {np.median(lat[:, 0]):.3f} ms, p99 median "
          f"{np.median(lat[:, 1]):.3f} ms, worst max {lat[:, 2].max():.3f} ms over {len(lat)} statuses")
    print(f"real_time_factor achieved (median) {np.median([r.number('real_time_factor') for r in records[1:]]):.3f}; "
          f"load average {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
