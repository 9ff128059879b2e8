"""Backpressure of a free-running simulation on its recorders (no ROS).

When the node runs as fast as possible (real_time_factor 0), nothing paces it but the CPU, and a
recorder that takes and writes messages slower than the node publishes them loses them in the DDS
histories. Each wing_sim_recorder therefore reports its progress: the simulated time (header stamp)
up to which it has written every per-tick topic into its bag (`~/recorder_progress`). The node
keeps at most `window_ticks` ticks ahead of the slowest recorder that reported within the last
`stale_s` wall seconds, so nothing waits in a history deeper than the window and nothing is lost
by design. At a real-time factor > 0 the node ignores the reports (it never waits for a subscriber;
losses are then counted by the recorder).

A recorder that stops reporting (killed, stopped) is dropped after `stale_s`: the node then goes
on at full speed and counts the event in `stale_recorders`.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["RecorderProgress", "MatchWait", "DEFAULT_WINDOW_TICKS", "DEFAULT_STALE_S", "DEFAULT_MATCH_PATIENCE_S"]

DEFAULT_WINDOW_TICKS = 500
"""Ticks the node may run ahead of the slowest recorder: half the KEEP_LAST depth of the state
topics (1000, wing_sim_msgs_py.qos) and a quarter of the recorder's reader depth (2000)."""
DEFAULT_STALE_S = 1.0
DEFAULT_MATCH_PATIENCE_S = 2.0
"""Wall seconds a free-running node waits for its publishers to match a newly heard recorder's
subscriptions (a recorder of only some topics never matches the others)."""


@dataclass
class _Source:
    tick: int          # last tick written (or the node's tick when the recorder first appeared)
    heard_s: float     # wall time of the last report


class RecorderProgress:
    """Progress reports of the recorders of one node, and how many ticks the node may run now."""

    def __init__(self, window_ticks: int = DEFAULT_WINDOW_TICKS, stale_s: float = DEFAULT_STALE_S):
        if window_ticks < 1:
            raise ValueError(f"window_ticks must be >= 1, got {window_ticks}")
        if not stale_s > 0:
            raise ValueError(f"stale_s must be > 0 s, got {stale_s}")
        self.window_ticks = int(window_ticks)
        self.stale_s = float(stale_s)
        self._sources: dict[str, _Source] = {}
        self.stale_recorders = 0
        self.waits = 0            # calls of `allowed` that found no room (loop passes held by a recorder)

    def report(self, source: str, written_tick: int | None, now_s: float, node_tick: int) -> None:
        """A report of `source` at wall time now_s: every per-tick topic written up to tick
        `written_tick` (None: nothing written yet; the recorder then holds the node to the window
        from the tick at which it was first heard)."""
        entry = self._sources.get(source)
        if written_tick is None:
            tick = entry.tick if entry is not None else int(node_tick)
        else:
            tick = int(written_tick)
        self._sources[source] = _Source(tick, float(now_s))

    def recorders(self, now_s: float) -> int:
        """Recorders heard within stale_s (stale ones are forgotten and counted)."""
        for name in [n for n, s in self._sources.items() if now_s - s.heard_s > self.stale_s]:
            del self._sources[name]
            self.stale_recorders += 1
        return len(self._sources)

    def allowed(self, node_tick: int, now_s: float) -> int | None:
        """Ticks the node may run now (>= 0), or None when no recorder holds it back."""
        if not self.recorders(now_s):
            return None
        slowest = min(s.tick for s in self._sources.values())
        room = max(0, slowest + self.window_ticks - int(node_tick))
        if room == 0:
            self.waits += 1
        return room


class MatchWait:
    """Holds a free-running node until its subscribers have matched its publishers (no ROS: the
    caller passes the check). A recorder's progress report, or a lockstep controller's command
    publisher, is seen by the node's readers; that does not mean its writers have matched the
    recorder's or controller's readers yet (discovery matches the two sides independently), and a
    message published before that is dropped by DDS where no history holds it. So whenever the
    situation (`key`: e.g. the number of recorders, lockstep on) changes, the node steps only once
    `matched()` holds, or after `patience_s` wall seconds (then counted in `gave_up`)."""

    def __init__(self):
        self._key = None          # the situation last checked
        self._since_s = 0.0       # wall time it was first seen
        self._settled = False     # matched (or given up) for _key
        self.waited_s = 0.0       # longest wait so far (s)
        self.gave_up = 0

    def ready(self, key, matched, now_s: float, patience_s: float) -> bool:
        """Whether the node may step: `matched` is a callable (cheap enough to call every loop pass
        while waiting; not called again once settled for this key)."""
        if key != self._key:
            self._key, self._since_s, self._settled = key, float(now_s), False
        if self._settled:
            return True
        waited = float(now_s) - self._since_s
        if matched():
            self._settled = True
        elif waited >= patience_s:
            self._settled = True
            self.gave_up += 1
        self.waited_s = max(self.waited_s, waited)
        return self._settled
