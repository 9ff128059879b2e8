"""Clamped-free mode shapes of a uniform beam: flap bending and torsion.

Bending (Euler-Bernoulli, clamped at s = 0, free at s = L):
    Phi_k(s) = cosh(x) - cos(x) - sigma_k (sinh(x) - sin(x)),  x = beta_k s,
with cos(beta L) cosh(beta L) = -1 and sigma_k = (cosh + cos)/(sinh + sin) at beta L.
The form is evaluated without the cancellation of cosh - sigma sinh, so it stays
accurate for the 8th mode and beyond. The classical shapes satisfy (1/L) int Phi_k^2 ds = 1
and |Phi_k(L)| = 2.

Torsion (clamped-free shaft): Theta_j(s) = sin((2j - 1) pi s / (2 L)),
unscaled: (1/L) int Theta_j^2 ds = 1/2 and Theta_j(L) = (-1)^(j+1).

All lengths in m; derivatives are with respect to s (1/m per order).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "bending_roots",
    "bending_shapes",
    "torsion_shapes",
    "bending_frequencies_rad_s",
    "torsion_frequencies_rad_s",
]


def bending_roots(count: int) -> np.ndarray:
    """First `count` roots beta_k L of cos(x) cosh(x) = -1 (dimensionless)."""
    roots = []
    for k in range(1, count + 1):
        guess = (2 * k - 1) * np.pi / 2
        # 1 + cos x cosh x, written as e^-x + cos x (1 + e^-2x) / 2 scaled by 2 e^-x
        f = lambda x: np.exp(-x) + 0.5 * np.cos(x) * (1.0 + np.exp(-2 * x))
        roots.append(brentq(f, guess - 0.5, guess + 0.5, xtol=1e-15, rtol=1e-15))
    return np.array(roots)


def _bending_terms(x: np.ndarray, xl: float, order: int) -> np.ndarray:
    """d^order/dx^order of cosh x - cos x - sigma (sinh x - sin x), stably.

    cosh x - sigma sinh x = ((1 - sigma) e^x + (1 + sigma) e^-x) / 2, and
    1 - sigma = (sin - cos - e^-xl) / (sinh + sin) at xl, evaluated without cancellation.
    """
    e = np.exp(-xl)
    sinh_l = 0.5 * (np.exp(xl) - e)
    denom = sinh_l + np.sin(xl)
    one_minus_sigma = (np.sin(xl) - np.cos(xl) - e) / denom
    sigma = 1.0 - one_minus_sigma
    sign_hyp = 1.0 if order % 2 == 0 else -1.0  # d^n e^-x = (-1)^n e^-x
    # (1 - sigma) e^x / 2 grows like e^(x - xl) * O(1): compute as product of exponents
    hyp = 0.5 * (one_minus_sigma * np.exp(x) + sign_hyp * (1.0 + sigma) * np.exp(-x))
    # derivatives of -cos x + sigma sin x
    trig_cos = [-np.cos(x), np.sin(x), np.cos(x), -np.sin(x)][order % 4]
    trig_sin = [np.sin(x), np.cos(x), -np.sin(x), -np.cos(x)][order % 4]
    return hyp + trig_cos + sigma * trig_sin


def bending_shapes(s_m: np.ndarray, length_m: float, count: int, order: int = 0) -> np.ndarray:
    """Clamped-free bending shapes (or their s-derivative of `order` 0..4) at points s_m.

    Returns an array (len(s_m), count) in 1/m**order; the shapes satisfy (1/L) int Phi^2 = 1.
    """
    s = np.asarray(s_m, dtype=float)
    out = np.empty((s.size, count))
    for k, bl in enumerate(bending_roots(count)):
        beta = bl / length_m
        out[:, k] = _bending_terms(beta * s, bl, order) * beta**order
    return out


def torsion_shapes(s_m: np.ndarray, length_m: float, count: int, order: int = 0) -> np.ndarray:
    """Clamped-free torsion shapes sin((2j-1) pi s / 2L) (or derivative of `order`) at s_m."""
    s = np.asarray(s_m, dtype=float)
    j = np.arange(1, count + 1)
    kappa = (2 * j - 1) * np.pi / (2 * length_m)
    arg = np.outer(s, kappa)
    phase = [np.sin, np.cos, lambda z: -np.sin(z), lambda z: -np.cos(z)][order % 4]
    return phase(arg) * kappa**order


def bending_frequencies_rad_s(length_m: float, ei_n_m2: float, mass_kg_m: float, count: int) -> np.ndarray:
    """Analytic clamped-free flap frequencies (beta_k L)^2 sqrt(EI / (m L^4)), rad/s."""
    return bending_roots(count) ** 2 * np.sqrt(ei_n_m2 / (mass_kg_m * length_m**4))


def torsion_frequencies_rad_s(length_m: float, gj_n_m2: float, inertia_kg_m: float, count: int) -> np.ndarray:
    """Analytic clamped-free torsion frequencies (2j-1) pi / (2L) sqrt(GJ / j1), rad/s."""
    j = np.arange(1, count + 1)
    return (2 * j - 1) * np.pi / (2 * length_m) * np.sqrt(gj_n_m2 / inertia_kg_m)
