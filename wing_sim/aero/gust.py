"""Vertical-gust lift by Kuessner's function, as extra aerodynamic states and one input column.

A vertical gust w_g(t) (m/s, positive up, uniform along the span, given at the leading edge) lifts
each strip by (positive up, per unit span)

    L_g = 2 pi rho U b sum_j A_j z_j,   dz_j/dt = (U beta_j / b)(w_g - z_j),  z_j(0) = 0,

Kuessner's function in its two-term approximation psi(s) = 1 - 0.5 e^(-0.13 s) - 0.5 e^(-s),
s = U t / b (A = (0.5, 0.5), beta = (0.13, 1.0)): a step w0 gives sum_j A_j z_j = w0 psi(s). The
lift acts at the quarter chord, M_g = b (1/2 + a) L_g about the elastic axis, nose up, and is
projected on the modes like the circulatory lift of every strip model
(`StripGeometry.lift_projection`). It is its own term: not fed into the Wagner / Peters downwash,
no apparent mass, not driven by the wing's motion, always vertical (it does not rotate with the
deflected section). Every matrix is linear in U (the U^1 coefficient), as `aero.base` requires.

The rigid-section frequency response of this lift per unit w_g at the leading edge is
sum_j A_j beta_j / (beta_j + i k), k = omega b / U, the two-term fit of Sears' function referred to
the leading edge, S(k) e^(-i k) (docs/gusts.md tabulates the difference).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from wing_sim.aero.base import AeroModel, zero_system
from wing_sim.aero.strip import strip_geometry
from wing_sim.structure.modal_basis import ModalBasis

__all__ = ["KUSSNER_TWO_TERM", "kussner", "kussner_gust_model", "GUST_INPUT_LABEL"]

KUSSNER_TWO_TERM = ((0.5, 0.13), (0.5, 1.0))  # (A_j, beta_j)
GUST_INPUT_LABEL = "gust_velocity_mps"


def kussner(s, coefficients=KUSSNER_TWO_TERM) -> np.ndarray:
    """psi(s) = 1 - sum_j A_j e^(-beta_j s), s = U t / b (semichords travelled)."""
    s = np.asarray(s, dtype=float)
    return 1.0 - sum(a * np.exp(-beta * s) for a, beta in coefficients)


def kussner_gust_model(basis: ModalBasis, rho_kg_m3: float, coefficients=KUSSNER_TWO_TERM) -> AeroModel:
    """The gust operator alone: len(coefficients) states z_j (m/s), one input w_g (m/s), no flaps."""
    geometry = strip_geometry(basis, (), rho_kg_m3)
    b, n, J = basis.semi_chord_m, basis.n_modes, len(coefficients)
    uniform = geometry.lift_projection @ np.ones(basis.s_m.size)  # (n,) loads of a unit uniform lift
    amplitudes = np.array([a for a, _ in coefficients])
    rates = np.array([beta for _, beta in coefficients]) / b
    zero = zero_system(n, J, 0)
    zero = replace(zero, Fu=np.zeros((n, 1)), Bu=np.zeros((J, 1)))
    linear = replace(zero, E=geometry.circulation_gain * np.outer(uniform, amplitudes), A=-np.diag(rates),
                     Bu=rates[:, None].copy())
    labels = tuple(f"kussner_{j + 1}" for j in range(J))
    return AeroModel("kussner", (zero, linear, zero), labels)
