"""State-space Wagner strip aerodynamics projected on the modes (seed §2.2.1, Eqs. 4-14).

Jones' approximation Phi(tau) = 1 - a1 e^(-b1 tau) - a2 e^(-b2 tau), tau = U t / b, turns Duhamel's
integral into lag states: L_c = 2 pi rho U b [ Phi(0) w + sum_i a_i b_i (U/b) lambda_i ],
lambda_i_t + (b_i U / b) lambda_i = w(s, t), M_c = b (1/2 + a) L_c (seed Eqs. 4-5 print the lag term as
-2 pi b^2 rho U [gamma lambda]: factor and sign misprinted there).

lambda_i(s, t) is a field along the span. The downwash w(s, t) lies in the span of a few station
shapes (bending shapes through -v_t, torsion shapes through U phi + b(1/2 - a) phi_t, flap
indicators through the flap terms), so lambda_i = S(s) r_i with r_i_t = -(b_i U / b) r_i + c(t) is
exact: no spanwise aerodynamic elements are needed. S is an orthonormal (quadrature-weighted) basis
of that span, found by SVD: P + Q + F shapes for a wing (2P + 2Q + 2F states, seed Eq. 14 plus the
flaps), a single shape for a typical section (the classic 2 lag states).
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import block_diag

from wing_sim.aero.base import AeroModel
from wing_sim.aero.strip import strip_geometry, strip_systems
from wing_sim.aero.theodorsen import WAGNER_JONES
from wing_sim.structure.galerkin import Structure
from wing_sim.wing import Flap

__all__ = ["wagner_model"]


def _downwash_shapes(geometry) -> tuple[np.ndarray, callable]:
    """Weighted-orthonormal station shapes S (G, r) spanning every downwash map, and the projector."""
    maps = [m for group in (geometry.downwash_eta, geometry.downwash_eta_d, geometry.downwash_u) for m in group]
    root_w = np.sqrt(geometry.basis.weight_m)[:, None]
    u, sv, _ = np.linalg.svd(root_w * np.hstack(maps), full_matrices=False)
    rank = int(np.sum(sv > 1e-10 * sv[0]))
    ur = u[:, :rank]
    return ur / root_w, lambda x: ur.T @ (root_w * x)


def wagner_model(structure: Structure, flaps: tuple[Flap, ...], rho_kg_m3: float,
                 coefficients=WAGNER_JONES) -> AeroModel:
    """Wagner aerodynamics for a wing or typical section; `coefficients` = ((a1, b1), (a2, b2), ...)."""
    basis = structure.basis
    geometry = strip_geometry(basis, flaps, rho_kg_m3)
    shapes, project = _downwash_shapes(geometry)
    b, r = basis.semi_chord_m, shapes.shape[1]
    n_lags = len(coefficients)
    phi0 = 1.0 - sum(alpha for alpha, _ in coefficients)
    stack = lambda maps: [np.vstack([project(m)] * n_lags) for m in maps]

    B0, B1, Bu = stack(geometry.downwash_eta), stack(geometry.downwash_eta_d), stack(geometry.downwash_u)
    lag_loads = geometry.lift_projection @ shapes  # (n, r)
    E2 = np.hstack([geometry.circulation_gain * alpha * beta / b * lag_loads for alpha, beta in coefficients])
    A1 = block_diag(*[-(beta / b) * np.eye(r) for _, beta in coefficients])

    states = [dict(B0=B0[p], B1=B1[p], Bu=Bu[p]) for p in range(3)]
    states[1]["A"], states[2]["E"] = A1, E2
    coeffs = strip_systems(geometry, flaps, phi0, n_lags * r, states)
    labels = tuple(f"wagner_lag{i + 1}_shape{j + 1}" for i in range(n_lags) for j in range(r))
    return AeroModel("wagner", coeffs, labels)
