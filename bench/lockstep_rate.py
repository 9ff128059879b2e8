"""Lockstep speed: ticks/s of wing_sim_node (lockstep, real_time_factor 0, 36 m/s) with
wing_sim_controller in a second process, for one or more source trees (e.g. this one and an
export of an older commit: the before/after of a change under the same load), against the DDS
round trip of two bare rclpy processes (ping-pong of a JointState with the command QoS: the floor
a lockstep tick cannot go below). Runs are interleaved (tree A, tree B, ..., repeated).

    git archive BASE | tar -x -C /tmp/base      # a baseline tree
    flock /tmp/wing_sim_heavy.lock .venv/bin/python bench/lockstep_rate.py --tree . --tree /tmp/base [--fifo 20]

Each run: start both processes (node paused), wait until they are connected, resume, let 1 s pass,
then count the node's ticks over --window s of wall time (its /diagnostics `ticks`, between two
statuses). --fifo P: every process of the bench (this one, the echo, node and controller) under
SCHED_FIFO P (root). Results: bench/results/lockstep_rate.json and .md (--output).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import RESULTS, machine_info  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
PING, PONG = "/lockstep_rate/ping", "/lockstep_rate/pong"


def _env(tree: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    env["PYTHONPATH"] = str(tree)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return env


def _spawn(args: list[str], tree: Path, fifo: int) -> subprocess.Popen:
    """A python child with `tree` first on its path (cwd outside any tree: -m would put cwd first)."""
    prefix = ["chrt", "-f", str(fifo)] if fifo else []
    return subprocess.Popen(prefix + [sys.executable, *args], env=_env(tree), cwd="/",
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _stop(*procs: subprocess.Popen) -> None:
    for proc in procs:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()


def _echo() -> int:
    """The ping-pong's echo process: every message on PING goes back on PONG."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from wing_sim_msgs_py import qos

    rclpy.init()
    node = rclpy.create_node(f"lockstep_rate_echo_{os.getpid()}")
    pub = node.create_publisher(JointState, PONG, qos.profile("command"), event_callbacks=qos.publisher_events())
    node.create_subscription(JointState, PING, pub.publish, qos.profile("command"),
                             event_callbacks=qos.subscription_events())
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    rclpy.try_shutdown()
    os._exit(0)


def round_trip(n: int, fifo: int) -> dict:
    """n ping-pong round trips with an echo process: round trips/s and the p50/p99 of one (ms)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from wing_sim_msgs_py import qos

    echo = _spawn([str(Path(__file__).resolve()), "--echo"], REPO, fifo)
    node = rclpy.create_node(f"lockstep_rate_ping_{os.getpid()}")
    pub = node.create_publisher(JointState, PING, qos.profile("command"), event_callbacks=qos.publisher_events())
    got: list[float] = []
    msg = JointState(name=["flap_1"], position=[0.0])

    def on_pong(_):
        got.append(time.perf_counter())
        if len(got) < n:
            pub.publish(msg)

    node.create_subscription(JointState, PONG, on_pong, qos.profile("command"), event_callbacks=qos.subscription_events())
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        end = time.monotonic() + 60.0
        while (pub.get_subscription_count() < 1 or node.count_publishers(PONG) < 1) and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        for _ in range(40):                       # the echo's own matching of this node's endpoints
            executor.spin_once(timeout_sec=0.05)
        t0 = time.perf_counter()
        pub.publish(msg)
        end = time.monotonic() + 120.0
        while len(got) < n and time.monotonic() < end:
            executor.spin_once(timeout_sec=1.0)
    finally:
        executor.shutdown(0.1)
        node.destroy_node()
        _stop(echo)
    d = np.diff([t0] + got) * 1e3
    return {"round_trips": len(got), "per_s": len(got) / (got[-1] - t0), "p50_ms": float(np.median(d)),
            "p99_ms": float(np.percentile(d, 99))}


def lockstep_run(tree: Path, window_s: float, fifo: int, controller: str) -> dict:
    """One lockstep run of `tree`'s node and controller: ticks/s over window_s of wall time."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import SetBool

    from wing_sim_msgs_py import conversions as cv
    from wing_sim_msgs_py import qos, topics

    name = f"lockstep_rate{os.getpid()}_{int(time.monotonic() * 1000) % 100000}"
    node = _spawn(["-m", "wing_sim.ros.node", "--ros-args", "-r", f"__node:={name}", "-p", "real_time_factor:=0.0",
                   "-p", "lockstep:=true", "-p", "start_paused:=true", "-p", "initial_airspeed:=36.0",
                   "-p", "airspeed_slew_rate:=0.0", "-p", "lockstep_timeout_s:=5.0", "-p", "kick_tip_velocity:=0.5"],
                  tree, fifo)
    ctrl = _spawn(["-m", "wing_sim.ros.controller", "--ros-args", "-r", f"__node:=c{name}",
                   "-p", f"controller_file:={controller}", "-p", f"wing_node:={name}"], tree, fifo)
    probe = rclpy.create_node(f"p{name}")
    fq = lambda e: topics.fully_qualified(e, name)
    statuses: list[tuple[float, float, float]] = []   # (wall s, ticks, lockstep timeouts)

    def on_diag(msg):
        for r in cv.diagnostics_from_msg(msg):
            if r.name == f"{name}: {topics.DIAGNOSTIC_NAME}":
                statuses.append((time.monotonic(), r.number("ticks"), r.number("lockstep_timeouts")))

    probe.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, on_diag, qos.profile(topics.DIAGNOSTICS))
    pause = probe.create_client(SetBool, fq(topics.PAUSE))
    executor = SingleThreadedExecutor()
    executor.add_node(probe)

    def spin_until(condition, timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while not condition() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.02)
        return condition()

    try:
        if not (spin_until(pause.service_is_ready, 60.0)
                and spin_until(lambda: probe.count_publishers(fq(topics.CONTROL_SURFACES_STAMPED)) >= 1
                               and probe.count_subscribers(fq(topics.TIP_IMU)) >= 1, 60.0)):
            raise RuntimeError(f"{tree}: node/controller did not connect")
        spin_until(lambda: False, 2.0)            # the node's own matching of the controller's publisher
        future = pause.call_async(SetBool.Request(data=False))
        spin_until(future.done, 10.0)
        spin_until(lambda: False, 1.0)
        n0 = len(statuses)
        spin_until(lambda: len(statuses) > n0, 5.0)
        first = statuses[-1]
        spin_until(lambda: statuses[-1][0] >= first[0] + window_s, window_s + 10.0)
        last = statuses[-1]
    finally:
        executor.shutdown(0.1)
        probe.destroy_node()
        _stop(ctrl, node)
    return {"tree": str(tree), "ticks": last[1] - first[1], "wall_s": last[0] - first[0],
            "ticks_per_s": (last[1] - first[1]) / (last[0] - first[0]), "lockstep_timeouts": last[2]}


