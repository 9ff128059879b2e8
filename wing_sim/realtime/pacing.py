"""Pacing of a fixed-rate simulation loop against the wall clock (no ROS): an absolute tick schedule,
ring-buffer statistics for diagnostics, and real-time scheduling of the stepping thread."""
from __future__ import annotations

import math
import os
from collections.abc import Callable

import numpy as np

__all__ = ["ExecutorPoll", "Pacer", "RingStats", "enter_realtime", "set_realtime_priority", "set_thread_priority", "thread_count"]


class Pacer:
    """Absolute tick schedule: tick k (counted from the anchor) is due at anchor_wall_s + k * period.

    rate_hz: ticks per simulated second; real_time_factor: simulated s per wall s (0 = as fast as
    possible: every call to `due` returns max_catchup); max_catchup: ticks run at most per wake-up;
    max_lag_s: a backlog longer than this (wall s) re-anchors the schedule at `now` (counted in
    `resyncs`) instead of bursting. `overruns` counts wake-ups that found more than one tick due
    (they were late by more than one period).
    """

    def __init__(self, rate_hz: float, real_time_factor: float, max_catchup: int = 50, max_lag_s: float = 0.5):
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
        if not real_time_factor >= 0:
            raise ValueError(f"real_time_factor must be >= 0, got {real_time_factor}")
        if max_catchup < 1:
            raise ValueError(f"max_catchup must be >= 1, got {max_catchup}")
        self.rate_hz = float(rate_hz)
        self.real_time_factor = float(real_time_factor)
        self.max_catchup = int(max_catchup)
        self.max_lag_s = float(max_lag_s)
        self.overruns = 0
        self.resyncs = 0
        self.anchor_wall_s = 0.0
        self.anchor_tick = 0

    @property
    def free_running(self) -> bool:
        return self.real_time_factor == 0.0

    @property
    def period_s(self) -> float:
        """Wall seconds between ticks (0 when free running)."""
        return 0.0 if self.free_running else 1.0 / (self.rate_hz * self.real_time_factor)

    def anchor(self, now_s: float, tick: int) -> None:
        """Tick `tick` is done at wall time now_s; the next one is due one period later."""
        self.anchor_wall_s, self.anchor_tick = float(now_s), int(tick)

    def scheduled_s(self, tick: int) -> float:
        """Wall time at which tick number `tick` is due (done ticks count from 1 after the anchor)."""
        return self.anchor_wall_s + (tick - self.anchor_tick) * self.period_s

    def next_deadline_s(self, tick: int) -> float:
        """Wall time at which tick `tick + 1` is due (tick = ticks done so far)."""
        return self.scheduled_s(tick + 1)

    def due(self, now_s: float, tick: int) -> int:
        """Ticks to run now, given `tick` ticks done: what the schedule owes, bounded by max_catchup."""
        if self.free_running:
            return self.max_catchup
        owed = self.anchor_tick + math.floor((now_s - self.anchor_wall_s) / self.period_s + 1e-9) - tick
        if owed <= 0:
            return 0
        if owed * self.period_s > self.max_lag_s:
            self.resyncs += 1
            self.anchor(now_s - self.period_s, tick)
            owed = 1
        if owed > 1:
            self.overruns += 1
        return min(owed, self.max_catchup)


EXECUTOR_POLL_S = 0.005
"""Wall seconds between executor rounds while ticks are paced (services, parameters, status)."""


