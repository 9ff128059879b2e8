"""Limit-cycle detection from a sampled time history (one signal y(t), uniform sampling, SI units).

Settled final window: the last `window_fraction` (default 25 %) of the record, at least
`min_window_s` long (default 10 s or the whole record if shorter). Within it:
- amplitude = half the peak-to-peak value (docs/model.md), mean, RMS (about zero, as the seed's Fig. 15);
- growth ratio = amplitude of the window's second half / amplitude of its first half: settled when
  within 1 +- settle_tol (2 %); decayed when the amplitude is below decay_floor (1e-3) times the
  record's largest |y|, or when the growth ratio is below 1 - settle_tol and the amplitudes of the
  window's four quarters decrease one after the other (an irregular, modulated response whose
  amplitude merely fluctuates is neither settled nor decayed);
- dominant frequency: peak of the Hann-windowed, 8x zero-padded FFT of y - mean, refined by a parabola
  through the log amplitudes of the three bins around it;
- Poincare section: the local maxima of y (peak values, parabola-refined); period multiplicity k = the
  smallest k in 1, 2, 4, 8 with |peak_{i+k} - peak_i| <= periodic_tol (1 %) of the amplitude for all i,
  None (not periodic: quasi-periodic or chaotic) otherwise; periodic = k is not None.
An LCO is a settled, non-decayed window; `LCOResult.is_lco` says so.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Spectrum", "LCOResult", "analyze", "lco_summary", "spectrum", "poincare_peaks", "poincare_section",
           "final_window"]


@dataclass(frozen=True)
class Spectrum:
    """Single-sided amplitude spectrum (Hann window, amplitude-corrected: a sine of amplitude A shows A)."""

    frequency_hz: np.ndarray
    amplitude: np.ndarray

    def dominant_hz(self) -> float:
        """Frequency of the largest line (DC excluded), parabola-refined on log amplitude."""
        a = self.amplitude
        k = 1 + int(np.argmax(a[1:]))
        if 1 < k < a.size - 1 and a[k - 1] > 0 and a[k + 1] > 0:
            l0, l1, l2 = np.log(a[k - 1]), np.log(a[k]), np.log(a[k + 1])
            denom = l0 - 2 * l1 + l2
            offset = 0.5 * (l0 - l2) / denom if denom != 0 else 0.0
            return float(self.frequency_hz[k] + offset * (self.frequency_hz[1] - self.frequency_hz[0]))
        return float(self.frequency_hz[k])

    def width_above_hz(self, fraction: float = 0.05) -> float:
        """Total width (Hz) of the frequency bands whose amplitude exceeds `fraction` of the peak (DC excluded).

        A measure of spectral broadening: a few narrow lines for a periodic LCO, wide bands for chaos.
        """
        a = self.amplitude[1:]
        df = self.frequency_hz[1] - self.frequency_hz[0]
        return float(np.count_nonzero(a > fraction * a.max()) * df)


@dataclass(frozen=True)
class LCOResult:
    """Analysis of one signal over its settled final window (see module docstring; units of y)."""

    window_s: tuple[float, float]
    amplitude: float
    mean: float
    rms: float
    frequency_hz: float
    growth_ratio: float
    settled: bool
    decayed: bool
    periodic: bool
    period_multiplicity: int | None
    peak_spread: float  # (max - min) of the Poincare peaks / amplitude
    peak_times_s: np.ndarray
    peaks: np.ndarray
    spectrum: Spectrum

    @property
    def is_lco(self) -> bool:
        return self.settled and not self.decayed

    @property
    def spectral_width_hz(self) -> float:
        return self.spectrum.width_above_hz(0.05)


def _check_signal(t, y) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape != t.shape:
        raise ValueError(f"t, y: expected two 1-D arrays of the same length, got {t.shape} and {y.shape}")
    if t.size < 16:
        raise ValueError(f"t: need at least 16 samples, got {t.size}")
    dt = np.diff(t)
    if np.any(dt <= 0) or np.ptp(dt) > 1e-6 * dt.mean():
        raise ValueError("t: samples must be uniformly spaced and increasing")
    if not np.all(np.isfinite(y)):
        raise ValueError("y: contains non-finite values")
    return t, y


def final_window(t: np.ndarray, window_fraction: float = 0.25, min_window_s: float = 10.0) -> slice:
    """Index slice of the settled final window: last window_fraction of the record, >= min_window_s."""
    if not 0 < window_fraction <= 1:
        raise ValueError(f"window_fraction: must lie in (0, 1], got {window_fraction!r}")
    span = t[-1] - t[0]
    length = min(span, max(window_fraction * span, min_window_s))
    start = int(np.searchsorted(t, t[-1] - length - 1e-12))
    return slice(start, t.size)


def spectrum(t: np.ndarray, y: np.ndarray, pad: int = 8) -> Spectrum:
    """Hann-windowed, zero-padded (pad x) single-sided amplitude spectrum of y - mean(y)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    dt = (t[-1] - t[0]) / (t.size - 1)
    w = np.hanning(y.size)
    nfft = int(2 ** np.ceil(np.log2(pad * y.size)))
    spec = np.fft.rfft((y - y.mean()) * w, nfft)
    amp = 2.0 * np.abs(spec) / w.sum()
    return Spectrum(np.fft.rfftfreq(nfft, dt), amp)


