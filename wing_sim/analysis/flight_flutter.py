"""Flutter speed from a recorded airspeed ramp, as in a flight flutter test (no ROS).

The wing is kicked at intervals while the airspeed rises slowly. Between two kicks the response is a
free decay (growth above the flutter speed) of the aeroelastic modes at the window's airspeed; the
matrix pencil (wing_sim.analysis.modal_id) identifies their frequencies and damping ratios. The
critical mode is followed from window to window by frequency continuity, its damping ratio is
fitted against airspeed, and the fit's zero is the flutter speed estimate, with a standard error
from the fit's covariance (delta method).

Steps, per window [kick + skip_s, next kick - margin_s]:
- the channels (tip twist, rad, and tip deflection, m, each scaled by its RMS) lose their slow part
  with a zero-phase Butterworth high-pass at `highpass_hz` (the static deformation follows the
  airspeed; the first bending mode is far below the flutter mode) and are decimated to `rate_hz`;
- the matrix pencil gives the modes; those between `min_frequency_rad_s` and 0.3 rate_hz carrying at least
  `min_relative_amplitude` of the window's largest amplitude are the candidates;
- tracking: the first window's critical mode is the candidate nearest `frequency_hint_rad_s` (or,
  without a hint, the least damped candidate); every later window takes the candidate nearest in
  frequency to the previous pick within `max_frequency_jump` (relative), else none.
Fit: a polynomial (degree 1 or 2) of damping ratio vs airspeed through the tracked windows whose
damping ratio is below `fit_below_damping` (the approach to flutter) and whose airspeed is below the
first window that grew by more than `max_growth_damping` (past that the nonlinear limit cycle, not the
linear mode, sets the response).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wing_sim.analysis.modal_id import matrix_pencil

__all__ = ["WindowEstimate", "FlutterEstimate", "kick_windows", "identify_windows", "track_mode",
           "fit_flutter_speed", "flight_flutter"]


@dataclass(frozen=True)
class WindowEstimate:
    """One window between kicks: time span (s), mean airspeed (m/s), the candidate modes found, and
    the tracked critical mode's frequency (rad/s) and damping ratio (NaN when not found)."""

    start_s: float
    end_s: float
    airspeed_mps: float
    candidates: tuple
    frequency_rad_s: float = float("nan")
    damping_ratio: float = float("nan")

    def to_dict(self) -> dict:
        return {"start_s": self.start_s, "end_s": self.end_s, "airspeed_mps": self.airspeed_mps,
                "frequency_rad_s": self.frequency_rad_s, "damping_ratio": self.damping_ratio,
                "candidates": [{"frequency_rad_s": m.frequency_rad_s, "damping_ratio": m.damping_ratio,
                                "amplitude": m.amplitude} for m in self.candidates]}


@dataclass(frozen=True)
class FlutterEstimate:
    """The flutter speed estimate (m/s) and its standard error (m/s), the frequency of the critical
    mode at flutter (rad/s, from a linear fit of the tracked frequencies), the fit (polynomial
    coefficients of damping ratio vs airspeed, highest power first) and the windows used."""

    flutter_speed_mps: float
    flutter_speed_std_mps: float
    flutter_frequency_rad_s: float
    fit_coefficients: tuple
    fit_airspeeds_mps: tuple
    windows: tuple = field(default_factory=tuple)

    def to_dict(self) -> dict:
        return {"flutter_speed_mps": self.flutter_speed_mps, "flutter_speed_std_mps": self.flutter_speed_std_mps,
                "flutter_frequency_rad_s": self.flutter_frequency_rad_s,
                "fit_coefficients": list(self.fit_coefficients), "fit_airspeeds_mps": list(self.fit_airspeeds_mps),
                "windows": [w.to_dict() for w in self.windows]}


def kick_windows(kick_times_s, end_s: float, skip_s: float = 0.1, margin_s: float = 0.02,
                 min_length_s: float = 0.5) -> list[tuple[float, float]]:
    """[(start, end)] s between consecutive kicks (the last one up to end_s), at least min_length_s."""
    kicks = sorted(float(k) for k in kick_times_s)
    out = []
    for k, nxt in zip(kicks, kicks[1:] + [float(end_s)]):
        a, b = k + skip_s, nxt - margin_s
        if b - a >= min_length_s:
            out.append((a, b))
    return out


def _prepare(time_s, channels, rate_hz: float, highpass_hz: float):
    from scipy.signal import butter, sosfiltfilt

    t = np.asarray(time_s, dtype=float)
    dt = float(np.median(np.diff(t)))
    y = np.column_stack([np.asarray(c, dtype=float) for c in channels])
    y = y / np.maximum(np.sqrt(np.mean((y - y.mean(axis=0)) ** 2, axis=0)), 1e-300)
    sos = butter(4, highpass_hz, btype="highpass", fs=1.0 / dt, output="sos")
    y = sosfiltfilt(sos, y, axis=0)
    step = max(1, int(round(1.0 / (rate_hz * dt))))
    if step > 1:   # a zero-phase low-pass at 0.4 of the new rate, then every step-th sample
        lp = butter(8, 0.4 * rate_hz, fs=1.0 / dt, output="sos")
        y = sosfiltfilt(lp, y, axis=0)
    return t[::step], y[::step], dt * step


