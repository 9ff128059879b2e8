"""Python's cyclic garbage collector kept out of a real-time loop (no ROS), and its pauses measured.

Why: CPython collects when net allocations of container objects pass a threshold, at whatever line
of the loop makes that allocation; a full (generation 2) collection walks the whole heap, and the
heap of a node (numpy, scipy, numba, rclpy: ~140 000 objects) takes 60-300 ms to walk on this VM.
A 1 kHz loop then misses 60-300 ticks. The policy (`RealtimeCollector`, docs/ros_interface.md
"Pacing and the garbage collector"):

- entering the loop: one full collection, then `gc.freeze()` moves every surviving object into the
  permanent generation, which collections never walk again (reference counting still frees them
  as usual), and automatic collection is switched off (`gc.disable()`);
- in the loop: `idle(now_s, next_deadline_s)` collects what was allocated since (the heap outside
  the frozen part, a few objects to a few thousand: 0.01-0.5 ms) once `interval_s` has passed or
  `young_limit` net allocations are pending, and only when the next deadline is more than `slack_s`
  away, i.e. between ticks, never inside one; past `hard_limit` pending allocations or
  `max_interval_s` without a collection it collects whatever the deadline (the memory bound: cyclic
  garbage waits at most max_interval_s, 10 s, or about hard_limit, 100 000, container objects);
- after an event that drops part of the frozen heap (a model rebuild), `refreeze()` unfreezes,
  collects everything and freezes again, so that the cycles of the dropped objects (a Simulator
  leaves ~225 cyclic functions and cells) are not kept for ever;
- leaving the loop: automatic collection back on; the frozen heap stays frozen.

`GcPauses` times every collection of the process through `gc.callbacks` (count, longest and total
pause per generation), for diagnostics and bench/node_timing.py.
"""
from __future__ import annotations

import gc
import time

__all__ = ["GcPauses", "RealtimeCollector"]


class GcPauses:
    """Collections of this process while installed: count, longest and total pause (s) and objects
    collected, per generation 0/1/2. `install()` / `remove()` (or `with`); `clear()` restarts the
    counts; `as_values()` gives the diagnostics keys."""

    def __init__(self):
        self.collections = [0, 0, 0]
        self.max_s = [0.0, 0.0, 0.0]
        self.total_s = [0.0, 0.0, 0.0]
        self.collected = [0, 0, 0]
        self._started = 0.0

    def _callback(self, phase: str, info: dict) -> None:
        if phase == "start":
            self._started = time.perf_counter()
            return
        pause = time.perf_counter() - self._started
        g = int(info["generation"])
        self.collections[g] += 1
        self.collected[g] += int(info["collected"])
        self.total_s[g] += pause
        self.max_s[g] = max(self.max_s[g], pause)

    def install(self) -> GcPauses:
        if self._callback not in gc.callbacks:
            gc.callbacks.append(self._callback)
        return self

    def remove(self) -> None:
        if self._callback in gc.callbacks:
            gc.callbacks.remove(self._callback)

    def __enter__(self) -> GcPauses:
        return self.install()

    def __exit__(self, *exc) -> None:
        self.remove()

    def clear(self) -> None:
        self.__init__()

    def as_values(self) -> dict:
        """`gc_collections_genN`, `gc_pause_ms_max_genN`, `gc_pause_ms_total_genN` for N = 0, 1, 2."""
        out = {}
        for g in range(3):
            out[f"gc_collections_gen{g}"] = self.collections[g]
            out[f"gc_pause_ms_max_gen{g}"] = 1e3 * self.max_s[g]
            out[f"gc_pause_ms_total_gen{g}"] = 1e3 * self.total_s[g]
        return out

    def as_dict(self) -> dict:
        """Per generation: collections, max_ms, total_ms, collected objects (for result files)."""
        return {f"gen{g}": {"collections": self.collections[g], "max_ms": round(1e3 * self.max_s[g], 4),
                            "total_ms": round(1e3 * self.total_s[g], 4), "collected": self.collected[g]}
                for g in range(3)}


class RealtimeCollector:
    """The garbage-collection policy of a real-time loop (module docstring). Process-wide, like
    the collector itself: nested `enter()`s (two loops in one process) are counted and only the
    last `exit()` switches automatic collection back on.

    interval_s: wall seconds between idle collections (when anything is pending); young_limit:
    pending net allocations that make a collection due before interval_s; slack_s: an idle
    collection runs only if the next deadline is at least this far (wall s); hard_limit: pending
    net allocations, max_interval_s: wall seconds, past which `idle` collects even without slack
    (the garbage bound: what max_interval_s of running makes, and at most about hard_limit
    container objects; the pending count is net, so freeing old objects can hide new garbage from
    it, which is why the time bound is there too).
    """

    _holders = 0

    def __init__(self, interval_s: float = 1.0, young_limit: int = 10_000, slack_s: float = 0.3e-3,
                 hard_limit: int = 100_000, max_interval_s: float = 10.0):
        self.interval_s = float(interval_s)
        self.young_limit = int(young_limit)
        self.slack_s = float(slack_s)
        self.hard_limit = int(hard_limit)
        self.max_interval_s = float(max_interval_s)
        self.entered = False
        self.forced = 0               # collections made without slack (past hard_limit)
        self._last_s = 0.0

    @staticmethod
    def pending() -> int:
        """Net container allocations since the last collection (gc.get_count()[0])."""
        return gc.get_count()[0]

    def enter(self) -> None:
        """Collect, freeze what survives, switch automatic collection off (call before the loop's
        schedule is anchored: the first full collection of a process takes 0.06-0.3 s)."""
        if self.entered:
            return
        RealtimeCollector._holders += 1
        self.entered = True
        gc.disable()
        gc.collect()
        gc.freeze()
        self._last_s = time.monotonic()

    def exit(self) -> None:
        """Automatic collection back on when no other loop holds the collector."""
        if not self.entered:
            return
        self.entered = False
        RealtimeCollector._holders -= 1
        if RealtimeCollector._holders == 0:
            gc.enable()

    def __enter__(self) -> RealtimeCollector:
        self.enter()
        return self

    def __exit__(self, *exc) -> None:
        self.exit()

    def refreeze(self) -> None:
        """Unfreeze, collect everything, freeze again: after dropping objects that were frozen (a
        model rebuild), so that their reference cycles are freed. Costs a full collection."""
        if not self.entered:
            return
        gc.unfreeze()
        gc.collect()
        gc.freeze()
        self._last_s = time.monotonic()

    def idle(self, now_s: float, next_deadline_s: float = float("inf")) -> bool:
        """Between ticks: collect the unfrozen heap if due and the next deadline (wall s, same clock
        as now_s) leaves slack_s; at once, without slack, past hard_limit pending allocations or
        max_interval_s since the last collection. Returns whether it collected."""
        if not self.entered:
            return False
        since = now_s - self._last_s
        pending = gc.get_count()[0]
        if pending >= self.hard_limit or since >= self.max_interval_s:
            self.forced += 1
        elif next_deadline_s - now_s < self.slack_s or (pending < self.young_limit and since < self.interval_s):
            return False
        gc.collect()
        self._last_s = now_s
        return True
