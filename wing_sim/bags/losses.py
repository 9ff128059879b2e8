"""Losses of a recording, counted where they happen and found again in the bag (no rclpy).

Two independent witnesses of a lost message:

- the rmw publication sequence number that rclpy hands a raw subscription callback in its
  MessageInfo (`publication_sequence_number`: 1, 2, 3, ... per publisher, Fast DDS on Jazzy): a jump
  from n to n + k + 1 means k messages of that publisher never reached the recorder (overwritten in a
  KEEP_LAST history, refused by a full reader, lost in transport). `SequenceLosses` counts them per
  topic while recording (the one counter, `wing_sim.realtime.sequence.SequenceGaps`, per topic);
  the recorder writes the counts into the bag's custom_data.
- the header stamps (simulated time): every state message of tick k carries k / rate_hz, so a stamp
  step longer than the run's regular step is a gap (`stamp_gaps`). This is what `wing-sim bag info`
  and `bag analyze` check in any bag, also one written by another recorder.

`header_stamp_ns` reads the stamp straight from the CDR bytes (every stamped wing message and
rosgraph_msgs/Clock begins with a builtin_interfaces/Time), so neither needs a decoded message.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from wing_sim.realtime.sequence import SequenceGaps

__all__ = ["SequenceLosses", "header_stamp_ns", "StampGaps", "stamp_gaps", "bag_stamp_gaps",
           "LOSS_KEY_PREFIX", "losses_from_custom_data", "BEFORE_FIRST_KEY_PREFIX", "before_first_from_custom_data"]

LOSS_KEY_PREFIX = "wing_sim.lost_messages."
BEFORE_FIRST_KEY_PREFIX = "wing_sim.published_before_first."
"""custom_data key prefix: per topic, messages its publishers had published before the first one
the recorder got (the recording began later, or the first ones never reached it: not counted lost)."""
"""custom_data key of the per-topic count of messages lost upstream of the recorder (sequence gaps)."""

_STAMP = struct.Struct("<iI")
_STAMP_BE = struct.Struct(">iI")


def header_stamp_ns(cdr: bytes) -> int | None:
    """The first builtin_interfaces/Time of a CDR payload (header.stamp, Clock.clock) in ns, or None
    if the payload is too short. Little- or big-endian CDR by its encapsulation header."""
    if len(cdr) < 12:
        return None
    sec, nanosec = (_STAMP if cdr[1] & 1 else _STAMP_BE).unpack_from(cdr, 4)
    return sec * 1_000_000_000 + nanosec


class SequenceLosses:
    """Per-topic publication-sequence gaps of a recording (`realtime.sequence.SequenceGaps` per topic).

    `add(topic, sequence)` for every message taken, in the order taken. Only `lost` numbers count:
    messages published before the first one seen of a publisher (the recorder joined late) are not
    missing from the recording, and a new or restarted publisher is counted in `restarts`. A topic
    with no sequence numbers (None: an rmw that does not give them) is counted as received only.
    """

    def __init__(self):
        self.topics: dict[str, SequenceGaps] = {}

    def add(self, topic: str, sequence: int | None) -> int:
        """Count one message; returns how many were lost just before it."""
        gaps = self.topics.get(topic)
        if gaps is None:
            gaps = self.topics[topic] = SequenceGaps()
        lost = gaps.lost
        gaps.observe(sequence)
        return gaps.lost - lost

    @property
    def total_lost(self) -> int:
        return sum(g.lost for g in self.topics.values())

    def lost_by_topic(self) -> dict[str, int]:
        return {name: g.lost for name, g in self.topics.items()}

    def before_first_by_topic(self) -> dict[str, int]:
        """{topic: numbers before the first message seen of each of its publishers}."""
        return {name: g.before_first for name, g in self.topics.items()}


def _per_topic(custom_data: dict, prefix: str) -> dict[str, int]:
    """{topic: int} from the custom_data keys `prefix + topic`."""
    return {k[len(prefix):]: int(v) for k, v in custom_data.items() if k.startswith(prefix)}


def before_first_from_custom_data(custom_data: dict) -> dict[str, int]:
    """{topic: messages published before the recorder's first one} from a bag's custom_data
    ({} for a bag written without this count)."""
    return _per_topic(custom_data, BEFORE_FIRST_KEY_PREFIX)


def losses_from_custom_data(custom_data: dict) -> dict[str, int] | None:
    """{topic: messages lost upstream of the recorder} from a bag's custom_data; None if the bag
    carries no such count (not written by a loss-counting wing_sim_recorder)."""
    out = _per_topic(custom_data, LOSS_KEY_PREFIX)
    return out if out or "wing_sim.lost_messages" in custom_data else None


@dataclass(frozen=True)
class StampGaps:
    """Gaps in a sequence of stamps (s): the regular step (s, the median step), how many samples
    are missing in all, how many gaps, the longest gap (s, the missing span), and where the gaps
    start (stamp of the last sample before each gap, s; at most the first 20)."""

    step_s: float
    missing: int
    gaps: int
    longest_s: float
    starts_s: tuple

    def to_dict(self) -> dict:
        return {"step_s": self.step_s, "missing": self.missing, "gaps": self.gaps, "longest_s": self.longest_s,
                "starts_s": list(self.starts_s)}


def stamp_gaps(time_s, step_s: float | None = None) -> StampGaps:
    """Gaps of increasing stamps `time_s` (s) against the regular step (default: the median step).

    A step of n regular steps (n > 1, to 1 % of a step) is a gap of n - 1 missing samples."""
    t = np.asarray(time_s, dtype=float)
    if t.size < 2:
        return StampGaps(float(step_s or 0.0), 0, 0, 0.0, ())
    steps = np.diff(t)
    dt = float(step_s) if step_s is not None else float(np.median(steps))
    if not dt > 0:
        return StampGaps(dt, 0, 0, 0.0, ())
    n = np.rint(steps / dt).astype(np.int64)
    where = np.flatnonzero(n > 1)
    missing = int(np.sum(n[where] - 1))
    longest = float(np.max(steps[where]) - dt) if where.size else 0.0
    return StampGaps(dt, missing, int(where.size), longest, tuple(float(t[i]) for i in where[:20]))


def bag_stamp_gaps(bag, topic_names) -> dict[str, StampGaps]:
    """{topic: StampGaps} of the header stamps of each named topic of a bag (read from the CDR bytes,
    nothing decoded); the stamps of the last run only, if they restart (a reset)."""
    from rosbags.rosbag2 import Reader

    from wing_sim.bags.reading import _bag_dir

    stamps: dict[str, list] = {name: [] for name in topic_names}
    with Reader(_bag_dir(bag)) as reader:
        conns = [c for c in reader.connections if c.topic in stamps]
        for conn, _, raw in reader.messages(connections=conns):
            stamp = header_stamp_ns(raw)
            if stamp is not None:
                stamps[conn.topic].append(stamp)
    out = {}
    for name, values in stamps.items():
        t = np.array(values, dtype=np.int64)
        restarts = np.flatnonzero(np.diff(t) <= 0)
        if restarts.size:
            t = t[restarts[-1] + 1:]
        out[name] = stamp_gaps(t * 1e-9)
    return out
