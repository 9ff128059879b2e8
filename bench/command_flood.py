"""Command flood on wing_sim_node: 10 kHz of mixed valid and invalid commands for 30 s while the node
runs at 1 kHz in real time (hale, Wagner, 5+5 modes, nonlinear: the defaults).

The node runs in this process with per-tick timing recorded (as bench/node_timing.py); a child
process floods ~/airspeed and ~/control_surfaces alternately (5 kHz each, 10 kHz in all) on an
absolute schedule, with the contract's command QoS: one in four commands invalid (NaN / out-of-range
airspeed, wrong-length / NaN flap array). The sender counts what it published; the node counts what
it accepted, rejected and dropped (sequence gaps). Phases, in the same run: 10 s without commands
(the baseline), then the 30 s flood, then until the node's counters stop changing. Reported: achieved
tick rate, lag p50/p99/max of each phase (tick done - tick due), the flood's achieved send rate,
and per topic sent vs accepted + rejected + dropped. Results: bench/results/command_flood.json, .md.

    flock /tmp/wing_sim_heavy.lock .venv/bin/python bench/command_flood.py
    .venv/bin/python bench/command_flood.py --duration 5 --baseline 3       # a quick look
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "bench")]
from machine import RESULTS, stats_ms, write_result  # noqa: E402

SENDER = r"""
import json, math, sys, time, rclpy
from std_msgs.msg import Float64, Float64MultiArray
from wing_sim_msgs_py import qos, topics
node_name, rate_hz, duration_s, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
rclpy.init()
node = rclpy.create_node("command_flood")
fq = lambda e: topics.fully_qualified(e, node_name)
air = node.create_publisher(Float64, fq(topics.AIRSPEED), qos.profile(topics.AIRSPEED))
flaps = node.create_publisher(Float64MultiArray, fq(topics.CONTROL_SURFACES), qos.profile(topics.CONTROL_SURFACES))
end = time.monotonic() + 30.0
while (air.get_subscription_count() == 0 or flaps.get_subscription_count() == 0) and time.monotonic() < end:
    time.sleep(0.01)
