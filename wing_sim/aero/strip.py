"""Strip-theory pieces shared by every aerodynamic model (seed Eqs. 4-5, 8, 15-16; docs/model.md).

At each span station (v up, phi nose up, a = EA aft of mid-chord, flap hinge c, deflection beta
trailing-edge down, all in semichords b):

  3/4-chord downwash   w = -v_t + U phi + b (1/2 - a) phi_t + (T10/pi) U beta + (b T11 / 2 pi) beta_t
  non-circulatory      L_nc = rho pi b^2 (-v_tt + U phi_t - b a phi_tt) - rho b^2 (U T4 beta_t + b T1 beta_tt)
                       M_nc = rho pi b^3 (-a v_tt + (a - 1/2) U phi_t - b (a^2 + 1/8) phi_tt)
                              - rho b^2 [ (T4 + T10) U^2 beta + (T1 - T8 - (c - a) T4 + T11/2) U b beta_t
                                          - (T7 + (c - a) T1) b^2 beta_tt ]
  circulatory          L_c = 2 pi rho U b w_eff,  M_c = b (1/2 + a) L_c   (about the EA)

Each aerodynamic model decides w_eff (Wagner: w(0+) Phi(0) plus lag states; Peters: w - lambda_0).
Loads are projected on the modes: Q = int [Phi^T L + Theta^T M] ds.
Everything here is returned as U-polynomial coefficients (index = power of U), in generalized
coordinates eta of a `ModalBasis`, flap inputs u = [beta, beta_t, beta_tt] (3F).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from wing_sim.aero.base import AeroSystem, zero_system
from wing_sim.aero.theodorsen import flap_t_functions
from wing_sim.structure.modal_basis import ModalBasis
from wing_sim.wing import Flap

__all__ = ["StripGeometry", "strip_geometry", "noncirculatory_loads", "quasi_steady_loads", "strip_systems"]


@dataclass(frozen=True)
class StripGeometry:
    """Station-wise maps of the strip theory (G stations, n modes, F flaps), SI units.

    downwash_eta[p], downwash_eta_d[p], downwash_u[p]: (G, n), (G, n), (G, 3F) coefficients of U^p in
    the 3/4-chord downwash w (m/s). lift_projection (n, G): generalized force of a circulatory lift
    per unit span at each station (weights included), i.e. Q_c = lift_projection @ L_c.
    """

    basis: ModalBasis
    rho: float
    downwash_eta: tuple[np.ndarray, np.ndarray, np.ndarray]
    downwash_eta_d: tuple[np.ndarray, np.ndarray, np.ndarray]
    downwash_u: tuple[np.ndarray, np.ndarray, np.ndarray]
    lift_projection: np.ndarray

    @property
    def circulation_gain(self) -> float:
        """2 pi rho b: L_c = circulation_gain * U * w_eff (kg/m^2)."""
        return 2.0 * np.pi * self.rho * self.basis.semi_chord_m


def _flap_functions(flaps: tuple[Flap, ...]) -> list[dict[str, float]]:
    return [dict(flap_t_functions(f.hinge_semichords), c=f.hinge_semichords) for f in flaps]


def strip_geometry(basis: ModalBasis, flaps: tuple[Flap, ...], rho_kg_m3: float) -> StripGeometry:
    """Downwash maps and the circulatory-lift projection for a basis and its flaps."""
    b, a = basis.semi_chord_m, basis.elastic_axis_a
    hv, hp, chi = basis.heave, basis.pitch, basis.chi
    G, n, F = hv.shape[0], hv.shape[1], chi.shape[1]
    t = _flap_functions(flaps)
    zero_n, zero_u = np.zeros((G, n)), np.zeros((G, 3 * F))
    w_u1, w_u0 = zero_u.copy(), zero_u.copy()
    for f, tf in enumerate(t):
        w_u1[:, f] = chi[:, f] * tf["T10"] / np.pi
        w_u0[:, F + f] = chi[:, f] * b * tf["T11"] / (2.0 * np.pi)
    projection = (hv + b * (0.5 + a) * hp).T * basis.weight_m[None, :]
    return StripGeometry(
        basis=basis, rho=rho_kg_m3,
        downwash_eta=(zero_n, hp, zero_n),
        downwash_eta_d=(-hv + b * (0.5 - a) * hp, zero_n, zero_n),
        downwash_u=(w_u0, w_u1, zero_u),
        lift_projection=projection,
    )


def noncirculatory_loads(geometry: StripGeometry, flaps: tuple[Flap, ...]):
    """Apparent-mass loads as U-polynomial coefficients: lists [Mq, Cq, Kq, Fu], each of 3 (U^0..U^2).

    Returns (Mq, Cq, Kq, Fu) where e.g. Cq[1] multiplies U (n x n) and Fu[p] is (n, 3F).
    """
    basis, rho = geometry.basis, geometry.rho
    b, a = basis.semi_chord_m, basis.elastic_axis_a
    hv, hp, chi, wgt = basis.heave, basis.pitch, basis.chi, basis.weight_m
    n, F = hv.shape[1], chi.shape[1]

    def project(lift, moment):  # station arrays (G, k) -> generalized (n, k)
        return hv.T @ (wgt[:, None] * lift) + hp.T @ (wgt[:, None] * moment)

    k = rho * np.pi * b * b
    zeros = lambda *shape: [np.zeros(shape) for _ in range(3)]
    Mq, Cq, Kq, Fu = zeros(n, n), zeros(n, n), zeros(n, n), zeros(n, 3 * F)
    Mq[0] = project(k * (-hv - b * a * hp), k * b * (-a * hv - b * (a * a + 0.125) * hp))
    Cq[1] = project(k * hp, k * b * (a - 0.5) * hp)
    for f, tf in enumerate(_flap_functions(flaps)):
        cma = tf["c"] - a
        col = chi[:, f:f + 1]
        kf = rho * b * b
        # beta (U^2), beta_t (U^1 and U^0), beta_tt (U^0)
        Fu[2][:, f] = project(0.0 * col, -kf * (tf["T4"] + tf["T10"]) * col)[:, 0]
        Fu[1][:, F + f] = project(-kf * tf["T4"] * col,
                                  -kf * b * (tf["T1"] - tf["T8"] - cma * tf["T4"] + 0.5 * tf["T11"]) * col)[:, 0]
        Fu[0][:, 2 * F + f] = project(-kf * b * tf["T1"] * col, kf * b * b * (tf["T7"] + cma * tf["T1"]) * col)[:, 0]
    return Mq, Cq, Kq, Fu


def quasi_steady_loads(geometry: StripGeometry, fraction: float):
    """Loads of a circulatory lift L_c = fraction * 2 pi rho U b w (w the 3/4-chord downwash).

    Wagner uses fraction = Phi(0) = 1/2 (the rest comes through its lag states), Peters uses 1
    (its inflow lambda_0 is subtracted through its states). Returns U-polynomial coefficient
    lists (Cq, Kq, Fu) of the generalized loads.
    """
    gain = fraction * geometry.circulation_gain
    pc = geometry.lift_projection
    shift = lambda maps: [np.zeros_like(pc @ maps[0])] + [gain * pc @ m for m in maps[:2]]
    if np.any(geometry.downwash_eta[2]) or np.any(geometry.downwash_eta_d[2]) or np.any(geometry.downwash_u[2]):
        raise ValueError("downwash must be at most linear in U")
    return shift(geometry.downwash_eta_d), shift(geometry.downwash_eta), shift(geometry.downwash_u)


def strip_systems(geometry: StripGeometry, flaps: tuple[Flap, ...], fraction: float, n_states: int,
                  states: tuple[dict, dict, dict]) -> tuple[AeroSystem, AeroSystem, AeroSystem]:
    """The U^0, U^1, U^2 AeroSystems of a strip-theory model with n_states aerodynamic states.

    Loads: the apparent-mass loads plus `fraction` of the quasi-steady circulatory lift (see
    quasi_steady_loads); states[p]: the model's own blocks multiplying U^p (any of E, A, B0, B1, B2,
    Bu; the others are zero), e.g. Wagner's lag states or Peters' inflow.
    """
    Mq, Cq_nc, Kq_nc, Fu_nc = noncirculatory_loads(geometry, flaps)
    Cq_qs, Kq_qs, Fu_qs = quasi_steady_loads(geometry, fraction)
    zero = zero_system(geometry.basis.n_modes, n_states, geometry.basis.n_flaps)
    return tuple(replace(zero, Mq=Mq[p], Cq=Cq_nc[p] + Cq_qs[p], Kq=Kq_nc[p] + Kq_qs[p], Fu=Fu_nc[p] + Fu_qs[p],
                         **states[p]) for p in range(3))
