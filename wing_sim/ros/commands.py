"""Command intake of the node: subscriptions no executor waits on, whose messages the loop takes
itself (at every wake-up and before every tick), with the messages lost before each counted from the
publishers' sequence numbers."""
from __future__ import annotations

import time

from rclpy.callback_groups import CallbackGroup

__all__ = ["PolledGroup", "WakingWhen", "MAX_TAKE_PER_CALL", "take_commands"]

MAX_TAKE_PER_CALL = 500     # commands taken at most per take_commands call


class PolledGroup(CallbackGroup):
    """Callback group that no executor waits on or runs: the node takes the messages of these
    subscriptions itself (`take_commands`)."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


class WakingWhen(CallbackGroup):
    """Callback group the executor waits on and runs only while `active()` is true; otherwise its
    subscriptions are left to `take_commands` as PolledGroup's are (one thread: no exclusion needed)."""

    def __init__(self, active):
        super().__init__()
        self._active = active

    def can_execute(self, entity) -> bool:
        return bool(self._active())

    def beginning_execution(self, entity) -> bool:
        return bool(self._active())

    def ending_execution(self, entity) -> None:
        pass


def take_commands(commands, counters, limit: int, budget_s: float) -> int:
    """Take the queued messages of `commands` ((subscription, handler, name of the counters' dropped
    counter, realtime.sequence.SequenceGaps) each; None, None: losses not counted): at most `limit`,
    and for at most `budget_s` s once one is taken; check and apply them in arrival order (per topic,
    topics in turn: no topic starves the other); add the numbers unseen before each (lost, and
    published before the first one taken: the node's accounting, realtime.sequence) to `counters`.
    What is left stays queued for the next call. Returns how many were taken."""
    taken = 0
    deadline = time.perf_counter() + budget_s
    pending = list(commands)
    while pending and taken < limit and (taken == 0 or time.perf_counter() < deadline):
        for entry in list(pending):
            sub, handler, dropped, gaps = entry
            with sub.handle:
                item = sub.handle.take_message(sub.msg_type, sub.raw)
            if item is None:
                pending.remove(entry)
                continue
            msg, info = item
            lost = gaps.observe(info.get("publication_sequence_number")) if gaps is not None else 0
            if lost:
                setattr(counters, dropped, getattr(counters, dropped) + lost)
            handler(msg)
            taken += 1
    return taken
