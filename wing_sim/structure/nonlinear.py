"""Third-order nonlinear terms of the inextensional cantilever beam (seed Eqs. 1-2 / A.21-A.22).

Derived from the Lagrangian of docs/model.md ("Structure") expanded to 4th order in the amplitudes (so the
modal equations are 3rd order), projected on the Galerkin modes of a `ModalBasis`
(v = Phi q, phi = Theta p; eta = [q (m), p (rad)]). Derivation: docs/nonlinear_beam.md.

Nonlinear (4th-order) energies, with u_t(s) = -int_0^s v' v_t' ds and Delta D = D22 - D33:
    T4 = 1/2 int [ m u_t^2 + j3 v'^2 v_t'^2 ] ds                        (inertia group)
    V4 = 1/2 int [ D33 v'^2 v''^2 + (D22 - D33) phi^2 v''^2 ] ds         (stiffness group)
In modal form T4 = 1/2 q_d^T M4(q) q_d with M4(q)_jl = sum_ik T_ijkl q_i q_k and
    T_ijkl = int [ m A_ij(s) A_kl(s) + j3 Phi'_i Phi'_j Phi'_k Phi'_l ] ds,  A_ij(s) = int_0^s Phi'_i Phi'_j,
and Lagrange's equations give (M0 + M4(q)) eta_dd + C eta_d + K eta + f(eta, eta_d) = Q_aero with
    f_q,j = sum_ikl T_jikl q_i q_d,k q_d,l                  (nonlinear inertia/damping, velocity squared)
          + 2 sum_ikl S_jikl q_i q_k q_l                    (S = symmetrised int D33 Phi'Phi'Phi''Phi'')
          + sum_abl X_abjl p_a p_b q_l                      (X_abkl = int (D22 - D33) Th_a Th_b Phi''_k Phi''_l)
    f_p,a = sum_bkl X_abkl p_b q_k q_l.
Every tensor is stored as a (P^2, P^2) or (Q^2, P^2) matrix so that each call is a few small matmuls.
"""
from __future__ import annotations

import itertools

import numpy as np

from wing_sim.structure.beam_modes import bending_shapes
from wing_sim.structure.modal_basis import ModalBasis
from wing_sim.wing import Wing

__all__ = ["NonlinearBeam", "total_energy"]


def _slope_gram_cumulative(basis: ModalBasis, points: int) -> np.ndarray:
    """A[g, i, j] = int_0^{s_g} Phi'_i Phi'_j ds (1/m) at every basis station, by a Gauss rule on [0, s_g]."""
    x, w = np.polynomial.legendre.leggauss(points)
    s = basis.s_m
    half = 0.5 * s
    nodes = (half[:, None] * (x[None, :] + 1.0)).ravel()  # (G * points,)
    slopes = bending_shapes(nodes, basis.length_m, basis.n_bending, order=1).reshape(s.size, points, -1)
    return np.einsum("gk,gki,gkj->gij", half[:, None] * w[None, :], slopes, slopes, optimize=True)


def _check_basis(wing: Wing, basis: ModalBasis) -> None:
    if not isinstance(wing, Wing):
        raise ValueError(f"wing: NonlinearBeam needs a cantilever Wing, got {type(wing).__name__}")
    if not isinstance(basis, ModalBasis):
        raise ValueError(f"basis: expected a ModalBasis, got {type(basis).__name__}")
    if not np.isclose(basis.length_m, wing.semi_span_m, rtol=1e-12):
        raise ValueError(f"basis: span {basis.length_m} m differs from the wing's {wing.semi_span_m} m")
    expected = bending_shapes(basis.s_m, basis.length_m, basis.n_bending, order=1)
    scale = np.max(np.abs(expected))
    if basis.phi[1].shape != expected.shape or np.max(np.abs(basis.phi[1] - expected)) > 1e-9 * scale:
        raise ValueError("basis: bending slopes are not the clamped-free beam modes of beam_modes "
                         "(build it with wing_basis(wing, P, Q))")