class ExecutorPoll:
    """When a loop that steps in real time serves its ROS executor (the loop sleeps otherwise).

    Why: rclpy's SingleThreadedExecutor.spin_once builds its wait set in Python at every call,
    0.2-0.4 ms of CPU on this VM, i.e. 20-23 % of a CPU when called once per tick at 1 kHz. Under
    SCHED_FIFO the stepping thread's share of its CPU is what the kernel's real-time limits act on:
    from about half a CPU on, with an ordinary task runnable on the same CPU, the thread is stopped
    for ~50 ms at a time (bench/results/node_timing_issue18.md). So while ticks are paced the loop
    takes what must be seen at every tick itself (the command subscriptions), serves the executor
    without waiting (timeout 0) at most every `period_s` (what it serves, services, parameters and
    status subscriptions, waits up to that much longer) and sleeps to its next deadline otherwise.
    While it waits for an event instead (lockstep, paused, free running) it spins as before.
    """

    def __init__(self, period_s: float = EXECUTOR_POLL_S):
        if not period_s > 0:
            raise ValueError(f"period_s must be > 0, got {period_s}")
        self.period_s = float(period_s)
        self._next_s = -math.inf

    def due(self, now_s: float) -> bool:
        """Whether to serve the executor now (wall s); if so, the next round is due period_s later."""
        if now_s < self._next_s:
            return False
        self._next_s = now_s + self.period_s
        return True


class RingStats:
    """Last `size` samples of a quantity, for percentiles in diagnostics."""

    def __init__(self, size: int = 4096):
        self._buf = np.zeros(size)
        self._n = 0

    def add(self, value: float) -> None:
        self._buf[self._n % self._buf.size] = value
        self._n += 1

    def clear(self) -> None:
        self._n = 0

    @property
    def count(self) -> int:
        return min(self._n, self._buf.size)

    def percentiles(self, qs=(50, 99, 100)) -> list[float]:
        """Percentiles of the stored samples (NaN when empty)."""
        if self.count == 0:
            return [float("nan")] * len(qs)
        return [float(v) for v in np.percentile(self._buf[:self.count], qs)]


def set_realtime_priority(priority: int) -> str | None:
    """Put the calling thread under SCHED_FIFO at `priority` (Linux); returns why it failed, or None."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    except (AttributeError, OSError) as exc:
        return str(exc)
    return None


def enter_realtime(priority: int, warn: Callable[[str], None]) -> int:
    """The calling (stepping) thread under SCHED_FIFO at `priority` (0: left as it is); a failure is
    reported through `warn` in one line naming the parameter. Returns the priority for the process's
    DDS threads (one lower, at least 1; see `set_thread_priority`), or 0 when not real time."""
    if priority <= 0:
        return 0
    failure = set_realtime_priority(priority)
    if failure:
        warn(f"realtime_priority {priority} not applied: {failure}")
        return 0
    return max(1, priority - 1)


DDS_THREAD_PREFIX = "dds."
"""Fast DDS names its threads dds.udp.PORT, dds.shm.PORT, dds.shm.wdog, dds.ev.N, dds.asyn.N."""


def thread_count() -> int:
    """Threads of this process (Linux: the link count of /proc/self/task, ~4 us; 0 where unknown).
    Cheap enough to ask once per status, so that `set_thread_priority` (0.6-2 ms: it reads every
    thread's name) runs only when DDS may have started a thread."""
    try:
        return os.stat("/proc/self/task").st_nlink - 2
    except OSError:
        return 0


def set_thread_priority(priority: int, prefix: str = DDS_THREAD_PREFIX) -> int:
    """Put every thread of this process whose name starts with `prefix` (the DDS threads) under
    SCHED_FIFO at `priority`, leaving threads already there alone; returns how many were changed.

    Why: the stepping thread under SCHED_FIFO publishes through the DDS writer, whose mutex the
    DDS receive and event threads also take; at normal priority such a thread can be preempted by
    any process while it holds the mutex (priority inversion), and the stepping thread then waits
    as long (measured: ticks of up to 0.49 s inside publishing at load 12-16). Linux only."""
    changed = 0
    try:
        tids = os.listdir("/proc/self/task")
    except OSError:
        return 0
    for tid in tids:
        try:
            with open(f"/proc/self/task/{tid}/comm") as f:
                name = f.read().strip()
            if not name.startswith(prefix) or os.sched_getscheduler(int(tid)) == os.SCHED_FIFO:
                continue
            os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(int(priority)))
            changed += 1
        except (AttributeError, OSError):
            continue      # the thread ended, or no permission: it keeps its priority
    return changed
