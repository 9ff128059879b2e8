"""LCO analysis on signals whose answers are known in closed form (and the Van der Pol limit cycle)."""
import math

import numpy as np
import pytest

from wing_sim.analysis.lco import analyze, final_window, poincare_peaks, poincare_section, spectrum
from wing_sim.dynamics.integrators import integrate_reference

T = np.arange(0.0, 60.0, 0.005)


def test_sine_amplitude_frequency_rms_and_periodicity():
    y = 0.3 + 2.0 * np.sin(2 * np.pi * 3.3 * T + 0.4)
    r = analyze(T, y)
    assert r.window_s == pytest.approx((45.0, T[-1]), abs=1e-9)  # last 25 % of 60 s
    assert r.amplitude == pytest.approx(2.0, rel=1e-5)
    assert r.mean == pytest.approx(0.3, abs=0.02)  # the window holds 49.5 periods, not a whole number
    assert r.rms == pytest.approx(math.sqrt(0.3**2 + 2.0**2 / 2), rel=5e-3)
    assert r.frequency_hz == pytest.approx(3.3, rel=2e-4)
    assert r.settled and not r.decayed and r.is_lco
    assert r.periodic and r.period_multiplicity == 1 and r.peak_spread < 1e-5
    assert r.peaks == pytest.approx(np.full(r.peaks.size, 2.3), rel=1e-5)
    assert r.peaks.size in (49, 50)  # 3.3 Hz over 15 s
    assert r.spectrum.amplitude.max() == pytest.approx(2.0, rel=0.01)  # amplitude-corrected Hann


def test_decaying_and_growing_signals():
    decay = np.exp(-0.05 * T) * np.sin(2 * np.pi * 2.0 * T)
    r = analyze(T, decay)
    assert r.decayed and not r.is_lco
    assert r.growth_ratio == pytest.approx(math.exp(-0.05 * 7.5), rel=0.02)
    grow = np.exp(0.05 * T) * np.sin(2 * np.pi * 2.0 * T)
    r = analyze(T, grow)
    assert not r.decayed and not r.settled and not r.is_lco
    r = analyze(T, np.exp(-1.0 * T) * np.sin(2 * np.pi * T))  # gone to ~1e-20 of its start
    assert r.decayed and r.period_multiplicity is None


def test_period_doubling_and_quasi_periodic_signals():
    w = 2 * np.pi * 3.0
    doubled = np.sin(w * T) + 0.3 * np.sin(0.5 * w * T + 0.7)
    r = analyze(T, doubled)
    assert r.period_multiplicity == 2 and r.periodic
    assert r.frequency_hz == pytest.approx(3.0, rel=1e-3)
    distinct = np.unique(np.round(r.peaks, 4))
    assert distinct.size == 2
    quasi = np.sin(w * T) + 0.3 * np.sin(math.sqrt(2) * w * T)
    r = analyze(T, quasi)
    assert r.period_multiplicity is None and not r.periodic and r.peak_spread > 0.1
    # broadening: the quasi-periodic signal has more spectral content above 5 % of its peak
    assert analyze(T, np.sin(w * T)).spectral_width_hz < r.spectral_width_hz


def test_van_der_pol_limit_cycle():
    """x'' - mu (1 - x^2) x' + x = 0, mu = 0.1: amplitude 2 + O(mu^2), angular frequency 1 - mu^2/16."""
    mu = 0.1
    t = np.arange(0.0, 400.0, 0.02)
    _, X, _ = integrate_reference(lambda _, y: [y[1], mu * (1 - y[0] ** 2) * y[1] - y[0]], (0.0, t[-1]),
                                  [0.1, 0.0], t_eval=t, rtol=1e-10)
    r = analyze(t, X[:, 0], min_window_s=50.0)
    assert r.is_lco and r.periodic and r.period_multiplicity == 1
    assert r.amplitude == pytest.approx(2.0, abs=2e-3)
    assert 2 * np.pi * r.frequency_hz == pytest.approx(1 - mu**2 / 16, rel=5e-4)


def test_poincare_section_and_peaks():
    t = np.linspace(0.0, 10.0, 2001)
    x, y = np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)
    times, values = poincare_section(t, x, y, direction=1)  # y crosses 0 upward where x = 1
    assert times == pytest.approx(np.arange(1.0, 10.0), abs=1e-9)
    assert values == pytest.approx(np.ones(9), abs=1e-3)
    times, values = poincare_section(t, x, y, direction=-1)
    assert values == pytest.approx(-np.ones(10), abs=1e-3)
    pt, pv = poincare_peaks(t, 1.5 * np.cos(2 * np.pi * (t - 0.1234)))
    assert pv == pytest.approx(np.full(pv.size, 1.5), rel=1e-5)
    assert pt == pytest.approx(0.1234 + np.arange(pt.size), abs=1e-4)


def test_spectrum_and_window_definitions():
    t = np.arange(0.0, 20.0, 0.01)
    s = spectrum(t, 0.5 * np.cos(2 * np.pi * 4.0 * t) + 3.0)
    assert s.dominant_hz() == pytest.approx(4.0, rel=1e-4)
    assert s.amplitude[0] < 1e-6  # the mean (3.0) is removed
    w = final_window(t, 0.25, 10.0)
    assert t[w][0] == pytest.approx(10.0, abs=0.011)  # 25 % = 5 s < 10 s minimum
    w = final_window(t, 0.25, 30.0)
    assert w.start == 0  # a record shorter than the minimum: all of it


def test_bad_input():
    with pytest.raises(ValueError, match="same length"):
        analyze(T, T[:-1])
    with pytest.raises(ValueError, match="uniformly"):
        analyze(np.r_[T[:100], T[101:200]], np.zeros(199))
    with pytest.raises(ValueError, match="non-finite"):
        analyze(T, np.full(T.size, np.nan))
    with pytest.raises(ValueError, match="window_fraction"):
        analyze(T, np.sin(T), window_fraction=0.0)
    with pytest.raises(ValueError, match="direction"):
        poincare_section(T, T, T, direction=0)


def test_a_modulated_response_is_neither_decayed_nor_settled():
    """Amplitude beating 1 +- 0.3 over 20 s, largest at 46 s: the window's second half is smaller, its last
    quarter larger than the third: a modulation, not a decay."""
    y = (1.0 + 0.3 * np.cos(2 * np.pi * (T - 46.0) / 20.0)) * np.sin(2 * np.pi * 3.0 * T)
    r = analyze(T, y)
    assert r.growth_ratio < 0.98
    assert not r.decayed and not r.settled and not r.is_lco
