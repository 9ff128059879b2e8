"""Cost of publishing wing_sim_node's per-tick state messages (tip_state, modal_state, tip_pose,
root_loads, tip_imu, applied_inputs + /clock) three ways, in one process, interleaved over --rounds
rounds so that a shared machine's load hits them alike:
- `messages`: the conversions' rclpy builders (cv.*_msg) and Publisher.publish(msg), built anew;
- `refilled`: state_messages.StateMessages as of --refilled-from (9f35e90: made once, refilled in
  place) and publish(msg);
- `bytes`: conversions.StateBytes templates and Publisher.publish(bytes).
The publishers use the contract's QoS and are matched by a wing_sim_recorder process writing a bag
(a reliable reader, as in `make run`); the states are a real run's (hale 5+5, 33 m/s, kicked).

Per mode: publishing time per tick (mean, p50, p99) and the ratios to `bytes` per round.

    ROS_DOMAIN_ID=111 .venv/bin/python bench/state_publish.py            # 5 rounds x 2000 ticks
Results: bench/results/state_publish.json.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT)]


def _states(n_ticks: int):
    from wing_sim.control.sensors import SensorModel
    from wing_sim.realtime.parameters import PARAMETER_DEFAULTS, build_simulator

    sim = build_simulator({**PARAMETER_DEFAULTS, "initial_airspeed": 33.0})
    sensors = SensorModel(sim.model)
    sim.kick(tip_velocity_mps=0.5)
    out = []
    for _ in range(n_ticks):
        sim.step(33.0, np.zeros(sim.n_flaps))
        out.append((sim.state(), sensors.measure(sim)))
    return sim, sensors, out


def _publish_messages(pub, st, reading, noise, span_m, n_bending):
    """The node's publishing before the CDR templates (rclpy messages)."""
    from wing_sim_msgs_py import conversions as cv
    from wing_sim_msgs_py import topics

    t = cv.stamp(st.time_s)
    pub[topics.TIP_STATE.name].publish(cv.tip_state_msg(
        t, st.tip_deflection_m, st.tip_twist_rad, st.tip_deflection_rate_mps, st.tip_twist_rate_rad_s))
    pub[topics.MODAL_STATE.name].publish(cv.modal_state_msg(t, st.eta, st.eta_d, n_bending))
    pub[topics.TIP_POSE.name].publish(cv.tip_pose_msg(t, span_m, st.tip_deflection_m, st.tip_twist_rad))
    pub[topics.ROOT_LOADS.name].publish(cv.root_loads_msg(t, st.root_shear_n, reading.root_bending_moment_nm,
                                                          st.root_torsion_nm))
    pub[topics.TIP_IMU.name].publish(cv.tip_imu_msg(
        t, reading.linear_acceleration_mps2, reading.angular_velocity_rad_s, st.tip_twist_rad,
        noise.acceleration_mps2 ** 2, noise.angular_rate_rad_s ** 2))
    pub[topics.APPLIED_INPUTS.name].publish(cv.applied_inputs_msg(
        t, 33.0, 0.0, np.zeros(st.flap_rad.size), st.flap_rad, st.flap_rate_rad_s, 0.0, 0.0))
    pub[topics.CLOCK.name].publish(cv.clock_msg(st.time_s))


def _refilled_class(revision: str):
    """StateMessages as it was at `revision` (made-once rclpy messages refilled in place), from git."""
    import types

    source = subprocess.run(["git", "-C", str(ROOT), "show", f"{revision}:wing_sim/ros/state_messages.py"],
                            capture_output=True, text=True, check=True).stdout
    module = types.ModuleType("refilled_state_messages")
    exec(compile(source, f"{revision}:wing_sim/ros/state_messages.py", "exec"), module.__dict__)
    return module.StateMessages


def _publish_refilled(pub, messages, st, reading, noise):
    """StateMessages of --refilled-from: the messages made once and refilled in place, publish(msg)."""
    from wing_sim_msgs_py import conversions as cv
    from wing_sim_msgs_py import topics

    messages.publish(pub, st, reading, noise, airspeed_mps=33.0, airspeed_rate_mps2=0.0,
                     flap_command_rad=np.zeros(st.flap_rad.size), kick_mps=0.0, gust_mps=0.0)
    pub[topics.CLOCK.name].publish(cv.clock_msg(st.time_s))


