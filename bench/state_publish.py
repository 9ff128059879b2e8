"""Cost of publishing wing_sim_node's per-tick state messages (tip_state, modal_state, tip_pose,
root_loads, tip_imu, applied_inputs + /clock), rclpy messages vs CDR bytes, in one process,
interleaved over --rounds rounds so that a shared machine's load hits both alike:
- `messages`: the conversions' rclpy builders (cv.*_msg) and Publisher.publish(msg) (the node before);
- `bytes`: conversions.StateBytes templates and Publisher.publish(bytes) (wing_sim.ros.state_messages).
The publishers use the contract's QoS and are matched by a wing_sim_recorder process writing a bag
(a reliable reader, as in `make run`); the states are a real run's (hale 5+5, 33 m/s, kicked).

Per mode: publishing time per tick (mean, p50, p99) and the ratio messages / bytes per round.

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


def _publish_bytes(pub, raw, st, reading, noise):
    from wing_sim.ros.state_messages import publish_state
    from wing_sim_msgs_py import cdr, topics

    publish_state(pub, raw, st, reading, noise, airspeed_mps=33.0, airspeed_rate_mps2=0.0,
                  flap_command_rad=np.zeros(st.flap_rad.size), kick_mps=0.0, gust_mps=0.0)
    pub[topics.CLOCK.name].publish(raw.clock(cdr.stamp_ns(st.time_s)))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=2000, help="ticks per mode and round")
    parser.add_argument("--rounds", type=int, default=5)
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
            per_tick: dict[str, list] = {"messages": [], "bytes": []}
            ratios = []
            for _ in range(args.rounds):
                means = {}
                for mode in ("messages", "bytes"):
                    times = []
                    for st, reading in states:
                        t0 = time.perf_counter()
                        if mode == "messages":
                            _publish_messages(pub, st, reading, sensors.noise, span_m, n_bending)
                        else:
                            _publish_bytes(pub, raw, st, reading, sensors.noise)
                        times.append(time.perf_counter() - t0)
                    per_tick[mode] += times
                    means[mode] = statistics.fmean(times)
                ratios.append(means["messages"] / means["bytes"])
        finally:
            recorder.send_signal(signal.SIGINT)
            recorder.wait(60)
            node.destroy_node()
            rclpy.try_shutdown()
    stats = {mode: {"mean_us": 1e6 * statistics.fmean(v), "p50_us": 1e6 * float(np.percentile(v, 50)),
                    "p99_us": 1e6 * float(np.percentile(v, 99))} for mode, v in per_tick.items()}
    result = {"ticks": args.ticks, "rounds": args.rounds, "per_tick": stats, "ratio_per_round": ratios,
              "median_ratio": statistics.median(ratios), "load_average": os.getloadavg(), "cpus": os.cpu_count()}
    print(f"per tick (7 messages): rclpy messages {stats['messages']['mean_us']:.0f} us (p50 "
          f"{stats['messages']['p50_us']:.0f}), CDR bytes {stats['bytes']['mean_us']:.0f} us (p50 "
          f"{stats['bytes']['p50_us']:.0f}); messages/bytes {result['median_ratio']:.2f} (median of "
          f"{len(ratios)} rounds), load {result['load_average'][0]:.1f}")
    Path(args.results).write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