def identify_windows(time_s, channels, airspeed_mps, windows, *, rate_hz: float = 100.0,
                     highpass_hz: float = 1.0, max_order: int = 12, min_frequency_rad_s: float = 2.0 * np.pi * 1.5,
                     min_relative_amplitude: float = 0.05) -> list[WindowEstimate]:
    """Candidate modes of every window (see the module docstring). time_s: stamps (s), regular;
    channels: sequence of arrays like time_s; airspeed_mps: array like time_s."""
    t, y, dt = _prepare(time_s, channels, rate_hz, highpass_hz)
    top_frequency_rad_s = 2.0 * np.pi * 0.3 * rate_hz     # below the decimation low-pass (0.4 rate_hz)
    u_full = np.asarray(airspeed_mps, dtype=float)
    t_full = np.asarray(time_s, dtype=float)
    out = []
    for a, b in windows:
        sel = (t >= a) & (t <= b)
        if np.count_nonzero(sel) < 16:
            continue
        modes = [m for m in matrix_pencil(y[sel], dt, max_order=max_order)
                 if min_frequency_rad_s <= m.frequency_rad_s <= top_frequency_rad_s]
        top = max((m.amplitude for m in modes), default=0.0)
        cands = tuple(m for m in modes if m.amplitude >= min_relative_amplitude * top)
        u = float(np.mean(u_full[(t_full >= a) & (t_full <= b)]))
        out.append(WindowEstimate(float(a), float(b), u, cands))
    return out


def track_mode(windows, frequency_hint_rad_s: float | None = None, max_frequency_jump: float = 0.15) -> list[WindowEstimate]:
    """The windows with the critical mode's frequency and damping filled in (see the module docstring).

    Among the candidates within max_frequency_jump of the previous pick, the one whose damping ratio
    is nearest the straight-line extrapolation of the last two picks (by airspeed) is taken: near
    flutter a second, well-damped mode can come within a few per cent in frequency."""
    out, picks = [], []
    previous = frequency_hint_rad_s
    for w in windows:
        pick = None
        if w.candidates and previous is None:
            pick = min(w.candidates, key=lambda m: m.damping_ratio)
        elif w.candidates:
            near = [m for m in w.candidates if abs(m.frequency_rad_s - previous) <= max_frequency_jump * previous]
            if near and len(picks) >= 2 and picks[-1][0] != picks[-2][0]:
                (u0, z0), (u1, z1) = picks[-2], picks[-1]
                expected = z1 + (z1 - z0) / (u1 - u0) * (w.airspeed_mps - u1)
                pick = min(near, key=lambda m: abs(m.damping_ratio - expected))
            elif near:
                pick = min(near, key=lambda m: abs(m.frequency_rad_s - previous))
        if pick is None:
            out.append(w)
            continue
        previous = pick.frequency_rad_s
        picks.append((w.airspeed_mps, pick.damping_ratio))
        out.append(WindowEstimate(w.start_s, w.end_s, w.airspeed_mps, w.candidates, pick.frequency_rad_s,
                                  pick.damping_ratio))
    return out


def fit_flutter_speed(airspeed_mps, damping_ratio, degree: int = 1) -> tuple[float, float, np.ndarray]:
    """Zero of the least-squares polynomial damping_ratio(airspeed) (the crossing nearest the
    highest airspeed, where the damping falls through zero) and its standard error from the
    coefficient covariance (delta method): (speed m/s, std m/s, coefficients, highest power first).
    NaN when the fit has no crossing in reach."""
    u = np.asarray(airspeed_mps, dtype=float)
    z = np.asarray(damping_ratio, dtype=float)
    if u.size < degree + 2:
        raise ValueError(f"flutter fit: need at least {degree + 2} windows with the critical mode, got {u.size}")
    coef, cov = np.polyfit(u, z, degree, cov=True)
    roots = np.roots(coef)
    roots = roots[np.isreal(roots)].real
    falling = [r for r in roots if np.polyval(np.polyder(coef), r) < 0]
    if not falling:
        return float("nan"), float("nan"), coef
    lo, hi = u.min(), u.max()
    speed = float(min(falling, key=lambda r: abs(r - hi) if r >= lo else np.inf))
    grad_c = -(speed ** np.arange(degree, -1, -1)) / np.polyval(np.polyder(coef), speed)
    std = float(np.sqrt(max(grad_c @ cov @ grad_c, 0.0)))
    return speed, std, coef


def flight_flutter(time_s, channels, airspeed_mps, kick_times_s, *, frequency_hint_rad_s: float | None = None,
                   degree: int = 1, fit_below_damping: float = 0.03, max_growth_damping: float = -0.01,
                   **identify_options) -> FlutterEstimate:
    """The whole analysis (module docstring) on a record: stamps (s), channels, airspeed (m/s) per
    sample, kick instants (s)."""
    t = np.asarray(time_s, dtype=float)
    windows = identify_windows(t, channels, airspeed_mps, kick_windows(kick_times_s, float(t[-1])),
                               **identify_options)
    tracked = track_mode(windows, frequency_hint_rad_s)
    found = [w for w in tracked if np.isfinite(w.damping_ratio)]
    if not found:
        raise ValueError("flutter: the critical mode was found in no window between kicks")
    stop = next((w.airspeed_mps for w in found if w.damping_ratio < max_growth_damping), np.inf)
    used = [w for w in found if w.airspeed_mps <= stop and w.damping_ratio < fit_below_damping]
    if len(used) < degree + 2:
        raise ValueError(f"flutter: {len(used)} windows approach flutter (damping ratio < {fit_below_damping}); "
                         f"the fit needs {degree + 2}")
    u = np.array([w.airspeed_mps for w in used])
    speed, std, coef = fit_flutter_speed(u, [w.damping_ratio for w in used], degree)
    freq_coef = np.polyfit(u, [w.frequency_rad_s for w in used], 1)
    freq = float(np.polyval(freq_coef, speed)) if np.isfinite(speed) else float("nan")
    return FlutterEstimate(speed, std, freq, tuple(float(c) for c in coef), tuple(float(x) for x in u), tuple(tracked))
