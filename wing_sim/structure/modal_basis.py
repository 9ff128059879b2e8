"""Galerkin basis along the span: mode shapes sampled on a composite Gauss quadrature.

Generalized coordinates are eta = [q_1..q_P, p_1..p_Q]: flap deflection v(s) = sum Phi_k(s) q_k (m),
twist phi(s) = sum Theta_j(s) p_j (rad). Flap f covers the span where chi_f(s) = 1.

The quadrature is Gauss-Legendre on sub-intervals whose ends include every flap edge and every
extra breakpoint asked for (e.g. aerodynamic element edges), so that piecewise integrands are
integrated exactly to the rule's order. A typical section is the degenerate basis of one station of
unit width with Phi = Theta = 1 (loads per unit span).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wing_sim.structure.beam_modes import bending_shapes, torsion_shapes
from wing_sim.wing import TypicalSection, Wing

__all__ = ["ModalBasis", "wing_basis", "section_basis"]


@dataclass(frozen=True)
class ModalBasis:
    """Mode shapes and their derivatives at quadrature stations (plain arrays, SI units).

    s_m, weight_m: stations and weights (G,). phi[d]: d-th derivative of bending shapes (G, P),
    d = 0..3; theta[d]: torsion shapes (G, Q), d = 0..2; chi: flap indicators (G, F).
    length_m: span L; semi_chord_m: b; elastic_axis_a: a.
    """

    s_m: np.ndarray
    weight_m: np.ndarray
    phi: tuple[np.ndarray, ...]
    theta: tuple[np.ndarray, ...]
    chi: np.ndarray
    length_m: float
    semi_chord_m: float
    elastic_axis_a: float
    tip_phi: np.ndarray  # (P,) bending shapes at the tip
    tip_theta: np.ndarray  # (Q,) torsion shapes at the tip

    @property
    def n_bending(self) -> int:
        return self.phi[0].shape[1]

    @property
    def n_torsion(self) -> int:
        return self.theta[0].shape[1]

    @property
    def n_modes(self) -> int:
        return self.n_bending + self.n_torsion

    @property
    def n_flaps(self) -> int:
        return self.chi.shape[1]

    @property
    def heave(self) -> np.ndarray:
        """(G, n) map from eta to v(s) at the stations, m."""
        return np.hstack([self.phi[0], np.zeros((self.s_m.size, self.n_torsion))])

    @property
    def pitch(self) -> np.ndarray:
        """(G, n) map from eta to phi(s) at the stations, rad."""
        return np.hstack([np.zeros((self.s_m.size, self.n_bending)), self.theta[0]])

    def integrate(self, left: np.ndarray, right: np.ndarray, density=1.0) -> np.ndarray:
        """int left(s)^T density(s) right(s) ds over the span: (G, a), (G, b) -> (a, b)."""
        w = self.weight_m * np.broadcast_to(density, self.weight_m.shape)
        return left.T @ (w[:, None] * right)


def _composite_gauss(edges: np.ndarray, points_per_interval: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(points_per_interval)
    s, ws = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        half = 0.5 * (hi - lo)
        s.append(lo + half * (x + 1.0))
        ws.append(half * w)
    return np.concatenate(s), np.concatenate(ws)


def wing_basis(wing: Wing, n_bending: int, n_torsion: int, breakpoints_m=(), points_per_interval: int = 0) -> ModalBasis:
    """Basis for a cantilever wing with P = n_bending, Q = n_torsion modes (1..8 or more)."""
    if n_bending < 1 or n_torsion < 1:
        raise ValueError(f"modes: need at least one bending and one torsion mode, got P={n_bending}, Q={n_torsion}")
    length = wing.semi_span_m
    edges = {0.0, length}
    for flap in wing.flaps:
        edges.update((flap.span_start_m, flap.span_end_m))
    edges.update(float(e) for e in breakpoints_m if 0.0 < e < length)
    edges = np.array(sorted(edges))
    if not points_per_interval:
        # enough for products of four shapes of the highest mode on the whole span
        points_per_interval = max(24, int(np.ceil(3 * max(n_bending, n_torsion) + 24)))
    s, w = _composite_gauss(edges, points_per_interval)
    phi = tuple(bending_shapes(s, length, n_bending, d) for d in range(4))
    theta = tuple(torsion_shapes(s, length, n_torsion, d) for d in range(3))
    chi = np.zeros((s.size, len(wing.flaps)))
    for f, flap in enumerate(wing.flaps):
        chi[:, f] = (s > flap.span_start_m) & (s < flap.span_end_m)
    return ModalBasis(
        s_m=s, weight_m=w, phi=phi, theta=theta, chi=chi, length_m=length,
        semi_chord_m=wing.semi_chord_m, elastic_axis_a=wing.elastic_axis_a,
        tip_phi=bending_shapes(np.array([length]), length, n_bending)[0],
        tip_theta=torsion_shapes(np.array([length]), length, n_torsion)[0],
    )


def section_basis(section: TypicalSection) -> ModalBasis:
    """One station of unit width: eta = [h_up (m), theta (rad)], loads per unit span."""
    one = np.ones((1, 1))
    zero = np.zeros((1, 1))
    return ModalBasis(
        s_m=np.array([0.5]), weight_m=np.array([1.0]), phi=(one, zero, zero, zero),
        theta=(one, zero, zero), chi=np.ones((1, len(section.flaps))), length_m=1.0,
        semi_chord_m=section.semi_chord_m, elastic_axis_a=section.elastic_axis_a,
        tip_phi=np.ones(1), tip_theta=np.ones(1),
    )
