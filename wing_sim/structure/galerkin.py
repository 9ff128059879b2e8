"""Linear modal structure: Galerkin mass, stiffness and damping (seed Eqs. 1-2 linearised, Eq. 26).

Kinetic energy T = 1/2 int [ m (v_t - x_a b phi_t)^2 + I_cg phi_t^2 + j3 v_t'^2 ] ds with the CG
x_a b aft of the elastic axis (a nose-up twist moves it down), i.e. j1 = I_cg + m (x_a b)^2 about the
EA. Strain energy V = 1/2 int [ EI v''^2 + GJ phi'^2 ] ds. Units: M in kg (per generalized coordinate
pair), K in N/m, C in N s/m for eta = [q (m), p (rad)] (torsion entries in the matching mixed units).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh

from wing_sim.structure.modal_basis import ModalBasis, section_basis, wing_basis
from wing_sim.wing import TypicalSection, Wing

__all__ = ["Structure", "build_structure", "natural_frequencies_rad_s"]


@dataclass(frozen=True)
class Structure:
    """Linear structural matrices (n x n) in generalized coordinates, and the basis they came from."""

    basis: ModalBasis
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray

    @property
    def n_modes(self) -> int:
        return self.mass.shape[0]


def _modal_damping(mass: np.ndarray, stiffness: np.ndarray, ratio: float) -> np.ndarray:
    """C = M Psi diag(2 zeta omega) Psi^T M for mass-normalised modes Psi (zeta on every mode)."""
    if ratio == 0.0:
        return np.zeros_like(mass)
    w2, psi = eigh(stiffness, mass)
    omega = np.sqrt(np.maximum(w2, 0.0))
    mp = mass @ psi
    return mp @ np.diag(2.0 * ratio * omega) @ mp.T


def _wing_structure(wing: Wing, basis: ModalBasis, damping_ratio: float) -> Structure:
    P = basis.n_bending
    phi, theta = basis.phi, basis.theta
    m, b, xa = wing.mass_per_length_kg_m, wing.semi_chord_m, wing.cg_aft_of_ea_semichords
    mass = np.zeros((basis.n_modes,) * 2)
    mass[:P, :P] = m * basis.integrate(phi[0], phi[0]) + wing.flap_rotary_inertia_kg_m * basis.integrate(phi[1], phi[1])
    mass[P:, P:] = wing.torsional_inertia_kg_m * basis.integrate(theta[0], theta[0])
    mass[:P, P:] = -m * xa * b * basis.integrate(phi[0], theta[0])
    mass[P:, :P] = mass[:P, P:].T
    stiffness = np.zeros_like(mass)
    stiffness[:P, :P] = wing.ei_flap_n_m2 * basis.integrate(phi[2], phi[2])
    stiffness[P:, P:] = wing.gj_n_m2 * basis.integrate(theta[1], theta[1])
    return Structure(basis, mass, stiffness, _modal_damping(mass, stiffness, damping_ratio))


def _section_structure(section: TypicalSection, damping_ratio: float) -> Structure:
    m, sa = section.mass_kg_m, section.mass_kg_m * section.cg_aft_of_ea_semichords * section.semi_chord_m
    mass = np.array([[m, -sa], [-sa, section.inertia_ea_kg_m]])
    stiffness = np.diag([section.plunge_stiffness_n_m2, section.pitch_stiffness_n_rad])
    return Structure(section_basis(section), mass, stiffness, _modal_damping(mass, stiffness, damping_ratio))


def build_structure(model: Wing | TypicalSection, n_bending: int = 1, n_torsion: int = 1,
                    damping_ratio: float | None = None, breakpoints_m=()) -> Structure:
    """Linear structure of a wing (P = n_bending, Q = n_torsion modes) or a typical section.

    damping_ratio overrides the file's structural_damping_ratio (modal, same on every mode).
    breakpoints_m: extra quadrature breakpoints (aerodynamic element edges).
    """
    zeta = model.structural_damping_ratio if damping_ratio is None else float(damping_ratio)
    if isinstance(model, TypicalSection):
        return _section_structure(model, zeta)
    return _wing_structure(model, wing_basis(model, n_bending, n_torsion, breakpoints_m), zeta)


def natural_frequencies_rad_s(structure: Structure) -> np.ndarray:
    """Undamped in-vacuo natural frequencies, ascending, rad/s."""
    w2 = eigh(structure.stiffness, structure.mass, eigvals_only=True)
    return np.sqrt(np.maximum(w2, 0.0))
