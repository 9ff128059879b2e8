"""The turbulence generator against the spectra it is meant to have (Dryden, von Karman)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.linalg import solve_continuous_lyapunov
from scipy.signal import welch

from wing_sim.disturbances.turbulence import (
    TurbulenceGenerator,
    TurbulenceSpec,
    _discretise,
    _stationary_covariance,
    parse_turbulence,
    shaping_filter,
)

U = 25.0
# A short length scale (T = L / U = 0.4 s) so that 4 h of simulated time hold 36000 correlation times:
# the variance estimate's own 1-sigma error is sqrt(5 T / (4 T_rec)) ~ 0.6 % (Dryden), well inside 2 %.
L_SHORT = 10.0
RECORD_S = 4 * 3600.0
# 4 bands of x4.2 over 0.1-30 rad/s: the lowest holds (0.32 rad/s / 2 pi) * 4 h ~ 720 periodogram bins,
# chi^2 with ~1400 degrees of freedom: a 1-sigma statistical error of ~4 % on its mean PSD
BAND_EDGES = np.geomspace(0.1, 30.0, 5)


def filter_psd(spec, omega):
    A, B, C = shaping_filter(spec, U)
    H = np.array([(C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B))[0, 0] for w in omega])
    return np.abs(H) ** 2 / math.pi


def band_ratios(series, rate_hz, spec):
    """Welch PSD (one-sided, per rad/s) / Phi_w, averaged over each band of BAND_EDGES."""
    f, p = welch(series, fs=rate_hz, nperseg=2 ** 17 if rate_hz > 600 else 2 ** 16)
    omega, phi = 2 * math.pi * f, p / (2 * math.pi)
    ratios = []
    for lo, hi in zip(BAND_EDGES[:-1], BAND_EDGES[1:]):
        sel = (omega >= lo) & (omega < hi)
        ratios.append(phi[sel].mean() / spec.psd(omega[sel], U).mean())
    return np.array(ratios)


@pytest.mark.parametrize("model", ["dryden", "von_karman"])
def test_spectra_integrate_to_sigma_squared(model):
    spec = TurbulenceSpec(model, 1.5, 533.4)
    total = quad(lambda w: float(spec.psd(w, U)), 0, np.inf, limit=400)[0]
    assert total == pytest.approx(1.5**2, rel=2e-5)  # 1.339 is MIL-F-8785C's rounding of 1.33876


def test_dryden_filter_is_exact_and_von_karman_within_its_stated_error():
    omega = np.geomspace(1e-4, 300.0, 200)
    dry = TurbulenceSpec("dryden", 1.0, 533.4)
    assert np.allclose(filter_psd(dry, omega), dry.psd(omega, U), rtol=1e-10)
    vk = TurbulenceSpec("von_karman", 1.0, 533.4)
    ratio = filter_psd(vk, omega) / vk.psd(omega, U)
    sel = 1.339 * 533.4 / U * omega <= 3e4
    assert np.all(np.abs(ratio[sel] - 1.0) < 0.013)
    # stationary variance of the filter: sigma^2 (Dryden exact, von Karman 0.5 % low)
    for spec, tol in ((dry, 1e-12), (vk, 6e-3)):
        A, B, C = shaping_filter(spec, U)
        var = (C @ solve_continuous_lyapunov(A, -B @ B.T) @ C.T)[0, 0]
        assert var == pytest.approx(1.0, abs=tol)


def test_discretisation_is_exact_and_keeps_the_stationary_covariance():
    spec = TurbulenceSpec("von_karman", 1.0, 100.0)
    A, B, _ = shaping_filter(spec, U)
    P = solve_continuous_lyapunov(A, -B @ B.T)
    phi, gd = _discretise(spec, U, 0.001)
    assert np.allclose(phi @ P @ phi.T + gd @ gd.T, P, rtol=0, atol=1e-12 * np.abs(P).max())


@pytest.mark.parametrize("model", ["dryden", "von_karman"])
def test_generated_series_has_the_variance_and_spectrum(model):
    """4 h at 1 kHz and at 500 Hz: variance within 2 % of sigma^2, band PSD within 10 % of Phi_w
    over 0.1-30 rad/s, the same statistics at both rates."""
    spec = TurbulenceSpec(model, 2.0, L_SHORT, seed=11)
    results = {}
    for rate in (1000, 500):
        w = TurbulenceGenerator(spec, U, 1.0 / rate).block(int(RECORD_S * rate))
        ratios = band_ratios(w, rate, spec)
        assert w.var() == pytest.approx(4.0, rel=0.02), rate
        assert np.all(np.abs(ratios - 1.0) < 0.10), (rate, ratios)
        results[rate] = (w.var(), ratios)
    assert results[1000][0] == pytest.approx(results[500][0], rel=0.03)
    assert np.allclose(results[1000][1], results[500][1], rtol=0.15)


def test_long_length_scale_low_band_follows_dryden():
    """L = 533.4 m at 25 m/s (T = 21 s): 6 h at 100 Hz, PSD in the same bands within 10 %."""
    spec = TurbulenceSpec("dryden", 1.0, 533.4, seed=5)
    w = TurbulenceGenerator(spec, U, 0.01).block(int(6 * 3600 * 100))
    f, p = welch(w, fs=100, nperseg=2 ** 14)
    omega, phi = 2 * math.pi * f, p / (2 * math.pi)
    for lo, hi in zip(BAND_EDGES[:-1], BAND_EDGES[1:]):
        sel = (omega >= lo) & (omega < hi)
        assert phi[sel].mean() / spec.psd(omega[sel], U).mean() == pytest.approx(1.0, abs=0.10)


def test_same_seed_same_series_block_or_tick_by_tick():
    spec = TurbulenceSpec("von_karman", 1.0, 533.4, seed=7)
    a = TurbulenceGenerator(spec, U, 0.001).block(5000)
    g = TurbulenceGenerator(spec, U, 0.001)
    b = np.array([g.advance() for _ in range(5000)])
    assert np.array_equal(a, b)
    assert np.array_equal(a, TurbulenceGenerator(spec, U, 0.001).block(5000))
    other = TurbulenceGenerator(TurbulenceSpec("von_karman", 1.0, 533.4, seed=8), U, 0.001).block(5000)
    assert not np.allclose(a, other)


def test_buffered_generator_equals_plain_recursion_across_airspeed_changes():
    """advance()/block() read a buffer filtered ahead (NOISE_ROWS, AHEAD_TICKS): with airspeed changes
    mid-buffer and across a refill, the series equals the plain recursion x_{k+1} = Phi(U_k) x_k + Gd(U_k) n_k
    written here with numpy (the same seeded draws: x_0 from P0, then one noise row per tick)."""
    spec = TurbulenceSpec("von_karman", 1.5, 200.0, seed=3)
    dt = 0.002
    # (airspeeds, how): tick by tick with set_airspeed before each advance, or one block at one airspeed
    segments = [([20.0] * 8, "tick"), ([20.0] * 292, "block"), ([21.0, 22.0, 23.0, 24.0, 25.0], "tick"),
                ([25.0] * 700, "block"), ([25.0] * 3, "tick"), ([30.0] * 492, "block"), ([30.0] * 300, "tick"),
                ([28.0] * 1200, "block")]                 # the refills (1024 rows) fall inside segments
    g = TurbulenceGenerator(spec, 20.0, dt)
    got, speeds = [], []
    for us, how in segments:
        speeds += us
        if how == "block":
            g.set_airspeed(us[0])
            got.extend(g.block(len(us)))
        else:
            for u in us:
                g.set_airspeed(u)
                got.append(g.advance())
    got = np.array(got)
    rng = np.random.Generator(np.random.PCG64(3))
    p0 = _stationary_covariance(spec.model)
    lam, vec = np.linalg.eigh(0.5 * (p0 + p0.T))
    x = (vec * np.sqrt(np.clip(lam, 0.0, None))) @ rng.standard_normal(p0.shape[0])
    c = shaping_filter(spec, 20.0)[2][0]
    expected = []
    for U in speeds:
        phi, gd = _discretise(spec, U, dt)
        x = phi @ x + gd @ rng.standard_normal(x.size)
        expected.append(c @ x)
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-12)
    assert g.ticks == len(speeds) == 3000 and np.allclose(g.x, x, rtol=1e-10, atol=1e-12)


def test_airspeed_change_keeps_the_state_and_rescales_time():
    spec = TurbulenceSpec("dryden", 1.0, 100.0, seed=1)
    g = TurbulenceGenerator(spec, 10.0, 0.001)
    g.block(100)
    x = g.x.copy()
    g.set_airspeed(40.0)
    assert np.array_equal(g.x, x) and g.airspeed_mps == 40.0


def test_turbulence_option_parsing_names_the_bad_key():
    spec = parse_turbulence("dryden:sigma=1,length=533.4,seed=7")
    assert spec == TurbulenceSpec("dryden", 1.0, 533.4, 7)
    assert parse_turbulence("von_karman:sigma=0.5").model == "von_karman"
    with pytest.raises(ValueError, match=r"--turbulence: model must be one of dryden, von_karman, got 'kaimal'"):
        parse_turbulence("kaimal:sigma=1")
    with pytest.raises(ValueError, match=r"--turbulence: unknown key 'sd'"):
        parse_turbulence("dryden:sd=1")
    with pytest.raises(ValueError, match=r"--turbulence: sigma: must be a finite rms velocity"):
        parse_turbulence("dryden:sigma=-1")
    with pytest.raises(ValueError, match=r"--turbulence: seed must be a number"):
        parse_turbulence("dryden:seed=1.5")
    with pytest.raises(ValueError, match="airspeed_mps"):
        TurbulenceGenerator(spec, 0.0, 0.001)
