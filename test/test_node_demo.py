"""wing_sim.ros.demo's schedule and flutter-onset detection, on signals with a known answer."""
import numpy as np
import pytest

from wing_sim.ros.demo import AirspeedSchedule, kick_times, onset


def test_schedule_holds_ramps_and_holds():
    s = AirspeedSchedule(25.0, 36.0, 5.0, 40.0)
    assert [s(0.0), s(5.0), s(22.5), s(40.0), s(60.0)] == [25.0, 25.0, pytest.approx(30.5), 36.0, 36.0]
    with pytest.raises(ValueError, match="t_ramp_s"):
        AirspeedSchedule(25.0, 36.0, 10.0, 5.0)


def test_kick_times():
    assert kick_times(1.0, 2.0, 8.0) == [1.0, 3.0, 5.0, 7.0]


def test_onset_finds_the_first_growing_kick_response():
    """Kicks every 2 s; the response decays (rate -1/s) after the first three kicks and grows (+0.2/s)
    after the fourth: onset is the kick at t = 7 s."""
    t = np.arange(0.0, 12.0, 0.001)
    kicks = kick_times(1.0, 2.0, 11.0)
    y = np.zeros_like(t)
    for k in kicks:
        m = (t >= k) & (t < k + 2.0)
        rate = -1.0 if k < 7.0 else 0.2
        y[m] = 0.01 * np.exp(rate * (t[m] - k)) * np.sin(2 * np.pi * 3.5 * (t[m] - k))
    k, early, late = onset(t, y, kicks, 2.0)
    assert k == 7.0 and late > early
    assert onset(t[t < 7.0], y[t < 7.0], kicks[:3], 2.0) is None
    # a kick that reached the node only 0.6 s late leaves its first window at rest: not a growth
    late_kick = np.where((t >= 1.0) & (t < 1.6), 0.0, y)
    late_kick[(t >= 1.6) & (t < 3.0)] = 0.01 * np.sin(2 * np.pi * 3.5 * (t[(t >= 1.6) & (t < 3.0)] - 1.6))
    assert onset(t, late_kick, kicks, 2.0)[0] == 7.0
