"""Per-tick timing record of the real-time loop (no ROS), kept for bench/node_timing.py."""
from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["TimingLog"]


@dataclass
class TimingLog:
    """Per-tick record kept when `WingSimNode(record_timing=True)` (for bench/node_timing.py):
    wall time at tick completion (s), scheduled wall time of the tick (s), Simulator.step compute
    time (s, wall clock; step_cpu_s: the stepping thread's CPU time, which leaves out preemption by
    other threads and processes), whole tick time with publishing (s), ticks of the wake-up the
    tick belonged to."""

    done_s: list = field(default_factory=list)
    scheduled_s: list = field(default_factory=list)
    step_s: list = field(default_factory=list)
    step_cpu_s: list = field(default_factory=list)
    tick_s: list = field(default_factory=list)
    batch: list = field(default_factory=list)
