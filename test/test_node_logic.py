"""wing_sim.ros.node plain logic (no ROS graph): the absolute pacing schedule, input checks, slew
limit, parameter validation."""
import math
import os
import threading

import numpy as np
import pytest

from wing_sim.realtime.inputs import check_airspeed, check_flaps, slew
from wing_sim.realtime.pacing import ExecutorPoll, Pacer, enter_realtime
from wing_sim.realtime.parameters import PARAMETER_DEFAULTS, validate_parameters


def run_schedule(pacer, wake_times):
    """Drive a Pacer with the given wake-up times; return (ticks done after each wake, per-wake batches)."""
    ticks, done, batches = 0, [], []
    for t in wake_times:
        while True:
            n = pacer.due(t, ticks)
            ticks += n
            batches.append(n)
            if n < pacer.max_catchup:
                break
        done.append(ticks)
    return np.array(done), np.array(batches)


def test_on_time_wakeups_run_one_tick_each():
    p = Pacer(1000, 1.0, max_catchup=50)
    p.anchor(0.0, 0)
    wakes = 0.001 * np.arange(1, 1001) + 1e-5
    done, batches = run_schedule(p, wakes)
    np.testing.assert_array_equal(done, np.arange(1, 1001))
    assert p.overruns == 0 and p.resyncs == 0
    assert p.next_deadline_s(1000) == pytest.approx(1.001)


def test_stall_is_caught_up_in_bounded_batches_without_losing_ticks():
    p = Pacer(1000, 1.0, max_catchup=20)
    p.anchor(0.0, 0)
    # on time until 0.1 s, a 0.1 s stall (100 ticks owed), then 1 kHz wake-ups again
    wakes = np.concatenate([0.001 * np.arange(1, 101), [0.2001], 0.2001 + 0.001 * np.arange(1, 200)])
    ticks = 0
    per_wake = []
    for t in wakes:
        n = p.due(t, ticks)      # one batch per wake-up, as the node does
        ticks += n
        per_wake.append(n)
    assert max(per_wake) == 20                               # bounded catch-up
    # the backlog is recovered: ticks equal the schedule again after the stall
    assert ticks == math.floor(wakes[-1] * 1000 + 1e-9)
    assert p.overruns >= 5 and p.resyncs == 0


def test_long_stall_re_anchors_instead_of_bursting():
    p = Pacer(500, 1.0, max_catchup=50, max_lag_s=0.5)
    p.anchor(0.0, 0)
    assert p.due(2.0, 0) == 1            # 1000 ticks owed > 0.5 s: re-anchor, run one tick
    assert p.resyncs == 1
    assert p.due(2.0 + 0.002 + 1e-6, 1) == 1
    assert p.due(2.0 + 0.0001, 2) == 0


def test_real_time_factor_scales_the_period_and_zero_free_runs():
    p = Pacer(1000, 2.0)
    assert p.period_s == pytest.approx(0.0005)
    p.anchor(0.0, 0)
    assert p.due(0.0101, 0) == 20
    f = Pacer(1000, 0.0, max_catchup=7)
    assert f.free_running and f.due(123.0, 5) == 7
    for bad in ({"rate_hz": 0}, {"real_time_factor": -1}, {"max_catchup": 0}):
        kw = dict(rate_hz=1000, real_time_factor=1.0, max_catchup=5) | bad
        with pytest.raises(ValueError, match=list(bad)[0]):
            Pacer(**kw)


@pytest.mark.parametrize("value,kind", [(float("nan"), "nan"), (float("inf"), "inf"), (-float("inf"), "inf"),
                                        (-1.0, "negative"), (80.5, "out_of_range"), (4.0, "out_of_range"),
                                        ("abc", "nan")])
def test_check_airspeed_refusals(value, kind):
    got, reason = check_airspeed(value, (5.0, 80.0))
    assert got == kind and reason


def test_check_airspeed_accepts_limits_inclusive():
    assert check_airspeed(5.0, (5.0, 80.0)) == (None, "")
    assert check_airspeed(80.0, (5.0, 80.0)) == (None, "")


def test_check_flaps():
    limits = [0.35, 0.2]
    kind, _, cmd, sat = check_flaps([0.1, -0.1], 2, limits)
    assert kind is None and not sat
    np.testing.assert_array_equal(cmd, [0.1, -0.1])
    kind, _, cmd, sat = check_flaps([1.0, -0.5], 2, limits)
    assert kind is None and sat
    np.testing.assert_array_equal(cmd, [0.35, -0.2])
    assert check_flaps([0.1], 2, limits)[0] == "wrong_length"
    assert check_flaps([0.1, 0.1, 0.1], 2, limits)[0] == "wrong_length"
    kind, reason, cmd, _ = check_flaps([0.1, float("nan")], 2, limits)
    assert kind == "not_finite" and "[1]" in reason and cmd is None
    assert check_flaps([float("inf"), 0.0], 2, limits)[0] == "not_finite"


