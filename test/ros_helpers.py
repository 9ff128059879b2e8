"""Waiting helpers for the test publishers that stand in for a wing node (run as scripts in a child
process, so this module must not import conftest: that claims a ROS domain)."""
from __future__ import annotations

import time

__all__ = ["wait_until_matched", "wait_for_recorder_progress"]


def wait_until_matched(publishers, timeout_s: float = 60.0) -> None:
    """Until every publisher has matched a subscription (the writer side of discovery: a message
    published before it would not reach the reader); AssertionError naming the topics after timeout_s."""
    deadline = time.monotonic() + timeout_s
    while any(p.get_subscription_count() == 0 for p in publishers):
        if time.monotonic() > deadline:
            unmatched = [p.topic_name for p in publishers if p.get_subscription_count() == 0]
            raise AssertionError(f"no subscription matched within {timeout_s} s: {unmatched}")
        time.sleep(0.01)


def wait_for_recorder_progress(node, last_tick_s: float, timeout_s: float = 120.0) -> float | None:
    """Spin `node` until a recorder reports (~/recorder_progress of the node's name) that it has
    written every per-tick topic up to last_tick_s (s); the last written time reported (s), None if
    no report came. Call it before stopping the recorder, so that nothing is still in flight."""
    import rclpy

    from wing_sim_msgs_py import conversions as cv
    from wing_sim_msgs_py import qos, topics

    written = [None]

    def on_progress(msg):
        written[0] = cv.recorder_progress_from_msg(msg).written_time_s

    sub = node.create_subscription(cv.message_class(topics.RECORDER_PROGRESS.type),
                                   topics.fully_qualified(topics.RECORDER_PROGRESS.name),
                                   on_progress, qos.profile(topics.RECORDER_PROGRESS))
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and (written[0] is None or written[0] < last_tick_s - 1e-9):
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_subscription(sub)
    return written[0]