def poincare_peaks(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local maxima of y: (times s, values), refined by a parabola through each 3-sample peak.

    The section dy/dt = 0, d2y/dt2 < 0 of the trajectory: the values a bifurcation diagram plots.
    """
    t, y = np.asarray(t, float), np.asarray(y, float)
    k = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])) + 1
    if k.size == 0:
        return np.zeros(0), np.zeros(0)
    y0, y1, y2 = y[k - 1], y[k], y[k + 1]
    denom = y0 - 2 * y1 + y2
    safe = np.where(denom != 0, denom, 1.0)
    offset = np.where(denom != 0, 0.5 * (y0 - y2) / safe, 0.0)
    dt = t[1] - t[0]
    return t[k] + offset * dt, y1 - 0.25 * (y0 - y2) * offset


def poincare_section(t: np.ndarray, x: np.ndarray, y: np.ndarray, level: float = 0.0, direction: int = 1):
    """Values of x where y crosses `level` upward (direction=1) or downward (-1): (times s, x values).

    Linear interpolation between the two samples around each crossing.
    """
    t, x, y = (np.asarray(a, float) for a in (t, x, y))
    if direction not in (1, -1):
        raise ValueError(f"direction: expected 1 or -1, got {direction!r}")
    d = (y - level) * direction
    k = np.flatnonzero((d[:-1] < 0) & (d[1:] >= 0))
    frac = d[k] / (d[k] - d[k + 1])
    return t[k] + frac * (t[k + 1] - t[k]), x[k] + frac * (x[k + 1] - x[k])


def _multiplicity(peaks: np.ndarray, amplitude: float, tol: float) -> int | None:
    for k in (1, 2, 4, 8):
        if peaks.size >= 2 * k + 1 and np.max(np.abs(peaks[k:] - peaks[:-k])) <= tol * amplitude:
            return k
    return None


def analyze(t, y, window_fraction: float = 0.25, min_window_s: float = 10.0, settle_tol: float = 0.02,
            decay_floor: float = 1e-3, periodic_tol: float = 0.01) -> LCOResult:
    """Settled-window LCO analysis of signal y(t) (module docstring gives every definition)."""
    t, y = _check_signal(t, y)
    win = final_window(t, window_fraction, min_window_s)
    tw, yw = t[win], y[win]
    half = yw.size // 2
    amp = 0.5 * float(np.ptp(yw))
    a1, a2 = 0.5 * float(np.ptp(yw[:half])), 0.5 * float(np.ptp(yw[half:]))
    growth = a2 / a1 if a1 > 0 else (1.0 if a2 == 0 else np.inf)
    scale = float(np.max(np.abs(y)))
    tiny = amp <= decay_floor * scale or scale == 0.0
    quarters = [0.5 * float(np.ptp(q)) for q in np.array_split(yw, 4)]
    falling = all(b < a for a, b in zip(quarters[:-1], quarters[1:]))
    decayed = bool(tiny or (growth < 1.0 - settle_tol and falling))
    settled = bool(abs(growth - 1.0) <= settle_tol or tiny)
    peak_t, peaks = poincare_peaks(tw, yw)
    spread = float(np.ptp(peaks) / amp) if peaks.size and amp > 0 else 0.0
    mult = None if tiny else _multiplicity(peaks, amp, periodic_tol)
    spec = spectrum(tw, yw)
    return LCOResult(
        window_s=(float(tw[0]), float(tw[-1])), amplitude=amp, mean=float(yw.mean()),
        rms=float(np.sqrt(np.mean(yw**2))), frequency_hz=spec.dominant_hz(), growth_ratio=float(growth),
        settled=settled, decayed=decayed, periodic=mult is not None, period_multiplicity=mult,
        peak_spread=spread, peak_times_s=peak_t, peaks=peaks, spectrum=spec)


def lco_summary(time_s, tip_deflection_m, tip_twist_rad, valid: bool = True, window_fraction: float = 0.25,
                root_bending_moment_nm=None) -> dict:
    """The LCO block of `wing-sim simulate --json` (and of `wing-sim bag analyze`) from tip time series.

    time_s (s), tip_deflection_m (m), tip_twist_rad (rad): samples of one run; valid: the run stayed
    in the model's validity range (an invalid run reports no LCO). Returns lco (amplitudes m / deg,
    frequency Hz, periodicity; None when there is none), decayed, settled, growth ratios, the
    analysed window (s), RMS and amplitudes of the settled final window (with the RMS of the root
    bending moment, N m, when its series is given).
    """
    time_s = np.asarray(time_s, dtype=float)
    if time_s.size < 16:
        return {"lco": None, "decayed": False, "settled": False, "window_s": None, "rms": None}
    deflection = analyze(time_s, tip_deflection_m, window_fraction=window_fraction)
    twist = analyze(time_s, tip_twist_rad, window_fraction=window_fraction)
    decayed = bool(twist.decayed and deflection.decayed)
    lco = None
    if valid and twist.is_lco and deflection.is_lco:
        lco = {"tip_deflection_amplitude_m": deflection.amplitude,
               "tip_twist_amplitude_deg": math.degrees(twist.amplitude),
               "frequency_hz": twist.frequency_hz, "periodic": twist.periodic and deflection.periodic,
               "period_multiplicity": twist.period_multiplicity,
               "tip_twist_peak_spread": twist.peak_spread,
               "spectral_width_hz": twist.spectral_width_hz}
    return {"lco": lco, "decayed": decayed, "settled": bool(twist.settled and deflection.settled),
            "growth_ratio": {"tip_deflection": deflection.growth_ratio, "tip_twist": twist.growth_ratio},
            "window_s": list(twist.window_s),
            "rms": {"tip_deflection_m": deflection.rms, "tip_twist_deg": math.degrees(twist.rms),
                    **({} if root_bending_moment_nm is None else {"root_bending_moment_nm": analyze(
                        time_s, root_bending_moment_nm, window_fraction=window_fraction).rms})},
            "amplitude": {"tip_deflection_m": deflection.amplitude, "tip_twist_deg": math.degrees(twist.amplitude)},
            "frequency_hz": twist.frequency_hz}