def test_slew():
    assert slew(20.0, 30.0, 0.005) == pytest.approx(20.005)
    assert slew(20.0, 10.0, 0.005) == pytest.approx(19.995)
    assert slew(20.0, 20.002, 0.005) == pytest.approx(20.002)
    assert slew(20.0, 30.0, 0.0) == 30.0


def test_defaults_are_valid_and_bad_sets_are_refused_with_the_parameter_name():
    assert validate_parameters(dict(PARAMETER_DEFAULTS)) is None
    bad = {
        "aero_model": "vortex", "bending_modes": 0, "rate_hz": 1000.5, "real_time_factor": -1.0,
        "structural_damping": 0.5 - 1.2, "airspeed_limits": [50.0, 10.0], "initial_airspeed": 200.0,
        "rerun": "bogus", "publish_clock": 1, "wing": "  ", "kick_tip_velocity": float("nan"),
    }
    for name, value in bad.items():
        values = dict(PARAMETER_DEFAULTS, **{name: value})
        reason = validate_parameters(values)
        assert reason is not None and name in reason, (name, reason)
    assert "airspeed_limits" in validate_parameters(dict(PARAMETER_DEFAULTS, airspeed_limits=[1.0]))
    reason = validate_parameters(dict(PARAMETER_DEFAULTS, realtime_priority=10, real_time_factor=0.0))
    assert "realtime_priority" in reason and "real_time_factor" in reason
    assert validate_parameters(dict(PARAMETER_DEFAULTS, realtime_priority=10)) is None


def test_shipped_parameter_file_matches_the_declared_parameters():
    """config/wing_sim.yaml holds every parameter, with the declared type (ROS refuses an int for a
    double and vice versa) and the declared default."""
    from pathlib import Path

    import yaml

    path = Path(__file__).resolve().parent.parent / "config" / "wing_sim.yaml"
    values = yaml.safe_load(path.read_text())["wing_sim"]["ros__parameters"]
    assert set(values) == set(PARAMETER_DEFAULTS)
    for name, default in PARAMETER_DEFAULTS.items():
        assert type(values[name]) is type(default), (name, values[name])
        assert values[name] == default, name
    assert validate_parameters(values) is None


def test_executor_poll_serves_at_most_once_per_period():
    poll = ExecutorPoll(0.0045)
    wakes = 0.001 * np.arange(0, 100) + 1e-6        # a 1 kHz loop over 0.1 s: every 5th wake-up serves
    served = [t for t in wakes if poll.due(t)]
    assert len(served) == 20
    np.testing.assert_allclose(np.diff(served), 0.005, atol=1e-9)
    assert poll.due(served[-1] + 0.0044) is False and poll.due(served[-1] + 0.0046) is True
    with pytest.raises(ValueError, match="period_s"):
        ExecutorPoll(0.0)


def _in_thread(fn):
    """fn() run in a fresh thread (whose scheduling dies with it): its result and the thread's policy."""
    out = {}

    def body():
        out["result"] = fn()
        out["policy"] = os.sched_getscheduler(0)
        out["priority"] = os.sched_getparam(0).sched_priority
    thread = threading.Thread(target=body)
    thread.start()
    thread.join()
    return out


def test_enter_realtime_gives_the_dds_priority_or_warns_in_one_line_naming_the_parameter():
    warnings = []
    assert _in_thread(lambda: enter_realtime(0, warnings.append))["policy"] == os.SCHED_OTHER and warnings == []
    bad = _in_thread(lambda: enter_realtime(100, warnings.append))          # SCHED_FIFO is 1..99
    assert bad["result"] == 0 and bad["policy"] == os.SCHED_OTHER
    assert len(warnings) == 1 and warnings[0].startswith("realtime_priority 100 not applied: ") and "\n" not in warnings[0]
    ok = _in_thread(lambda: enter_realtime(1, warnings.append))
    if len(warnings) == 2:                                                   # not permitted here (no CAP_SYS_NICE)
        assert ok["result"] == 0 and warnings[1].startswith("realtime_priority 1 not applied: ")
    else:
        assert (ok["result"], ok["policy"], ok["priority"]) == (1, os.SCHED_FIFO, 1)   # DDS threads: max(1, 1 - 1)
        assert _in_thread(lambda: enter_realtime(50, warnings.append))["result"] == 49 and len(warnings) == 1
