"""Linear gust response: frequency response to w_g and RMS in turbulence by the PSD method.

Outputs y = [tip deflection (m), tip twist (rad), root bending moment EI v''(0) (N m)] of the
linearised wing at airspeed U (`AeroelasticModel.linear_system`, input column B_w of the gust
velocity w_g at the leading edge, m/s). Frequency response G(i w) = C (i w - A)^-1 B_w per m/s of w_g,
convention e^{+i w t}; evaluated through one eigendecomposition of A (A = V diag(lambda) V^-1).

RMS by the PSD method: sigma_y^2 = int_0^inf |G(i w)|^2 Phi_w(w) dw with the exact one-sided spectrum
of `wing_sim.disturbances.turbulence`, integrated on a logarithmic grid (trapezoid in ln w) from
omega_min_rad_s (default 1e-4: a very flexible wing responds quasi-statically to the long
wavelengths, so much of the tip variance lies below 0.1 rad/s) to omega_max_rad_s, plus the
quasi-static part below omega_min, |G(0)|^2 Phi_w(0) omega_min (both flat there). A third figure,
independent of any frequency grid, is the stationary covariance of the wing augmented with the
shaping filter (a Lyapunov equation), which holds for the filter's spectrum (exact for Dryden).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_continuous_lyapunov

from wing_sim.disturbances.turbulence import TurbulenceSpec, shaping_filter
from wing_sim.dynamics.aeroelastic import LinearSystem
from wing_sim.structure.beam_modes import bending_shapes

__all__ = ["GUST_OUTPUTS", "gust_output_matrix", "frequency_response", "psd_rms", "lyapunov_rms", "GustRMS",
           "response_peaks", "series_peaks", "with_turbulence_filter", "TURBULENCE_NOISE", "TURBULENCE_VELOCITY"]

GUST_OUTPUTS = ("tip_deflection_m", "tip_twist_rad", "root_bending_moment_nm")


def gust_output_matrix(model) -> np.ndarray:
    """(3, n_states) rows of GUST_OUTPUTS on the state of `model` (a cantilever wing)."""
    basis, n = model.structure.basis, model.n_modes
    P = basis.n_bending
    C = np.zeros((3, model.n_states))
    C[:2] = model.output_matrix()[:2]
    C[2, :P] = model.model.ei_flap_n_m2 * bending_shapes(np.zeros(1), basis.length_m, P, 2)[0]
    assert C.shape[1] >= 2 * n
    return C


def _modal_form(model, airspeed_mps: float):
    ls = model.linear_system(airspeed_mps)
    lam, V = np.linalg.eig(ls.A)
    return lam, gust_output_matrix(model) @ V, np.linalg.solve(V, ls.B[:, model.gust_input])


def frequency_response(model, airspeed_mps: float, omegas_rad_s) -> np.ndarray:
    """(len(omegas), 3) complex G(i w) of GUST_OUTPUTS per m/s of w_g (module docstring)."""
    lam, CV, b = _modal_form(model, airspeed_mps)
    w = np.asarray(omegas_rad_s, dtype=float)
    return (CV[None, :, :] * (b / (1j * w[:, None] - lam[None, :]))[:, None, :]).sum(axis=2)


@dataclass(frozen=True)
class GustRMS:
    """RMS of GUST_OUTPUTS (m, rad, N m) by the PSD method, with the grid used and the share of the
    variance below 0.1 rad/s."""

    rms: dict
    omega_range_rad_s: tuple[float, float]
    points: int
    fraction_below_0p1_rad_s: dict


def psd_rms(model, airspeed_mps: float, spec: TurbulenceSpec, omega_min_rad_s: float = 1e-4,
            omega_max_rad_s: float = 2e3, points: int = 40_000) -> GustRMS:
    """sigma_y (module docstring) for the turbulence `spec` at airspeed U (m/s)."""
    lam, CV, b = _modal_form(model, airspeed_mps)
    if np.max(lam.real) >= 0:
        raise ValueError(f"airspeed_mps: the linear wing is unstable at {airspeed_mps} m/s (flutter or divergence): "
                         "no stationary response to turbulence")
    w = np.geomspace(omega_min_rad_s, omega_max_rad_s, points)
    out = {}
    below = {}
    phi = spec.psd(w, airspeed_mps)
    for start in range(0, points, 4000):  # in slices: (slice, 3, n_states) complex
        sl = slice(start, start + 4000)
        G = (CV[None, :, :] * (b / (1j * w[sl, None] - lam[None, :]))[:, None, :]).sum(axis=2)
        for k, name in enumerate(GUST_OUTPUTS):
            out.setdefault(name, []).append(np.abs(G[:, k]) ** 2 * phi[sl])
    lnw = np.log(w)
    rms = {}
    static = (CV * (b / -lam)[None, :]).sum(axis=1)  # G(0)
    for k, name in enumerate(GUST_OUTPUTS):
        integrand = np.concatenate(out[name]) * w  # d omega = omega d ln omega
        tail = abs(static[k]) ** 2 * float(spec.psd(0.0, airspeed_mps)) * omega_min_rad_s  # 0..omega_min, flat
        cumulative = tail + np.concatenate([[0.0], np.cumsum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(lnw))])
        rms[name] = float(np.sqrt(cumulative[-1]))
        below[name] = float(np.interp(np.log(0.1), lnw, cumulative) / cumulative[-1])
    return GustRMS(rms, (omega_min_rad_s, omega_max_rad_s), points, below)


TURBULENCE_NOISE = "turbulence_noise"            # input label: unit-intensity white noise of the filter
TURBULENCE_VELOCITY = "turbulence_velocity_mps"  # output label: the filter's vertical gust velocity, m/s


def with_turbulence_filter(system: LinearSystem, gust_input: int, spec: TurbulenceSpec) -> LinearSystem:
    """`system` (at its airspeed) augmented with the turbulence shaping filter of `spec`
    (`disturbances.turbulence.shaping_filter`: dx_f/dt = A_f x_f + B_f n, w_turb = C_f x_f, m/s).

    The filter output drives the gust column B_w (input `gust_input`) in addition to that input, which
    stays (an external gust adds to the turbulence). States: the wing's, then turbulence_filter_1..m;
    inputs: the wing's, then `turbulence_noise` (n, unit-intensity white noise: E[n(t) n(t')] =
    delta(t - t')); outputs: the wing's, then `turbulence_velocity_mps`. The stationary covariance
    A P + P A^T + B_n B_n^T = 0 of the result gives the output variances in that turbulence."""
    Af, Bf, Cf = shaping_filter(spec, system.airspeed_mps)
    n, m = system.A.shape[0], Af.shape[0]
    n_in, n_out = system.B.shape[1], system.C.shape[0]
    A = np.block([[system.A, system.B[:, [gust_input]] @ Cf], [np.zeros((m, n)), Af]])
    B = np.block([[system.B, np.zeros((n, 1))], [np.zeros((m, n_in)), Bf]])
    C = np.block([[system.C, np.zeros((n_out, m))], [np.zeros((1, n)), Cf]])
    D = np.block([[system.D, np.zeros((n_out, 1))], [np.zeros((1, n_in + 1))]])
    return LinearSystem(A, B, C, D, (*system.state_labels, *(f"turbulence_filter_{k + 1}" for k in range(m))),
                        (*system.input_labels, TURBULENCE_NOISE), (*system.output_labels, TURBULENCE_VELOCITY),
                        system.airspeed_mps)


def lyapunov_rms(model, airspeed_mps: float, spec: TurbulenceSpec) -> dict:
    """RMS of GUST_OUTPUTS from the stationary covariance of the wing driven by the shaping filter
    (`with_turbulence_filter`; A_aug P + P A_aug^T + B_n B_n^T = 0): the filter's spectrum, no frequency grid."""
    aug = with_turbulence_filter(model.linear_system(airspeed_mps), model.gust_input, spec)
    B = aug.B[:, [-1]]
    P = solve_continuous_lyapunov(aug.A, -B @ B.T)
    C = np.hstack([gust_output_matrix(model), np.zeros((3, aug.A.shape[0] - model.n_states))])
    var = np.diag(C @ P @ C.T)
    return {name: float(np.sqrt(v)) for name, v in zip(GUST_OUTPUTS, var)}


def series_peaks(time_s, values) -> dict:
    """{max, t_max_s, min, t_min_s} of one sampled series (units of the series, s)."""
    t, y = np.asarray(time_s, dtype=float), np.asarray(values, dtype=float)
    return {"max": float(y.max()), "t_max_s": float(t[np.argmax(y)]),
            "min": float(y.min()), "t_min_s": float(t[np.argmin(y)])}


def response_peaks(history) -> dict:
    """{output: {max, t_max_s, min, t_min_s}} of GUST_OUTPUTS over a whole TimeHistory (SI units)."""
    out = {}
    for name in GUST_OUTPUTS:
        y = getattr(history, name)
        out[name] = None if y is None or y.size == 0 else series_peaks(history.time_s, y)
    return out
