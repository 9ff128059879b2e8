"""The wing node's loop keeps the garbage collector out of its ticks (wing_sim.realtime.collector):
no automatic collection while `run` steps in real time, cyclic garbage still freed between ticks,
the pauses in /diagnostics values, automatic collection back on after `run`. A real node in this
process (its own ROS context)."""
from __future__ import annotations

import gc
import os
import time
import weakref

import pytest
import rclpy
from rclpy.parameter import Parameter

from wing_sim.realtime.collector import RealtimeCollector
from wing_sim.ros.node import WingSimNode


class Cyclic:
    pass


@pytest.fixture(scope="module")
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def test_run_disables_automatic_collection_and_collects_cycles_between_ticks(context):
    node = WingSimNode(f"wing_sim_gc{os.getpid()}", context=context, parameter_overrides=[
        Parameter("rate_hz", value=200), Parameter("real_time_factor", value=1.0),
        Parameter("diagnostics_rate_hz", value=0.1)])   # one status at the start: the values below cover the run
    # collections every 0.5 s when ticks leave slack, and after 1 s at the latest (a loaded machine
    # may leave none): the cycles made below must be gone within the 2.5 s run either way
    node._collector = RealtimeCollector(interval_s=0.5, max_interval_s=1.0)
    seen = {"enabled": [], "refs": [], "end": None}

    def until(n):       # 2.5 s from the first wake-up (warm-up and the first freeze come before it)
        seen["end"] = seen["end"] or time.monotonic() + 2.5
        seen["enabled"].append(gc.isenabled())
        if len(seen["refs"]) < 50:            # cyclic garbage made in the loop's first wake-ups
            a = Cyclic()
            a.me = a
            seen["refs"].append(weakref.ref(a))
        return time.monotonic() >= seen["end"]

    try:
        node.run(until=until)
        values = node.diagnostic_values()[2]
    finally:
        node.destroy_node()
    assert seen["enabled"] and not any(seen["enabled"])
    assert gc.isenabled()
    assert all(r() is None for r in seen["refs"])            # freed by the loop's collections
    assert values["gc_collections_gen2"] >= 2                # those idle collections, timed
    assert 0 < values["gc_pause_ms_max_gen2"] < 50
    assert values["gc_collections_gen0"] == 0 and values["gc_collections_gen1"] == 0
    assert node.ticks >= 0.8 * 2.5 * 200