def markdown(meta: dict, trip: dict, runs: list[dict], trees: list[str]) -> str:
    lines = ["# Lockstep speed (bench/lockstep_rate.py)", "",
             f"{meta['date_utc']}, commit {meta.get('git_commit', '?')}, load average {meta['load_average_start']} "
             f"(start) / {meta['load_average_end']} (end), "
             f"{'SCHED_FIFO ' + str(meta['fifo']) if meta['fifo'] else 'SCHED_OTHER'}, {meta['cpu_count']} cores.", "",
             f"DDS round trip (two rclpy processes, ping-pong): {trip['per_s']:.0f} round trips/s, p50 "
             f"{trip['p50_ms']:.3f} ms, p99 {trip['p99_ms']:.3f} ms ({trip['round_trips']} round trips).", "",
             "| tree | runs | ticks/s (median) | ticks/s (each run) | ms per tick | round trips per tick | timeouts |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    medians = {}
    for tree in trees:
        mine = [r for r in runs if r["tree"] == tree]
        rate = float(np.median([r["ticks_per_s"] for r in mine]))
        medians[tree] = rate
        each = ", ".join(f"{r['ticks_per_s']:.0f}" for r in mine)
        lines.append(f"| {tree} | {len(mine)} | {rate:.0f} | {each} | "
                     f"{1e3 / rate:.2f} | {trip['per_s'] / rate:.2f} | {sum(r['lockstep_timeouts'] for r in mine):g} |")
    if len(trees) > 1:
        lines += ["", f"Ratio {trees[0]} / {trees[1]}: {medians[trees[0]] / medians[trees[1]]:.2f}x (medians)."]
    return "\n".join(lines) + "\n"


def main() -> int:
    if sys.argv[1:] == ["--echo"]:
        return _echo()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", default=None, help="source tree to run (repeat; default: this one)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per tree (default 3)")
    parser.add_argument("--window", type=float, default=5.0, help="wall s counted per run (default 5)")
    parser.add_argument("--fifo", type=int, default=0, help="SCHED_FIFO priority of the children (0: none)")
    parser.add_argument("--round-trips", type=int, default=2000)
    parser.add_argument("--controller", default=str(REPO / "config" / "controllers" / "flutter_lqg_36.npz"))
    parser.add_argument("--output", default=str(RESULTS / "lockstep_rate.json"))
    args = parser.parse_args()
    trees = [str(Path(t).resolve()) for t in (args.tree or [str(REPO)])]
    for tree in trees:
        if not (Path(tree) / "wing_sim" / "ros" / "node.py").exists():
            parser.error(f"--tree {tree}: not a wing_sim source tree (no wing_sim/ros/node.py)")
    import rclpy

    if args.fifo:     # the ping side of the round trip too
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.fifo))
    meta = machine_info()
    meta.update(load_average_start=[round(x, 2) for x in os.getloadavg()], fifo=args.fifo, trees=trees)
    rclpy.init()
    try:
        trip = round_trip(args.round_trips, args.fifo)
        runs = []
        for _ in range(args.repeat):
            for tree in trees:
                runs.append(lockstep_run(Path(tree), args.window, args.fifo, args.controller))
                print(f"{tree}: {runs[-1]['ticks_per_s']:.0f} ticks/s", flush=True)
    finally:
        rclpy.try_shutdown()
    meta["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
    out = Path(args.output)
    out.write_text(json.dumps({"meta": meta, "round_trip": trip, "runs": runs}, indent=2) + "\n")
    text = markdown(meta, trip, runs, trees)
    out.with_suffix(".md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
