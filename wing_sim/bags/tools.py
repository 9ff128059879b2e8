"""Recorded wing runs (rosbag2 bags, MCAP or sqlite3 storage) as plain data, in one import: summary,
tables, CSV, rerun recordings, LCO analysis, and recovery of a bag whose recorder was killed.

The tools live in one module per concept: `reading` (opening, topic matching, summary, messages),
`tables` (plain rows, CSV), `analysis` (tip history, LCO, gust response), `rrd` (rerun) and
`recover`. Reading uses `rosbags` (no rclpy node, no ROS install needed beyond the message packages
that wing_sim_msgs_py.conversions imports).
"""
from __future__ import annotations

from wing_sim.bags.analysis import analyze_lco, gust_response, tip_history
from wing_sim.bags.reading import (
    BagSummary,
    TopicSummary,
    bag_custom_data,
    endpoint_for,
    find_topic,
    read_messages,
    summarize,
)
from wing_sim.bags.recover import RecoveryReport, recover_bag
from wing_sim.bags.rrd import to_rrd
from wing_sim.bags.tables import plain_rows, topic_table, write_csv

__all__ = [
    "TopicSummary", "BagSummary", "summarize", "endpoint_for", "read_messages", "topic_table",
    "write_csv", "tip_history", "analyze_lco", "to_rrd", "RecoveryReport", "recover_bag",
    "bag_custom_data", "find_topic", "plain_rows", "gust_response",
]
