"""wing_sim_node's command line (--help, --version, a missing parameter file) and its kick reply
(issue 17). Real processes and a real node on this run's ROS domain."""
from __future__ import annotations

import os
import subprocess
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from wing_sim.ros.node import WingSimNode
from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import qos, topics

NODE = f"wing_sim_cli{os.getpid()}"


def _run(venv_exe, *args, timeout=30):
    start = time.monotonic()
    out = subprocess.run([venv_exe, *args], capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    return out, time.monotonic() - start


@pytest.fixture
def exe():
    import sys
    from pathlib import Path

    return lambda name: str(Path(sys.prefix) / "bin" / name)


def test_help_prints_usage_and_every_parameter_without_starting_a_node(exe):
    out, _ = _run(exe("wing_sim_node"), "--help")
    assert out.returncode == 0 and out.stdout.startswith("usage: wing_sim_node")
    for name in ("rate_hz", "publish_clock", "airspeed_slew_rate", "rerun"):
        assert f"\n  {name} " in out.stdout
    assert "[wing_sim]" not in out.stderr + out.stdout      # no node log line: nothing started


@pytest.mark.parametrize("name", ["wing_sim_node", "wing_sim_recorder", "wing_sim_demo", "wing-sim"])
def test_every_executable_has_version_and_help(exe, name):
    version, _ = _run(exe(name), "--version")
    assert version.returncode == 0 and version.stdout.strip().startswith(f"{name} 0.")
    usage, _ = _run(exe(name), "--help")
    assert usage.returncode == 0 and "usage:" in usage.stdout


def test_demo_help_says_what_it_does_in_full_sentences(exe):
    out, _ = _run(exe("wing_sim_demo"), "--help")
    assert "crosses the flutter speed, recorded, with a short summary" in " ".join(out.stdout.split())


def test_a_missing_parameter_file_is_one_line(exe, tmp_path):
    missing = tmp_path / "nope.yaml"
    out, _ = _run(exe("wing_sim_node"), "--ros-args", "--params-file", str(missing))
    assert out.returncode == 2
    assert out.stderr.strip() == f"wing_sim_node: error: --params-file {missing}: no such file"


def test_the_kick_reply_states_the_airspeed_while_it_slews():
    import threading

    context = rclpy.Context()
    rclpy.init(context=context)
    node = WingSimNode(NODE, context=context, parameter_overrides=[
        Parameter("real_time_factor", value=0.0), Parameter("airspeed_slew_rate", value=5.0)])
    probe = rclpy.create_node("kick_probe", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe)
    running = True
    spinner = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.01) for _ in iter(lambda: running, False)],
                               daemon=True)
    spinner.start()
    try:
        airspeed = probe.create_publisher(Float64, topics.fully_qualified(topics.AIRSPEED, NODE), qos.profile(topics.AIRSPEED))
        kick = probe.create_client(Trigger, topics.fully_qualified(topics.KICK, NODE))
        deadline = time.monotonic() + 30
        node.run(until=lambda n: (airspeed.get_subscription_count() > 0 and kick.service_is_ready())
                 or time.monotonic() > deadline)
        airspeed.publish(cv.airspeed_msg(30.0))
        node.run(until=lambda n: n.ticks >= 1000 or time.monotonic() > deadline)   # 1 s at 5 m/s^2: ~5 m/s
        future = kick.call_async(Trigger.Request())
        node.run(until=lambda n: future.done() or time.monotonic() > deadline + 30)
        message = future.result().message
        assert future.result().success
        assert "still slewing to 30.00 m/s at 5 m/s^2" in message
        speed = float(message.split("airspeed ")[1].split(" m/s")[0])
        assert 3.0 < speed < 7.0
    finally:
        running = False
        spinner.join(2.0)
        executor.shutdown(0.5)
        probe.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
