"""Lockstep bookkeeping of the real-time loop (no ROS): in lockstep mode the node runs tick k+1 only
once the controller's stamped command answering tick k arrived, or after a timeout (then with the
last command, counted). Also the command latency: wall time from publishing a tick's state to the
arrival of the stamped command that answers it."""
from __future__ import annotations

from wing_sim.realtime.pacing import RingStats

__all__ = ["Lockstep"]

MAX_PENDING_TICKS = 1000   # published ticks remembered for the latency; more (no answers) clears them


class Lockstep:
    """Which tick the last stamped command answered, the running wait for the next one, the
    timeouts, and the command-latency statistics (s)."""

    def __init__(self):
        self.timeouts = 0               # waits that ended without the command
        self.command_tick = -1          # tick whose measurement the last stamped command answered
        self._since: float | None = None
        self._published_wall: dict[int, float] = {}   # tick -> wall time (monotonic s) its state was published
        self.latency = RingStats()

    def reset(self) -> None:
        """Model reset or rebuild: no command answers a tick of the new run yet."""
        self.command_tick = -1

    def arrived(self, ticks: int) -> bool:
        """The stamped command answering the last published tick (`ticks`) is here (or no tick ran yet)."""
        return ticks == 0 or self.command_tick >= ticks

    def deadline(self, now: float, timeout_s: float) -> float:
        """Wall time (monotonic s) at which the current wait, started at its first call, times out."""
        if self._since is None:
            self._since = now
        return self._since + timeout_s

    def due(self, now: float, ticks: int, timeout_s: float) -> tuple[int, bool]:
        """(ticks to run, timed out): 1 when the command answering the last tick arrived or the wait
        timed out (counted in `timeouts`; the last command is then kept), else 0."""
        if self.arrived(ticks):
            self._since = None
            return 1, False
        if now >= self.deadline(now, timeout_s):
            self.timeouts += 1
            self._since = None
            return 1, True
        return 0, False

    def published(self, tick: int, wall_s: float) -> None:
        """The state of `tick` went out at wall time `wall_s` (monotonic s)."""
        if len(self._published_wall) > MAX_PENDING_TICKS:
            self._published_wall.clear()
        self._published_wall[tick] = wall_s

    def answered(self, tick: int, wall_s: float) -> None:
        """A stamped command answering `tick` arrived at wall time `wall_s`: the latency is recorded."""
        self.command_tick = tick
        published = self._published_wall.pop(tick, None)
        if published is not None:
            self.latency.add(wall_s - published)
