"""wing_sim.realtime.collector: the garbage-collection policy of the real-time loops (freeze the
start-up heap, no automatic collection, idle collections between ticks, bounded garbage) and the
gc.callbacks pause record. Plain Python, no ROS."""
import gc
import weakref

import pytest

from wing_sim.realtime.collector import GcPauses, RealtimeCollector


class Node:
    """A container object that can be put in a reference cycle and watched through a weakref."""


def cycle():
    """Two objects referring to each other, unreachable once returned weakref is all that is kept."""
    a, b = Node(), Node()
    a.other, b.other = b, a
    return weakref.ref(a)


@pytest.fixture
def collector():
    was_enabled = gc.isenabled()
    c = RealtimeCollector(interval_s=1.0, young_limit=10_000, slack_s=0.3e-3, hard_limit=100_000, max_interval_s=10.0)
    c.enter()
    yield c
    c.exit()
    assert gc.isenabled() == was_enabled


def test_enter_freezes_the_heap_and_stops_automatic_collection(collector):
    assert not gc.isenabled()
    assert gc.get_freeze_count() > 1000          # the interpreter + numpy + test modules, at least
    with GcPauses() as pauses:
        refs = [cycle() for _ in range(5000)]    # 10 000 container objects: past the 700 threshold
    assert pauses.collections == [0, 0, 0]       # nothing collected on its own
    assert all(r() is not None for r in refs)    # the cycles wait for an idle collection


def test_idle_collects_between_ticks_only_when_due_and_with_slack(collector):
    ref = cycle()
    t0 = collector._last_s
    assert not collector.idle(t0 + 0.5, t0 + 0.5 + 0.9e-3)        # not yet due (interval 1 s)
    assert ref() is not None
    assert not collector.idle(t0 + 1.5, t0 + 1.5 + 0.1e-3)        # due, but the next tick is 0.1 ms away
    assert ref() is not None
    assert collector.idle(t0 + 1.5, t0 + 1.5 + 0.9e-3)            # due and 0.9 ms of slack
    assert ref() is None
    assert collector.forced == 0


def test_many_pending_allocations_make_a_collection_due_early(collector):
    refs = [cycle() for _ in range(6000)]                       # 12 000 > young_limit 10 000
    assert collector.pending() >= 10_000
    t0 = collector._last_s
    assert collector.idle(t0 + 0.01, t0 + 0.01 + 0.9e-3)
    assert all(r() is None for r in refs)


def test_garbage_bound_collects_even_without_slack(collector):
    t0 = collector._last_s
    ref = cycle()
    assert collector.idle(t0 + 10.0, t0 + 10.0)                 # max_interval_s reached, no slack at all
    assert ref() is None and collector.forced == 1
    refs = [cycle() for _ in range(50_001)]                     # > hard_limit pending
    assert collector.idle(t0 + 10.1, t0 + 10.1)
    assert all(r() is None for r in refs[::1000]) and collector.forced == 2


def test_refreeze_frees_the_cycles_of_objects_that_were_frozen(collector):
    holder = [Node()]
    holder[0].self = holder[0]
    ref = weakref.ref(holder[0])
    collector.refreeze()                 # holder[0] is now frozen
    holder.clear()                       # dropped: a cycle of the frozen heap
    t0 = collector._last_s
    collector.idle(t0 + 2.0, t0 + 3.0)   # an ordinary collection does not walk the frozen heap
    assert ref() is not None
    collector.refreeze()
    assert ref() is None


def test_nested_loops_re_enable_collection_only_when_the_last_one_exits():
    outer, inner = RealtimeCollector(), RealtimeCollector()
    outer.enter()
    inner.enter()
    inner.exit()
    assert not gc.isenabled()
    outer.exit()
    assert gc.isenabled()


def test_pauses_are_counted_per_generation_with_their_duration():
    with GcPauses() as pauses:
        gc.collect(0)
        gc.collect(2)
        gc.collect(2)
    assert pauses.collections == [1, 0, 2]
    assert 0 < pauses.max_s[2] <= pauses.total_s[2]
    values = pauses.as_values()
    assert values["gc_collections_gen2"] == 2 and values["gc_pause_ms_max_gen2"] == pytest.approx(1e3 * pauses.max_s[2])
    assert pauses.as_dict()["gen0"]["collections"] == 1
    pauses.clear()
    assert pauses.collections == [0, 0, 0]
    assert pauses._callback not in gc.callbacks
