"""Publication-sequence gaps of one subscribed stream (no ROS): the one counter of messages a reader
never got, used by the node's command intake and by the recorder (through `bags.losses`).

Each DDS writer numbers its samples 1, 2, 3, ...; rclpy gives a subscription the number
(MessageInfo `publication_sequence_number`) but not the writer. Two kinds of unseen numbers:

- `lost`: a jump after a writer's known number (n after m, n > m + 1: n - m - 1 lost in DDS, in a
  full KEEP_LAST history, or in transport) -- losses by any reading;
- `before_first`: the numbers 1..n-1 before the first sample seen of a writer -- published before
  this reader matched it, or overwritten in its queue before the first take; the numbers cannot tell
  which.

Which of them a user counts is its policy: the node counts both as dropped commands, so that for every
publisher accepted + rejected + dropped = what it published (a command sent before the node ran did
not act either); the recorder counts only `lost`: a recording begins when the recorder joins, and
what was published before is not missing from it.
"""
from __future__ import annotations

__all__ = ["SequenceGaps"]


class SequenceGaps:
    """Counts of one stream: `received` samples, `lost` and `before_first` numbers (module docstring),
    `restarts` (writers seen after the first: a second publisher or a restarted one).

    A sample whose number continues a known writer's run is matched to it; otherwise to the writer
    with the highest number below it (the gap is lost), else it starts a new writer. Exact with one
    publisher per stream; with several, exact as long as their numbers do not interleave across a
    gap. At most `max_writers` writers are remembered (least recently seen forgotten first)."""

    def __init__(self, max_writers: int = 64):
        self._last: dict[int, int] = {}        # writer slot -> last sequence number
        self._next_slot = 0
        self.max_writers = int(max_writers)
        self.received = 0
        self.lost = 0
        self.before_first = 0
        self.restarts = 0

    def observe(self, sequence_number) -> int:
        """Record one received sample; returns how many numbers were unseen just before it (lost or
        before_first; 0 when the rmw gives no sequence number)."""
        self.received += 1
        if not sequence_number or sequence_number < 0:
            return 0
        n = int(sequence_number)
        best, best_last = None, -1
        for slot, last in self._last.items():
            if last + 1 == n:
                best, best_last = slot, last
                break
            if best_last < last < n:
                best, best_last = slot, last
        if best is None:
            if len(self._last) >= self.max_writers:
                self._last.pop(next(iter(self._last)))
            if self._next_slot:
                self.restarts += 1
            best, best_last = self._next_slot, 0
            self._next_slot += 1
            self.before_first += n - 1
        else:
            self.lost += n - best_last - 1
        self._last.pop(best, None)
        self._last[best] = n                   # re-inserted: dict order is least recently used first
        return n - best_last - 1
