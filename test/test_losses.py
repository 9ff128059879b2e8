"""Loss accounting (sequence gaps, stamp gaps, stamps from CDR) and the node's backpressure logic."""
from __future__ import annotations

import pytest

from wing_sim.bags.losses import SequenceLosses, header_stamp_ns, losses_from_custom_data, stamp_gaps
from wing_sim.realtime.backpressure import MatchWait, RecorderProgress
from wing_sim.realtime.sequence import SequenceGaps


def test_sequence_gaps_count_jumps_not_a_late_start_or_a_new_publisher():
    g = SequenceLosses()
    for seq in (5, 6, 7, 10, 11, 15):          # joined at 5; 8, 9 and 12..14 lost
        g.add("/a", seq)
    assert g.topics["/a"].lost == 5 and g.topics["/a"].received == 6
    g.add("/a", 1)                              # a restarted publisher: not a loss
    g.add("/a", 3)
    assert g.topics["/a"].lost == 6 and g.topics["/a"].restarts == 1
    g.add("/b", None)                           # no sequence numbers: received only
    assert g.lost_by_topic() == {"/a": 6, "/b": 0} and g.total_lost == 6


def test_one_counter_two_policies_the_node_counts_what_came_before_the_first_sample():
    """The same numbers: the recorder's losses are the gaps after the first sample (4), the node's
    dropped commands also the 4 numbers before it (every published command accounted for)."""
    g = SequenceGaps()
    unseen = sum(g.observe(n) for n in (5, 6, 7, 10, 11, 15))
    assert (g.lost, g.before_first, unseen, g.received) == (5, 4, 9, 6)


def test_interleaved_publishers_are_not_counted_as_losses():
    """Two publishers on one topic (e.g. /diagnostics from the node and the controller), numbers
    interleaved without gaps: no loss, one new publisher; a real gap in one of them is counted."""
    g = SequenceGaps()
    for n in (1, 1, 2, 2, 3, 3, 4, 6, 5):      # writer A 1..4, 6 (5 lost); writer B 1..3, 5 (4 lost)
        g.observe(n)
    assert (g.lost, g.restarts, g.before_first) == (2, 1, 0)


def test_stamp_gaps():
    t = [0.000, 0.001, 0.002, 0.005, 0.006, 0.010]
    g = stamp_gaps(t)
    assert (g.missing, g.gaps, g.starts_s) == (5, 2, (0.002, 0.006))
    assert g.longest_s == pytest.approx(0.003)
    assert stamp_gaps([0.0, 0.001, 0.002]).missing == 0


def test_header_stamp_from_cdr_equals_the_message_stamp():
    from rclpy.serialization import serialize_message
    from rosbags.typesys import Stores, get_typestore

    from wing_sim_msgs_py import conversions as cv

    store = get_typestore(Stores.ROS2_JAZZY)
    for msg in (cv.tip_state_msg(12.345678912, 0.1, 0.2, 0.3, 0.4), cv.clock_msg(7.000000001)):
        raw = serialize_message(msg)
        t = msg.header.stamp if hasattr(msg, "header") else msg.clock
        assert header_stamp_ns(raw) == t.sec * 10 ** 9 + t.nanosec
    decoded = store.deserialize_cdr(serialize_message(cv.clock_msg(3.5)), "rosgraph_msgs/msg/Clock")
    assert header_stamp_ns(store.serialize_cdr(decoded, "rosgraph_msgs/msg/Clock", little_endian=False)) == 3_500_000_000


def test_losses_from_custom_data():
    assert losses_from_custom_data({"wing_sim.lost_messages": "3", "wing_sim.lost_messages./a": "3"}) == {"/a": 3}
    assert losses_from_custom_data({"wing_sim.dropped_messages": "0"}) is None


def test_backpressure_window_staleness_and_waiting_recorders():
    p = RecorderProgress(window_ticks=100, stale_s=1.0)
    assert p.allowed(0, 0.0) is None                     # no recorder: free
    p.report("/r1", None, 0.0, node_tick=40)             # nothing written yet: held from where it came
    assert p.allowed(40, 0.1) == 100
    p.report("/r1", 120, 0.2, node_tick=200)
    assert p.allowed(200, 0.3) == 20
    p.report("/r2", 150, 0.3, node_tick=200)
    assert p.allowed(220, 0.4) == 0 and p.waits == 1     # the slowest recorder holds it
    assert p.allowed(220, 1.25) == 30                    # r1 silent for > 1 s: forgotten
    assert p.stale_recorders == 1
    assert p.allowed(220, 5.0) is None and p.stale_recorders == 2
    with pytest.raises(ValueError, match="window_ticks"):
        RecorderProgress(window_ticks=0)


def test_match_wait_holds_until_matched_or_patience_once_per_situation():
    w = MatchWait()
    calls = []
    matched = lambda: calls.append(1) or len(calls) >= 3     # matches at the third check
    assert w.ready((1, False), matched, 0.0, 2.0) is False
    assert w.ready((1, False), matched, 0.1, 2.0) is False
    assert w.ready((1, False), matched, 0.2, 2.0) is True
    assert w.ready((1, False), matched, 0.3, 2.0) is True and len(calls) == 3   # settled: not checked again
    assert w.waited_s == pytest.approx(0.2) and w.gave_up == 0
    never = lambda: False                                     # a recorder of some topics only
    assert w.ready((2, False), never, 1.0, 2.0) is False      # a new recorder: wait again
    assert w.ready((2, False), never, 2.9, 2.0) is False
    assert w.ready((2, False), never, 3.0, 2.0) is True and w.gave_up == 1
    assert w.waited_s == pytest.approx(2.0)