class NonlinearBeam:
    """Nonlinear inertia and stiffness of the inextensional beam in modal coordinates (SI units).

    Built once from a Wing and its ModalBasis (`wing_basis(wing, P, Q)`); `stiffness` and `inertia`
    switch each group of terms on or off. With eta = [q (m), p (rad)] the equations of motion are
        (M0 + inertia_matrix(eta)) eta_dd + C eta_d + K eta + forces(eta, eta_d) = Q_aero.
    Public tensor matrices (read-only by convention; for compiled kernels), all zero when switched off:
        inertia_pairs (P^2, P^2): rows (j, i), cols (k, l) of T_jikl   -> inertia forces
        inertia_cross (P^2, P^2): rows (j, l), cols (i, k) of T_ijkl   -> mass matrix
        bending_stiffness (P^2, P^2): rows (j, i), cols (k, l) of 2 S_jikl
        mixed_stiffness (Q^2, P^2): rows (a, b), cols (k, l) of X_abkl
    """

    def __init__(self, wing: Wing, basis: ModalBasis, stiffness: bool = True, inertia: bool = True):
        _check_basis(wing, basis)
        P, Q = basis.n_bending, basis.n_torsion
        self.n_bending, self.n_torsion, self.n_modes = P, Q, P + Q
        self.stiffness, self.inertia = bool(stiffness), bool(inertia)
        w = basis.weight_m
        d1, d2, th = basis.phi[1], basis.phi[2], basis.theta[0]

        # inertia: T_ijkl = int m A_ij A_kl + j3 Phi'_i Phi'_j Phi'_k Phi'_l
        a = _slope_gram_cumulative(basis, points=max(48, 6 * P + 24))
        t = np.einsum("g,gij,gkl->ijkl", w * wing.mass_per_length_kg_m, a, a, optimize=True)
        if wing.flap_rotary_inertia_kg_m:
            t += np.einsum("g,gi,gj,gk,gl->ijkl", w * wing.flap_rotary_inertia_kg_m, d1, d1, d1, d1, optimize=True)
        t *= self.inertia
        self.inertia_pairs = np.ascontiguousarray(t.reshape(P * P, P * P))  # T_jikl = T_ijkl
        self.inertia_cross = np.ascontiguousarray(t.transpose(0, 2, 1, 3).reshape(P * P, P * P))

        # stiffness: V4 = 1/2 sum K_ijkl q_i q_j q_k q_l + 1/2 sum X_abkl p_a p_b q_k q_l
        k = np.einsum("g,gi,gj,gk,gl->ijkl", w * wing.ei_flap_n_m2, d1, d1, d2, d2, optimize=True)
        k_sym = sum(k.transpose(perm) for perm in itertools.permutations(range(4))) / 24.0
        x = np.einsum("g,ga,gb,gk,gl->abkl", w * (wing.ei_chord_n_m2 - wing.ei_flap_n_m2), th, th, d2, d2,
                      optimize=True)
        self.bending_stiffness = np.ascontiguousarray(2.0 * self.stiffness * k_sym.reshape(P * P, P * P))
        self.mixed_stiffness = np.ascontiguousarray(self.stiffness * x.reshape(Q * Q, P * P))

    def _split(self, eta, name: str) -> tuple[np.ndarray, np.ndarray]:
        eta = np.asarray(eta, dtype=float)
        if eta.shape != (self.n_modes,):
            raise ValueError(f"{name}: expected shape ({self.n_modes},), got {eta.shape}")
        return eta[: self.n_bending], eta[self.n_bending:]

    def _bending_mass(self, q: np.ndarray) -> np.ndarray:
        """(P, P) nonlinear mass block M4(q), kg."""
        P = self.n_bending
        return (self.inertia_cross @ np.outer(q, q).ravel()).reshape(P, P)

    def inertia_matrix(self, eta) -> np.ndarray:
        """Nonlinear part of the mass matrix, (n, n), to add to the linear M0 (kg in the q-block)."""
        q, _ = self._split(eta, "eta")
        P = self.n_bending
        out = np.zeros((self.n_modes, self.n_modes))
        out[:P, :P] = self._bending_mass(q)
        return out

    def forces(self, eta, eta_d) -> np.ndarray:
        """Nonlinear generalized forces on the left-hand side, (n,): N for q-rows, N m for p-rows.

        Nonlinear inertia/damping (quadratic in eta_d) plus nonlinear stiffness (cubic in eta).
        """
        q, p = self._split(eta, "eta")
        qd, _ = self._split(eta_d, "eta_d")
        P, Q = self.n_bending, self.n_torsion
        qq = np.outer(q, q).ravel()
        pp = np.outer(p, p).ravel()
        k_q = self.inertia_pairs @ np.outer(qd, qd).ravel()
        k_q += self.bending_stiffness @ qq
        k_q += self.mixed_stiffness.T @ pp
        out = np.empty(P + Q)
        out[:P] = k_q.reshape(P, P) @ q
        out[P:] = (self.mixed_stiffness @ qq).reshape(Q, Q) @ p
        return out

    def kinetic_energy(self, eta, eta_d) -> float:
        """Nonlinear (4th-order) part of the kinetic energy, J."""
        q, _ = self._split(eta, "eta")
        qd, _ = self._split(eta_d, "eta_d")
        return 0.5 * float(qd @ self._bending_mass(q) @ qd)

    def potential_energy(self, eta) -> float:
        """Nonlinear (4th-order) part of the strain energy, J."""
        q, p = self._split(eta, "eta")
        qq = np.outer(q, q).ravel()
        pp = np.outer(p, p).ravel()
        return 0.5 * float(qq @ (0.5 * self.bending_stiffness) @ qq + pp @ self.mixed_stiffness @ qq)


def total_energy(structure, beam: NonlinearBeam | None, eta, eta_d) -> float:
    """Mechanical energy of the beam, J: 1/2 eta_d^T M0 eta_d + 1/2 eta^T K0 eta (the linear
    `Structure`) plus the nonlinear kinetic and strain parts of `beam` (None: linear only)."""
    eta, eta_d = np.asarray(eta, dtype=float), np.asarray(eta_d, dtype=float)
    energy = 0.5 * eta_d @ structure.mass @ eta_d + 0.5 * eta @ structure.stiffness @ eta
    if beam is not None:
        energy += beam.kinetic_energy(eta, eta_d) + beam.potential_energy(eta)
    return float(energy)
