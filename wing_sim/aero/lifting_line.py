"""Steady Prandtl lifting line solved by Glauert's Fourier series (Glauert 1926; Anderson §5.3).

A straight wing of span 2s, chord c(eta) and incidence alpha(eta) (geometric minus zero-lift angle,
rad) at the stations eta = y/s = -cos(theta) in [-1, 1] carries the circulation

    Gamma(theta) = 2 (2s) U sum_n A_n sin(n theta),   induced angle  w/U = sum_n n A_n sin(n theta) / sin(theta),

and the section law Gamma = 1/2 a0 c U (alpha - w/U) gives, at collocation angles theta_k,

    sum_n A_n sin(n theta_k) (mu_k n + sin theta_k) = mu_k alpha_k sin theta_k,   mu = a0 c / (8 s).

Lift per unit span l = rho U Gamma; total lift L = pi rho U^2 s^2 A_1, C_L = pi AR A_1 with
AR = (2s)^2 / S. A symmetric load (cantilever on a reflection plane) needs only odd n.

This module shares no code with the Peters-He model: it is the independent steady check of
`wing_sim.aero.peters3d` (docs/model.md, "Aerodynamics").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LiftingLine", "lifting_line", "rectangular_wing"]


@dataclass(frozen=True)
class LiftingLine:
    """Solved Glauert series. Lengths in m; eta = y / s in [-1, 1]."""

    semi_span_m: float
    area_m2: float
    harmonics: np.ndarray      # n of each coefficient
    coefficients: np.ndarray   # A_n (dimensionless)

    @property
    def aspect_ratio(self) -> float:
        return (2.0 * self.semi_span_m) ** 2 / self.area_m2

    @property
    def lift_coefficient(self) -> float:
        """C_L = L / (q S) = pi AR A_1."""
        a1 = self.coefficients[self.harmonics == 1]
        return float(np.pi * self.aspect_ratio * a1[0]) if a1.size else 0.0

    @property
    def lift_per_dynamic_pressure_m2(self) -> float:
        """L / q (m^2), q = rho U^2 / 2."""
        return self.lift_coefficient * self.area_m2

    def _theta(self, eta) -> np.ndarray:
        eta = np.asarray(eta, dtype=float)
        if np.any(np.abs(eta) > 1.0):
            raise ValueError("eta: spanwise stations must lie in [-1, 1] (y over semi-span)")
        return np.arccos(-eta)

    def circulation_per_speed_m(self, eta) -> np.ndarray:
        """Gamma / U (m) at eta."""
        th = self._theta(eta)
        return 4.0 * self.semi_span_m * np.sin(np.multiply.outer(th, self.harmonics)) @ self.coefficients

    def lift_per_dynamic_pressure_m(self, eta) -> np.ndarray:
        """Lift per unit span over q: l / q = 2 Gamma / U (m)."""
        return 2.0 * self.circulation_per_speed_m(eta)

    def induced_angle_rad(self, eta) -> np.ndarray:
        """Downwash angle w / U at eta (interior stations; finite limit taken at the tips)."""
        th = np.clip(self._theta(eta), 1e-9, np.pi - 1e-9)
        n = self.harmonics
        return (np.sin(np.multiply.outer(th, n)) * n) @ self.coefficients / np.sin(th)


def _as_function(value, name: str):
    if callable(value):
        return value
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{name}: expected a finite number or a function of eta")
    return lambda eta: np.full_like(np.asarray(eta, dtype=float), v)


def lifting_line(semi_span_m: float, chord_m, incidence_rad, lift_slope_per_rad: float = 2.0 * np.pi,
                 terms: int = 64, symmetric: bool = True) -> LiftingLine:
    """Solve the lifting line for chord c(eta) (m) and incidence alpha(eta) (rad), eta = y/s.

    chord_m, incidence_rad: numbers or functions of eta (arrays). symmetric=True assumes
    c(-eta) = c(eta), alpha(-eta) = alpha(eta) and keeps the odd harmonics 1..2 terms - 1; otherwise
    harmonics 1..terms with collocation over the whole span.
    """
    if not (np.isfinite(semi_span_m) and semi_span_m > 0.0):
        raise ValueError(f"semi_span_m: expected a positive length, got {semi_span_m!r}")
    if not (np.isfinite(lift_slope_per_rad) and lift_slope_per_rad > 0.0):
        raise ValueError(f"lift_slope_per_rad: expected a positive section lift slope, got {lift_slope_per_rad!r}")
    if isinstance(terms, bool) or not isinstance(terms, (int, np.integer)) or terms < 1:
        raise ValueError(f"terms: expected a positive integer, got {terms!r}")
    chord, alpha = _as_function(chord_m, "chord_m"), _as_function(incidence_rad, "incidence_rad")
    if symmetric:
        n = np.arange(1, 2 * terms, 2)
        theta = (np.arange(1, terms + 1) - 0.5) * (0.5 * np.pi / terms)
    else:
        n = np.arange(1, terms + 1)
        theta = (np.arange(1, terms + 1) - 0.5) * (np.pi / terms)
    eta = -np.cos(theta)
    c = np.asarray(chord(eta), dtype=float)
    if np.any(~np.isfinite(c)) or np.any(c <= 0.0):
        raise ValueError("chord_m: the chord must be positive and finite along the span")
    mu = lift_slope_per_rad * c / (8.0 * semi_span_m)
    s = np.sin(theta)
    system = np.sin(np.outer(theta, n)) * (mu[:, None] * n[None, :] + s[:, None])
    coefficients = np.linalg.solve(system, mu * np.asarray(alpha(eta), dtype=float) * s)
    # planform area by Gauss-Legendre on eta in [-1, 1] (chord need not be polynomial: many points)
    xg, wg = np.polynomial.legendre.leggauss(256)
    area = semi_span_m * float(np.sum(wg * np.asarray(chord(xg), dtype=float)))
    return LiftingLine(float(semi_span_m), area, n, coefficients)


def rectangular_wing(aspect_ratio: float, incidence_rad, terms: int = 64, symmetric: bool = True) -> LiftingLine:
    """Rectangular wing of unit semi-span and aspect ratio AR = 2s/c (chord 2/AR), a0 = 2 pi."""
    if not (np.isfinite(aspect_ratio) and aspect_ratio > 0.0):
        raise ValueError(f"aspect_ratio: expected a positive number, got {aspect_ratio!r}")
    return lifting_line(1.0, 2.0 / aspect_ratio, incidence_rad, terms=terms, symmetric=symmetric)