def _publish_bytes(pub, raw, st, reading, noise):
    """conversions.StateBytes: CDR bytes from templates, publish(bytes)."""
    from wing_sim_msgs_py import cdr, topics

    t = cdr.stamp_ns(st.time_s)
    pub[topics.TIP_STATE.name].publish(raw.tip_state(
        t, st.tip_deflection_m, st.tip_twist_rad, st.tip_deflection_rate_mps, st.tip_twist_rate_rad_s))
    pub[topics.MODAL_STATE.name].publish(raw.modal_state(t, st.eta, st.eta_d))
    pub[topics.TIP_POSE.name].publish(raw.tip_pose(t, st.tip_deflection_m, st.tip_twist_rad))
    pub[topics.ROOT_LOADS.name].publish(raw.root_loads(t, st.root_shear_n, reading.root_bending_moment_nm,
                                                       st.root_torsion_nm))
    pub[topics.TIP_IMU.name].publish(raw.tip_imu(
        t, reading.linear_acceleration_mps2, reading.angular_velocity_rad_s, st.tip_twist_rad,
        noise.acceleration_mps2 ** 2, noise.angular_rate_rad_s ** 2))
    pub[topics.APPLIED_INPUTS.name].publish(raw.applied_inputs(
        t, 33.0, 0.0, np.zeros(st.flap_rad.size), st.flap_rad, st.flap_rate_rad_s, 0.0, 0.0))
    pub[topics.CLOCK.name].publish(raw.clock(t))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=2000, help="ticks per mode and round")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--refilled-from", default="9f35e90", help="git revision of the refilled StateMessages")
    parser.add_argument("--results", default=str(ROOT / "bench" / "results" / "state_publish.json"))
    args = parser.parse_args()
    if not os.environ.get("ROS_DOMAIN_ID"):
        raise SystemExit("state_publish: set ROS_DOMAIN_ID (a domain of your own)")
    import rclpy

    from wing_sim_msgs_py import conversions as cv
    from wing_sim_msgs_py import qos, topics

    sim, sensors, states = _states(args.ticks)
    span_m, n_bending = float(sim.shape(2)[0][-1]), sim.model.structure.basis.n_bending
    raw = cv.StateBytes(n_bending, sim.model.structure.basis.n_modes, sim.n_flaps, span_m)
    refilled = _refilled_class(args.refilled_from)(n_bending=n_bending, n_modes=sim.model.structure.basis.n_modes, n_flaps=sim.n_flaps,
                             span_m=span_m)
    rclpy.init()
    node = rclpy.create_node(topics.NODE_NAME)          # the recorder records the node's fully qualified topics
    entries = [e for e in cv.StateBytes.ENTRIES]
    pub = {e.name: node.create_publisher(cv.message_class(e.type), e.name, qos.profile(e)) for e in entries}
    with tempfile.TemporaryDirectory(prefix="state_publish_") as tmp:
        recorder = subprocess.Popen([sys.executable, "-m", "wing_sim.ros.recorder", "-o", str(Path(tmp) / "bag")],
                                    cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            end = time.monotonic() + 120
            while any(p.get_subscription_count() < 1 for p in pub.values()):
                if time.monotonic() > end:
                    raise SystemExit("state_publish: the recorder did not subscribe within 120 s")
                time.sleep(0.05)
            per_tick: dict[str, list] = {"messages": [], "refilled": [], "bytes": []}
            ratios = []
            for _ in range(args.rounds):
                means = {}
                for mode in per_tick:
                    times = []
                    for st, reading in states:
                        t0 = time.perf_counter()
                        if mode == "messages":
                            _publish_messages(pub, st, reading, sensors.noise, span_m, n_bending)
                        elif mode == "refilled":
                            _publish_refilled(pub, refilled, st, reading, sensors.noise)
                        else:
                            _publish_bytes(pub, raw, st, reading, sensors.noise)
                        times.append(time.perf_counter() - t0)
                    per_tick[mode] += times
                    means[mode] = statistics.fmean(times)
                ratios.append({"messages/bytes": means["messages"] / means["bytes"],
                               "refilled/bytes": means["refilled"] / means["bytes"]})
        finally:
            recorder.send_signal(signal.SIGINT)
            recorder.wait(60)
            node.destroy_node()
            rclpy.try_shutdown()
    stats = {mode: {"mean_us": 1e6 * statistics.fmean(v), "p50_us": 1e6 * float(np.percentile(v, 50)),
                    "p99_us": 1e6 * float(np.percentile(v, 99))} for mode, v in per_tick.items()}
    result = {"ticks": args.ticks, "rounds": args.rounds, "per_tick": stats, "ratio_per_round": ratios,
              "median_ratio": {k: statistics.median(r[k] for r in ratios) for k in ratios[0]}, "load_average": os.getloadavg(), "cpus": os.cpu_count()}
    print("per tick (7 messages): " + ", ".join(f"{mode} {v['mean_us']:.0f} us (p50 {v['p50_us']:.0f})"
                                                 for mode, v in stats.items())
          + "; " + ", ".join(f"{k} {v:.2f}" for k, v in result["median_ratio"].items())
          + f" (median of {len(ratios)} rounds), load {result['load_average'][0]:.1f}")
    Path(args.results).write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
