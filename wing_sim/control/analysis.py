"""Linear closed-loop analysis of a discrete controller on the sampled plant, across airspeed.

At each airspeed U (m/s): the plant of `design.design_plant` (one-tick input delay, actuator) and
the controller in effect at U (`ctrl.at(U)`: the gain schedule g(U) folded into C and D, or the
interpolated designs of a scheduled controller; a frozen-airspeed analysis), loop closed by hand:

    [s; x_c][k+1] = [[A + B D Cy, B C], [Bc Cy, Ac]] [s; x_c][k]

Stability = spectral radius < 1 (growth rate ln(rho) / dt, 1/s). The same poles from
python-control's `feedback` are kept as a cross-check (`python_control_poles`). Margins at the flap
loop (broken at the command, L = -K(U) P): the gain margin and phase margin found on the closed-loop
eigenvalues themselves (the loop gain multiplied by k, or by exp(+-j theta), until a pole leaves
the unit circle: exact for this SISO loop, however many lightly damped modes the Bode plot has),
and python-control's disk margins (`disk_margins`, balanced skew, a lower bound of both). Control
effort: the linear closed-loop response to a first-bending kick (tip velocity, m/s), peak flap
deflection (rad) and rate (rad/s) over a window, against the actuator limits.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wing_sim.control.design import design_plant

__all__ = ["SpeedPoint", "closed_loop_matrix", "python_control_poles", "loop_margins", "kick_effort",
           "analyze_speed", "first_crossing", "MARGINAL_RADIUS"]


@dataclass(frozen=True)
class SpeedPoint:
    """Linear analysis at one airspeed (SI units; margins in dB and degrees, inf where none)."""

    airspeed_mps: float
    open_loop_growth_1_s: float
    closed_loop_growth_1_s: float
    gain_margin_db: float
    gain_margin_upper_db: float
    gain_margin_lower_db: float
    phase_margin_deg: float
    disk_gain_margin_db: float
    disk_phase_margin_deg: float
    peak_flap_rad: float
    peak_flap_rate_rad_s: float
    closed_loop_eigenvalues: np.ndarray


def closed_loop_matrix(plant, ctrl, gain: complex = 1.0) -> np.ndarray:
    """Closed-loop state matrix (module docstring) with the controller in effect at the plant's
    airspeed (`ctrl.at(U)`: its gain schedule or interpolated designs); gain multiplies its output."""
    ctrl = ctrl.at(plant.airspeed_mps)
    g = gain
    A, B, Cy = plant.A, plant.B, plant.Cy
    return np.block([[A + g * B @ ctrl.D @ Cy, g * B @ ctrl.C], [ctrl.B @ Cy, ctrl.A]])


def python_control_poles(plant, ctrl) -> np.ndarray:
    """Closed-loop poles from python-control (`feedback` of plant and scheduled controller, positive
    feedback since u = K y): an independent path to `closed_loop_matrix`."""
    import control

    k = ctrl.at(plant.airspeed_mps)
    K = control.ss(k.A, k.B, k.C, k.D, k.dt_s)
    return control.poles(control.feedback(plant.control_system(), K, sign=1))


MARGINAL_RADIUS = 1.0 + 1e-9
"""Spectral radius still counted as stable: the undamped structure at U = 0 sits on the unit circle
(growth < 1e-6 1/s at 1 kHz), with or without a controller whose loop gain is scheduled to zero."""


def _radius(plant, ctrl, gain) -> float:
    return float(np.abs(np.linalg.eigvals(closed_loop_matrix(plant, ctrl, gain))).max())


def _boundary(stable, lo: float, hi: float, iterations: int = 30) -> float:
    """Bisection on [lo, hi] (stable(lo) True, stable(hi) False) for the stability boundary."""
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def loop_margins(plant, ctrl) -> tuple[float, float, float]:
    """(upper gain margin dB, lower gain margin dB, phase margin deg) from the closed-loop poles;
    inf where no multiplier up to 40 dB (or phase up to 180 deg) destabilises; 0 if unstable as is."""
    ok = lambda gain: _radius(plant, ctrl, gain) < MARGINAL_RADIUS
    if not ok(1.0):
        return 0.0, 0.0, 0.0
    margins = []
    for direction in (1.0, -1.0):
        ok_exponent = lambda e, d=direction: ok(10.0 ** (d * e))      # loop gain 10^(+-e)
        exponents = np.linspace(0.1, 2.0, 20)                           # up to +-40 dB
        bad = next((i for i, e in enumerate(exponents) if not ok_exponent(e)), None)
        if bad is None:
            margins.append(math.inf)
            continue
        lo = 0.0 if bad == 0 else exponents[bad - 1]
        margins.append(20.0 * _boundary(ok_exponent, lo, exponents[bad], 12))
    stable_phase = lambda deg: ok(np.exp(1j * math.radians(deg))) and ok(np.exp(-1j * math.radians(deg)))
    degrees = np.arange(5.0, 181.0, 5.0)
    bad = next((d for d in degrees if not stable_phase(d)), None)
    phase = math.inf if bad is None else _boundary(stable_phase, bad - 5.0, bad, 10)
    return margins[0], margins[1], phase


def disk_margins(plant, ctrl) -> tuple[float, float]:
    """python-control's balanced disk margins of L = -g K P: (gain margin dB, phase margin deg)
    (python-control returns the gain margin in dB already)."""
    import control

    k = ctrl.at(plant.airspeed_mps)
    K = control.ss(k.A, k.B, k.C, k.D, k.dt_s)
    loop = -K * plant.control_system()
    _, dgm, dpm = control.disk_margins(loop, _frequency_grid(plant, ctrl), skew=0.0)
    return float(dgm) if np.isfinite(dgm) else math.inf, float(dpm)


def _frequency_grid(plant, ctrl) -> np.ndarray:
    """rad/s up to Nyquist: a log grid plus dense points across every lightly damped plant and
    closed-loop resonance (|S| peaks there are sharper than any log grid)."""
    nyquist = math.pi / ctrl.dt_s
    z = np.concatenate([np.linalg.eigvals(plant.A), np.linalg.eigvals(closed_loop_matrix(plant, ctrl))])
    s = np.log(z[np.abs(z) > 1e-12].astype(complex)) / ctrl.dt_s
    s = s[(s.imag > 0) & (s.imag < nyquist)]
    local = [w + max(abs(r), 1e-3) * np.linspace(-8.0, 8.0, 33) for r, w in zip(s.real, s.imag)]
    omega = np.concatenate([np.logspace(-2, math.log10(0.999 * nyquist), 1500)] + local)
    return np.unique(omega[(omega > 0) & (omega < nyquist)])


def kick_effort(plant, ctrl, tip_phi1: float, tip_velocity_mps: float = 0.5, duration_s: float = 10.0):
    """(peak |flap| rad, peak |flap rate| rad/s) of the linear closed loop after a kick from rest."""
    Acl = closed_loop_matrix(plant, ctrl)
    z = np.zeros(Acl.shape[0])
    z[: plant.A.shape[0]] = plant.kick_state(tip_phi1, tip_velocity_mps)
    F, na = plant.n_flaps, plant.n_aeroelastic
    peak_beta = peak_rate = 0.0
    for _ in range(int(round(duration_s / plant.dt_s))):
        z = Acl @ z
        peak_beta = max(peak_beta, float(np.abs(z[na:na + F]).max()))
        peak_rate = max(peak_rate, float(np.abs(z[na + F:na + 2 * F]).max()))
    return peak_beta, peak_rate


def analyze_speed(model, ctrl, airspeed_mps: float, effort: bool = True) -> SpeedPoint:
    """Closed-loop poles, margins and kick effort at one airspeed."""
    plant = design_plant(model, airspeed_mps, ctrl.dt_s)
    dt = ctrl.dt_s
    growth = lambda ev: float(np.log(np.abs(ev).max()) / dt)
    ev = np.linalg.eigvals(closed_loop_matrix(plant, ctrl))
    upper, lower, phase = loop_margins(plant, ctrl)
    dgm, dpm = disk_margins(plant, ctrl)
    beta = rate = math.nan
    if effort:
        beta, rate = kick_effort(plant, ctrl, float(model.structure.basis.tip_phi[0]))
    return SpeedPoint(float(airspeed_mps), growth(np.linalg.eigvals(plant.A)), growth(ev), min(upper, lower),
                      upper, lower, phase, dgm, dpm, beta, rate, ev)


def first_crossing(speeds, values, threshold: float, above: bool = True) -> float | None:
    """Lowest speed (linear interpolation) where values cross threshold upward (above=True) or
    downward; None if they never do."""
    speeds, values = np.asarray(speeds, float), np.asarray(values, float)
    bad = values > threshold if above else values < threshold
    for i in range(1, len(speeds)):
        if bad[i] and not bad[i - 1]:
            v0, v1 = values[i - 1], values[i]
            if not (np.isfinite(v0) and np.isfinite(v1)) or v1 == v0:
                return float(speeds[i])
            return float(speeds[i - 1] + (threshold - v0) / (v1 - v0) * (speeds[i] - speeds[i - 1]))
    return None
