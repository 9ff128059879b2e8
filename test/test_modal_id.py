"""Matrix pencil and the flight-flutter analysis on signals of known frequency and damping."""
from __future__ import annotations

import numpy as np
import pytest

from wing_sim.analysis.flight_flutter import fit_flutter_speed, flight_flutter, kick_windows
from wing_sim.analysis.modal_id import matrix_pencil


def decay(t, wn, zeta, amplitude=1.0, phase=0.0):
    """A damped oscillation of natural frequency wn (rad/s) and damping ratio zeta."""
    wd = wn * np.sqrt(1.0 - zeta ** 2)
    return amplitude * np.exp(-zeta * wn * t) * np.cos(wd * t + phase)


@pytest.mark.parametrize("zeta", [0.05, 0.01, 0.0, -0.02])
def test_two_modes_frequency_and_damping(zeta):
    t = np.arange(300) * 0.01
    y = decay(t, 22.0, zeta, 1.0, 0.3) + decay(t, 9.0, 0.3, 0.6, 1.0)
    modes = matrix_pencil(y, 0.01, max_order=4)
    assert len(modes) == 2
    slow, fast = modes
    assert fast.natural_frequency_rad_s == pytest.approx(22.0, abs=1e-6)
    assert fast.damping_ratio == pytest.approx(zeta, abs=1e-7)
    assert fast.amplitude == pytest.approx(1.0, rel=1e-6)
    assert slow.damping_ratio == pytest.approx(0.3, abs=1e-7)
    assert slow.natural_frequency_rad_s == pytest.approx(9.0, abs=1e-6)


def test_noise_moves_the_damping_little():
    rng = np.random.default_rng(1)
    t = np.arange(200) * 0.01
    y = decay(t, 22.0, 0.02) + 0.01 * rng.standard_normal(t.size)      # 1 % noise
    (mode,) = [m for m in matrix_pencil(y, 0.01, max_order=2)]
    assert mode.damping_ratio == pytest.approx(0.02, abs=1e-3)
    assert mode.natural_frequency_rad_s == pytest.approx(22.0, abs=0.05)


def test_two_channels_share_their_poles():
    t = np.arange(200) * 0.01
    y = np.column_stack([decay(t, 20.0, 0.03), 0.1 * decay(t, 20.0, 0.03, phase=1.2)])
    (mode,) = matrix_pencil(y, 0.01, max_order=2)
    assert mode.damping_ratio == pytest.approx(0.03, abs=1e-8)
    assert mode.amplitude == pytest.approx(1.0, rel=1e-6)


def test_flutter_speed_of_a_linear_damping_trend():
    """A synthetic ramp: the critical mode's damping falls linearly with airspeed through zero at
    30 m/s, its frequency drifts; a well-damped mode of lower frequency rides along. The analysis
    must find 30 m/s."""
    dt, t_end = 0.001, 30.0
    t = np.arange(int(t_end / dt)) * dt
    kicks = np.arange(1.0, t_end, 2.0)
    airspeed = 20.0 + 0.4 * t                          # 20 .. 32 m/s
    y = np.zeros_like(t)
    for k in kicks:
        u = 20.0 + 0.4 * (k + 1.0)                      # the window's mean airspeed
        zeta = 0.02 * (30.0 - u) / 5.0                  # 0.02 at 25 m/s, 0 at 30 m/s
        wn = 25.0 - 0.2 * (u - 20.0)
        after = t >= k
        # a velocity kick: each kick restarts both modes from zero displacement (sine)
        y[after] = decay(t[after] - k, wn, zeta, phase=-np.pi / 2) + decay(t[after] - k, 10.0, 0.4, 0.5, -np.pi / 2)
    est = flight_flutter(t, [y], airspeed, kicks, fit_below_damping=0.03, max_growth_damping=-0.5)
    assert est.flutter_speed_mps == pytest.approx(30.0, abs=0.1)
    assert est.flutter_speed_std_mps < 0.1
    assert est.flutter_frequency_rad_s == pytest.approx(25.0 - 0.2 * 10.0, abs=0.2)


def test_fit_error_and_windows():
    speed, std, coef = fit_flutter_speed([1.0, 2.0, 3.0, 4.0], [0.3, 0.2, 0.1, 0.0])
    assert speed == pytest.approx(4.0) and std == pytest.approx(0.0, abs=1e-9)
    assert kick_windows([1.0, 3.0], 4.0) == [(1.1, 2.98), (3.1, 3.98)]
    with pytest.raises(ValueError, match="at least 3"):
        fit_flutter_speed([1.0, 2.0], [0.1, 0.0])
