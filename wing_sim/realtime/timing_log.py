"""Per-tick timing record of the real-time loop (no ROS), kept for bench/node_timing.py."""
from __future__ import annotations

from array import array
from dataclasses import dataclass, field, fields

__all__ = ["TimingLog"]


def _samples() -> array:
    return array("d")


@dataclass
class TimingLog:
    """Per-tick record kept when `WingSimNode(record_timing=True)` (for bench/node_timing.py):
    wall time at tick completion (s), scheduled wall time of the tick (s), Simulator.step compute
    time (s, wall clock; step_cpu_s: the stepping thread's CPU time, which leaves out preemption by
    other threads and processes), whole tick time with publishing (s) and its CPU time (s: a tick
    whose wall time is much longer than its CPU time waited off the CPU, preempted by the kernel,
    another thread or the hypervisor), ticks of the wake-up the tick belonged to.

    The samples are `array('d')`, not lists: an array is one object to the garbage collector,
    whereas each collection walks every item of a list (a minute at 1 kHz is 420 000 items, 1-3 ms
    added to every collection the loop makes)."""

    done_s: array = field(default_factory=_samples)
    scheduled_s: array = field(default_factory=_samples)
    step_s: array = field(default_factory=_samples)
    step_cpu_s: array = field(default_factory=_samples)
    tick_s: array = field(default_factory=_samples)
    tick_cpu_s: array = field(default_factory=_samples)
    batch: array = field(default_factory=_samples)

    def clear(self) -> None:
        """Drop every sample (a new measurement window)."""
        for f in fields(self):
            del getattr(self, f.name)[:]
