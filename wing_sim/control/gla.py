"""Gust-load alleviation on the linear model: RMS in turbulence with and without a controller.

The plant is `design.design_plant` at airspeed U (m/s) and the controller's step: the sampled wing
with servo, one-tick delay and, for the covariance path, the turbulence shaping filter. Outputs
(`GLA_OUTPUTS`): root bending moment EI v''(0) (N m), tip deflection (m), tip twist (rad), flap
deflection beta (rad) and rate beta_t (rad/s) of the first flap. Three paths to their RMS:

- `covariance_rms`: the stationary covariance of the closed loop with the filter inside, driven by
  the filter's exact per-tick noise covariance (discrete Lyapunov equation, no frequency grid);
- `psd_rms`: sum over a log grid (omega_min_rad_s, default 1e-4, up to Nyquist) of
  |T(e^{i w dt})|^2 Phi_w(w) with T the closed-loop response to w_g (ZOH gust column) and Phi_w the
  exact one-sided spectrum, plus the quasi-static part below omega_min (|T(1)|^2 Phi_w(0) omega_min);
- `time_domain`: the same closed loop without filter, driven tick by tick by the library's seeded
  turbulence generator (`disturbances.turbulence.TurbulenceGenerator`), RMS over a record after a
  discarded start, with a 1-sigma statistical error from batch mean squares.

ctrl None gives the open loop (no controller, flap at rest). The controller's gain schedule applies.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.linalg import solve_discrete_lyapunov

from wing_sim.control.analysis import closed_loop_matrix
from wing_sim.control.design import design_plant
from wing_sim.disturbances.turbulence import TurbulenceGenerator

__all__ = ["GLA_OUTPUTS", "output_rows", "covariance_rms", "psd_rms", "time_domain", "batch_rms"]

GLA_OUTPUTS = ("root_bending_moment_nm", "tip_deflection_m", "tip_twist_rad", "flap_rad", "flap_rate_rad_s")


def output_rows(plant, n_controller: int = 0) -> np.ndarray:
    """(5, N + n_controller) rows of GLA_OUTPUTS on the closed-loop state [s, x_c]."""
    N, na = plant.A.shape[0], plant.n_aeroelastic
    C = np.zeros((len(GLA_OUTPUTS), N + n_controller))
    C[0, :N], C[1, :N], C[2, :N] = plant.Cz[2], plant.Cz[0], plant.Cz[1]
    C[3, na] = 1.0
    C[4, na + plant.n_flaps] = 1.0
    return C


def _loop(plant, ctrl):
    """(A_cl, n_controller): the closed-loop matrix (open loop: the plant alone)."""
    if ctrl is None:
        return plant.A, 0
    return closed_loop_matrix(plant, ctrl), ctrl.n_states


def covariance_rms(model, ctrl, spec, airspeed_mps: float, dt_s: float) -> dict:
    """{output: RMS} from the discrete Lyapunov equation of the loop with the shaping filter."""
    plant = design_plant(model, airspeed_mps, dt_s, spec)
    A, nc = _loop(plant, ctrl)
    Q = np.zeros_like(A)
    N = plant.A.shape[0]
    Q[:N, :N] = plant.Q_turbulence
    P = solve_discrete_lyapunov(A, Q)
    C = output_rows(plant, nc)
    return {name: float(math.sqrt(max(v, 0.0))) for name, v in zip(GLA_OUTPUTS, np.diag(C @ P @ C.T))}


def psd_rms(model, ctrl, spec, airspeed_mps: float, dt_s: float, omega_min_rad_s: float = 1e-4,
            points: int = 20_000) -> dict:
    """{output: RMS, "fraction_below_0p1_rad_s": {...}} by the PSD method (module docstring)."""
    plant = design_plant(model, airspeed_mps, dt_s)
    A, nc = _loop(plant, ctrl)
    b = np.zeros(A.shape[0])
    b[:plant.A.shape[0]] = plant.Bw[:, 0]
    C = output_rows(plant, nc)
    lam, V = np.linalg.eig(A)
    CV, Vb = C @ V, np.linalg.solve(V, b)
    w = np.geomspace(omega_min_rad_s, 0.999 * math.pi / dt_s, points)
    z = np.exp(1j * w * dt_s)
    T = (CV[None, :, :] * (Vb / (z[:, None] - lam[None, :]))[:, None, :]).sum(axis=2)   # x[k+1] = A x + b w
    T0 = (CV * (Vb / (1.0 - lam))[None, :]).sum(axis=1)
    phi = spec.psd(w, airspeed_mps)
    lnw = np.log(w)
    out, below = {}, {}
    for k, name in enumerate(GLA_OUTPUTS):
        f = np.abs(T[:, k]) ** 2 * phi * w
        cumulative = abs(T0[k]) ** 2 * float(spec.psd(0.0, airspeed_mps)) * omega_min_rad_s + np.concatenate(
            [[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(lnw))])
        out[name] = float(math.sqrt(cumulative[-1]))
        below[name] = float(np.interp(math.log(0.1), lnw, cumulative) / cumulative[-1]) if cumulative[-1] > 0 else 0.0
    out["fraction_below_0p1_rad_s"] = below
    return out


@njit(cache=True)
def _run_modal(lam, b, CV, w, z, every, out):
    """Modal recursion z[k+1] = lam z[k] + b w[k]; out[k // every] = Re(CV z[k+1]) at every `every`-th tick."""
    for k in range(w.size):
        for i in range(z.size):
            z[i] = lam[i] * z[i] + b[i] * w[k]
        if (k + 1) % every == 0:
            row = (k + 1) // every - 1
            for r in range(CV.shape[0]):
                s = 0.0
                for i in range(z.size):
                    s += (CV[r, i] * z[i]).real
                out[row, r] = s


def batch_rms(y: np.ndarray, batches: int = 20) -> tuple[float, float]:
    """RMS of y and its 1-sigma statistical error from `batches` batch mean squares."""
    ms = np.array([np.mean(part**2) for part in np.array_split(np.asarray(y, float), batches)])
    mean = ms.mean()
    if mean == 0:
        return 0.0, 0.0
    return float(math.sqrt(mean)), float(0.5 * ms.std(ddof=1) / math.sqrt(batches) / math.sqrt(mean))


def time_domain(model, ctrl, spec, airspeed_mps: float, dt_s: float, duration_s: float,
                discard_s: float = 500.0, block_s: float = 1000.0, every: int = 10) -> dict:
    """{output: {rms, stat_error_1sigma}} of the linear loop driven by the seeded generator over
    duration_s (s), the first discard_s dropped; outputs kept every `every` ticks. The loop runs in
    its modal coordinates (one complex multiply-add per mode and tick; the loop matrix is
    diagonalisable: the filter's double pole is not in it), w_g held over each tick (ZOH)."""
    plant = design_plant(model, airspeed_mps, dt_s)
    A, nc = _loop(plant, ctrl)
    b = np.zeros(A.shape[0])
    b[:plant.A.shape[0]] = plant.Bw[:, 0]
    lam, V = np.linalg.eig(A)
    CV, Vb = np.ascontiguousarray(output_rows(plant, nc) @ V), np.linalg.solve(V, b).astype(complex)
    generator = TurbulenceGenerator(spec, airspeed_mps, dt_s)
    z = np.zeros(A.shape[0], dtype=complex)
    w_first = generator.value
    kept, gust = [], []
    n_block = every * int(round(block_s / dt_s / every))
    n_total = int(round(duration_s / dt_s))
    done = 0
    while done < n_total:
        n = min(n_block, n_total - done)
        w = np.concatenate([[w_first], generator.block(n)])
        w_first, w = w[-1], w[:-1]          # w_g at the tick's start, held over the tick (ZOH)
        out = np.empty((n // every, CV.shape[0]))
        _run_modal(lam.astype(complex), Vb, CV, w, z, every, out)
        t = (done + every * (1 + np.arange(n // every))) * dt_s
        kept.append(out[t >= discard_s])
        gust.append(w[every - 1::every][t >= discard_s])
        done += n
    y, g = np.vstack(kept), np.concatenate(gust)
    result = {name: dict(zip(("rms", "stat_error_1sigma"), batch_rms(y[:, k]))) for k, name in enumerate(GLA_OUTPUTS)}
    result["gust_mps"] = dict(zip(("rms", "stat_error_1sigma"), batch_rms(g)))
    result["record_s"] = float(duration_s - discard_s)
    return result
