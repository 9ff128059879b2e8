"""Where a 1 kHz tick of wing_sim_node spends its time: bench/node_timing.py's run with a timer on each part.

Runs `node_timing.run_rate` (the node in this process, a bare rclpy timer and a ~/tip_state
subscriber in two others) with wrappers timing, on the wall clock, each call of: the whole tick,
Simulator.step / state / shape, the sensor model, the state messages' serialisation + publishing
and each publisher's write, take_commands, /diagnostics, the idle collections, the rerun per-tick
log and its sends (scalar series, 3D wing frames). The wrappers add ~1-2 us per timed call, so the
tick is a little dearer than in node_timing.py. Prints the run's lag, then per part: calls, p50 /
p99 / max ms and total, and the longest calls with their time in the run.

    sudo .venv/bin/python bench/tick_parts.py --realtime-priority 50 --rerun save --duration 40
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "bench")]
import node_timing  # noqa: E402

from wing_sim.ros import node as node_module  # noqa: E402
from wing_sim.viz import rerun_stream  # noqa: E402

EVENTS: list[tuple[str, float, float]] = []   # (part, start monotonic s, duration s)


def timed(function, label: str):
    def wrapper(*args, **kwargs):
        t0 = time.monotonic()
        try:
            return function(*args, **kwargs)
        finally:
            EVENTS.append((label, t0, time.monotonic() - t0))
    return wrapper


def instrument() -> None:
    """Wrap the parts of every WingSimNode made from now on, and rerun's sends."""
    for cls, label in ((rerun_stream._Series, "rerun send: scalar series"), (rerun_stream._Frames, "rerun send: 3D wing")):
        cls.send = timed(cls.send, label)
    made = node_module.WingSimNode.__init__

    def init(self, *args, **kwargs):
        made(self, *args, **kwargs)
        for name in ("tick", "take_commands", "publish_diagnostics"):
            setattr(self, name, timed(getattr(self, name), name))
        self._collector.idle = timed(self._collector.idle, "idle collection")
        for name in ("step", "state", "shape"):
            setattr(self._sim, name, timed(getattr(self._sim, name), f"Simulator.{name}"))
        self._sensors.measure = timed(self._sensors.measure, "sensors")
        self._state_messages.publish = timed(self._state_messages.publish, "state messages (bytes + writes)")
        for topic, pub in self._pub.items():
            pub.publish = timed(pub.publish, f"write {topic}")
        if self._rerun_recording.stream is not None:
            self._rerun_recording.log_tick = timed(self._rerun_recording.log_tick, "rerun log_tick")
    node_module.WingSimNode.__init__ = init


def report(longest: int) -> None:
    start = min(t for _, t, _ in EVENTS)
    parts: dict[str, list[float]] = {}
    for label, _, d in EVENTS:
        parts.setdefault(label, []).append(d)
    print(f"{'part':34s} {'calls':>7s} {'p50 ms':>8s} {'p99 ms':>8s} {'max ms':>8s} {'total s':>8s}")
    for label, durations in sorted(parts.items(), key=lambda kv: -sum(kv[1])):
        d = 1e3 * np.array(durations)
        print(f"{label:34s} {d.size:7d} {np.median(d):8.3f} {np.percentile(d, 99):8.3f} {d.max():8.2f} {d.sum() / 1e3:8.2f}")
    print("longest calls:")
    for label, t, d in sorted(EVENTS, key=lambda e: -e[2])[:longest]:
        print(f"  {label:34s} at {t - start:8.3f} s  {1e3 * d:7.2f} ms")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=40.0, help="wall seconds measured (default 40)")
    parser.add_argument("--rate", type=int, default=1000, help="tick rate in Hz (default 1000)")
    parser.add_argument("--realtime-priority", type=int, default=0, metavar="N", help="SCHED_FIFO priority (0: normal)")
    parser.add_argument("--rerun", default="off", metavar="SINK", help="the node's rerun parameter (default off)")
    parser.add_argument("--longest", type=int, default=10, help="longest calls listed (default 10)")
    args = parser.parse_args(argv)
    instrument()
    result = node_timing.run_rate(args.rate, args.duration, 2.0, args.realtime_priority, args.rerun)
    lag = result["lag_ms"]
    print(f"lag p50 {lag['p50']:.3f} p99 {lag['p99']:.3f} max {lag['max']:.3f} ms; load before "
          f"{result['load_1min_before']}; steal {result['steal_ms_all_cpus']} ms")
    report(args.longest)
    return 0


if __name__ == "__main__":
    sys.exit(main())