time.sleep(0.5)
bad_air = [float("nan"), 500.0]
bad_flaps = [[0.1, 0.2], [float("nan")]]
sent = {"airspeed": 0, "flaps": 0, "airspeed_invalid": 0, "flaps_invalid": 0}
period = 1.0 / rate_hz
open(out + ".start", "w").close()
t0 = time.monotonic()
k = 0
while True:
    due = t0 + k * period
    now = time.monotonic()
    if now - t0 >= duration_s:
        break
    if due > now:
        time.sleep(max(0.0, due - now - 50e-6))
        continue
    invalid = (k // 2) % 4 == 3
    if k % 2 == 0:
        value = bad_air[(k // 8) % 2] if invalid else 10.0 + (k % 100) * 0.1
        air.publish(Float64(data=value))
        sent["airspeed"] += 1
        sent["airspeed_invalid"] += invalid
    else:
        value = bad_flaps[(k // 8) % 2] if invalid else [0.001 * (k % 100)]
        flaps.publish(Float64MultiArray(data=value))
        sent["flaps"] += 1
        sent["flaps_invalid"] += invalid
    k += 1
sent["wall_s"] = time.monotonic() - t0
time.sleep(1.0)        # let the reliable writers deliver what they still hold
json.dump(sent, open(out, "w"))
node.destroy_node()
rclpy.shutdown()
"""


def _env() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


def _phase(timing, start: int, stop: int, wall_s: float, rate_hz: float) -> dict:
    done = np.asarray(timing.done_s[start:stop])
    lag = done - np.asarray(timing.scheduled_s[start:stop])
    ticks = stop - start
    return {"ticks": ticks, "wall_s": round(wall_s, 3), "achieved_rate_hz": round(ticks / wall_s, 1),
            "achieved_real_time_factor": round(ticks / wall_s / rate_hz, 4), "lag_ms": stats_ms(np.maximum(lag, 0.0)),
            "step_ms": stats_ms(timing.step_s[start:stop])}


def run(duration_s: float, baseline_s: float, flood_hz: float, rate_hz: int) -> dict:
    import rclpy
    from rclpy.parameter import Parameter

    from wing_sim.ros.node import WingSimNode

    name = f"wing_sim_flood{os.getpid()}"
    rclpy.init()
    node = WingSimNode(name, record_timing=True, parameter_overrides=[
        Parameter("rate_hz", value=rate_hz), Parameter("real_time_factor", value=1.0)])
    tmp = Path(tempfile.mkdtemp(prefix="command_flood_"))
    out = tmp / "sent.json"
    try:
        warm = time.monotonic() + 2.0                 # the kernel's first call compiles it: not measured
        node.run(until=lambda n: time.monotonic() >= warm)
        i_base, t0 = len(node.timing.done_s), time.monotonic()
        node.run(until=lambda n: time.monotonic() >= t0 + baseline_s)
        base = _phase(node.timing, i_base, len(node.timing.done_s), time.monotonic() - t0, rate_hz)
        sender = subprocess.Popen([sys.executable, "-c", SENDER, name, str(flood_hz), str(duration_s), str(out)],
                                  env=_env(), cwd=str(ROOT))
        started = Path(str(out) + ".start")
        node.run(until=lambda n: started.exists() or sender.poll() is not None)
        i0, t1 = len(node.timing.done_s), time.monotonic()
        node.run(until=lambda n: sender.poll() is not None)
        flood = _phase(node.timing, i0, len(node.timing.done_s), time.monotonic() - t1, rate_hz)
        last, quiet_since = None, time.monotonic()
        while time.monotonic() - quiet_since < 2.0:              # until the counters settle
            end = time.monotonic() + 0.2
            node.run(until=lambda n: time.monotonic() >= end)
            now = json.dumps(node.counters.as_values())
            if now != last:
                last, quiet_since = now, time.monotonic()
        sent = json.loads(out.read_text())
        c = node.counters
        topics = {
            "airspeed": {"sent": sent["airspeed"], "sent_invalid": sent["airspeed_invalid"],
                         "accepted": c.accepted_airspeed, "rejected": sum(c.airspeed.values()),
                         "dropped": c.dropped_airspeed},
            "control_surfaces": {"sent": sent["flaps"], "sent_invalid": sent["flaps_invalid"],
                                 "accepted": c.accepted_flaps, "rejected": sum(c.flaps.values()),
                                 "dropped": c.dropped_flaps},
        }
        for t in topics.values():
            t["accounted"] = t["accepted"] + t["rejected"] + t["dropped"]
            t["balance"] = t["sent"] - t["accounted"]
        return {"rate_hz": rate_hz, "flood_hz": flood_hz, "duration_s": duration_s,
                "send_rate_hz": round((sent["airspeed"] + sent["flaps"]) / sent["wall_s"], 1),
                "baseline": base, "flood": flood, "topics": topics, "resyncs": node._pacer.resyncs,
                "overruns": node._pacer.overruns}
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def markdown(r: dict, load: tuple) -> str:
    b, f = r["baseline"], r["flood"]
    rows = "\n".join(
        f"| `{name}` | {t['sent']} ({t['sent_invalid']} invalid) | {t['accepted']} | {t['rejected']} | {t['dropped']} | "
        f"{t['accounted']} | {t['balance']} |" for name, t in r["topics"].items())
    return f"""# Command flood (bench/command_flood.py)

wing_sim_node at {r['rate_hz']} Hz, real_time_factor 1 (hale, Wagner, 5+5 modes, nonlinear), in the
benchmark's process; a child process floods the two command topics alternately on an absolute
{r['flood_hz']:.0f} Hz schedule for {r['duration_s']:.0f} s, one command in four invalid. Load average
before the run: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (2 vCPUs shared with other jobs).

| phase | ticks | achieved rate (Hz) | real-time factor | lag p50 / p99 / max (ms) | step p99 (ms) |
|---|---|---|---|---|---|
| no commands ({b['wall_s']:.0f} s, baseline) | {b['ticks']} | {b['achieved_rate_hz']} | {b['achieved_real_time_factor']} | {b['lag_ms']['p50']} / {b['lag_ms']['p99']} / {b['lag_ms']['max']} | {b['step_ms']['p99']} |
| flood ({f['wall_s']:.0f} s) | {f['ticks']} | {f['achieved_rate_hz']} | {f['achieved_real_time_factor']} | {f['lag_ms']['p50']} / {f['lag_ms']['p99']} / {f['lag_ms']['max']} | {f['step_ms']['p99']} |

Achieved send rate: {r['send_rate_hz']} commands/s (the sender's own count; below {r['flood_hz']:.0f} when it
could not keep its schedule). Lag p99 under flood / baseline: {f['lag_ms']['p99'] / max(b['lag_ms']['p99'], 1e-9):.2f}.
Schedule re-anchors (backlog > 0.5 s): {r['resyncs']}; overrun wake-ups: {r['overruns']}.

| topic | sent (sender's count) | accepted | rejected | dropped (sequence gaps) | accepted + rejected + dropped | sent - accounted |
|---|---|---|---|---|---|---|
{rows}
"""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=30.0, help="flood length, s")
    parser.add_argument("--baseline", type=float, default=10.0, help="run without commands first, s")
    parser.add_argument("--flood-hz", type=float, default=10000.0, help="commands per second, both topics together")
    parser.add_argument("--rate", type=int, default=1000, help="node rate_hz")
    parser.add_argument("--output", default="command_flood", help="result name in bench/results/")
    args = parser.parse_args()
    load = os.getloadavg()
    result = run(args.duration, args.baseline, args.flood_hz, args.rate)
    result["load_average_before"] = load
    result["load_average_after"] = os.getloadavg()
    path = write_result(args.output, result)
    (RESULTS / f"{args.output}.md").write_text(markdown(result, load))
    print(markdown(result, load))
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
