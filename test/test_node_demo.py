"""wing_sim.ros.demo's schedule and kick times."""
import pytest

from wing_sim.ros.demo import AirspeedSchedule, kick_times


def test_schedule_holds_ramps_and_holds():
    s = AirspeedSchedule(25.0, 36.0, 5.0, 40.0)
    assert [s(0.0), s(5.0), s(22.5), s(40.0), s(60.0)] == [25.0, 25.0, pytest.approx(30.5), 36.0, 36.0]
    with pytest.raises(ValueError, match="t_ramp_s"):
        AirspeedSchedule(25.0, 36.0, 10.0, 5.0)


def test_kick_times():
    assert kick_times(1.0, 2.0, 8.0) == [1.0, 3.0, 5.0, 7.0]
