"""Unsteady lift of a cantilever wing in prescribed simple-harmonic motion: 2D strip theory vs Peters-He 3D.

Seed §3.2 / §3.6 (Eqs. 27-28): a rectangular cantilever of semi-span L, semi-chord b (aspect ratio
AR = L/b of the full wing, the root being a plane of symmetry) pitches and heaves as

    theta(x, t) = theta_hat Theta(x) e^{i omega t},   h(x, t) = h_hat W(x) e^{i omega t},   x = s / L,

with k = omega b / U. Motions (seed §3.6): "pitch" Theta = x; "pitch+heave" Theta = (3x - x^3)/2 with
W = (15x^2 - 5x^4 + x^6)/11. Amplitudes: theta_hat = 1 rad and h_hat = heave_amplitude * b per radian
(up, in phase); everything is linear, so results scale with theta_hat.

At each station (seed sign conventions: h up, theta nose up, pitch axis a semichords aft of mid-chord)

    w/U      = Theta (1 + i k (1/2 - a)) - i k h/b                       3/4-chord downwash
    c_l,nc   = pi (k^2 h/b + i k Theta + a k^2 Theta)                     apparent mass, L_nc/(rho U^2 b)
    2D:  c_l,c = 2 pi C(k) w/U,            lambda_0/U = (1 - C(k)) w/U    (Theodorsen, exact 2D)
    3D:  c_l,c = 2 pi (w/U - lambda_0/U)   with lambda_0 from the Peters-He states (`aero.peters3d`)

c_l = L/(rho U^2 b) is the section lift coefficient (chord 2b); C_L = int_0^1 c_l dx is the wing's.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wing_sim.aero.peters3d import DEFAULT_HARMONICS, DEFAULT_RADIAL, fixed_wing_inflow, harmonic_response
from wing_sim.aero.theodorsen import theodorsen_c

__all__ = ["MOTIONS", "Motion", "UnsteadyLift", "unsteady_lift", "lift_deficiency_2d"]


@dataclass(frozen=True)
class Motion:
    """Spanwise shapes of x = s/L: pitch (rad per rad of theta_hat), heave (per unit h_hat)."""

    name: str
    pitch: object
    heave: object
    description: str


MOTIONS = {
    "pitch": Motion("pitch", lambda x: x, lambda x: 0.0 * x, "Theta = x, no heave (seed Figs 4, 5, 7)"),
    "pitch+heave": Motion("pitch+heave", lambda x: 0.5 * (3.0 * x - x**3),
                          lambda x: (15.0 * x**2 - 5.0 * x**4 + x**6) / 11.0,
                          "Theta = (3x - x^3)/2, W = (15x^2 - 5x^4 + x^6)/11 (seed Fig 6)"),
}


def lift_deficiency_2d(k: float) -> complex:
    """Theodorsen's C(k), with C(0) = 1."""
    return 1.0 + 0.0j if k == 0.0 else complex(theodorsen_c(k))


@dataclass(frozen=True)
class UnsteadyLift:
    """Complex amplitudes along the span (time factor e^{i omega t}) for theta_hat = 1 rad.

    x: stations s/L (Gauss points); lift_*: section lift coefficient c_l = L/(rho U^2 b) (total:
    circulatory + apparent mass); circulatory_*: its circulatory part; inflow_*: lambda_0/U.
    """

    aspect_ratio: float
    reduced_frequency: float
    motion: str
    pitch_axis_a: float
    heave_amplitude: float
    harmonics: int
    radial: int
    n_states: int
    x: np.ndarray
    weight: np.ndarray
    downwash: np.ndarray
    lift_2d: np.ndarray
    lift_3d: np.ndarray
    circulatory_2d: np.ndarray
    circulatory_3d: np.ndarray
    inflow_2d: np.ndarray
    inflow_3d: np.ndarray

    @property
    def disk_frequency(self) -> float:
        """omega L / U = k AR: the frequency the Peters-He states see."""
        return self.reduced_frequency * self.aspect_ratio

    @property
    def lift_coefficient_2d(self) -> complex:
        return complex(np.sum(self.weight * self.lift_2d))

    @property
    def lift_coefficient_3d(self) -> complex:
        return complex(np.sum(self.weight * self.lift_3d))

    def relative_difference(self, x_max: float = 0.8) -> float:
        """max |c_l,3D - c_l,2D| over x <= x_max, relative to max |c_l,2D| over the span."""
        inner = self.x <= x_max
        return float(np.max(np.abs(self.lift_3d - self.lift_2d)[inner]) / np.max(np.abs(self.lift_2d)))

    def to_dict(self) -> dict:
        pair = lambda z: [float(np.real(z)), float(np.imag(z))]
        arr = lambda z: {"real": np.real(z).tolist(), "imag": np.imag(z).tolist()}
        return {
            "aspect_ratio": self.aspect_ratio, "reduced_frequency": self.reduced_frequency,
            "disk_frequency": self.disk_frequency, "motion": self.motion, "pitch_axis_a": self.pitch_axis_a,
            "heave_amplitude_semichords_per_rad": self.heave_amplitude,
            "harmonics": self.harmonics, "radial": self.radial, "aero_states": self.n_states,
            "x": self.x.tolist(),
            "lift_2d": arr(self.lift_2d), "lift_3d": arr(self.lift_3d),
            "circulatory_lift_2d": arr(self.circulatory_2d), "circulatory_lift_3d": arr(self.circulatory_3d),
            "inflow_2d": arr(self.inflow_2d), "inflow_3d": arr(self.inflow_3d),
            "lift_coefficient_2d": pair(self.lift_coefficient_2d), "lift_coefficient_3d": pair(self.lift_coefficient_3d),
            "max_relative_difference_inboard": self.relative_difference(0.8),
        }


def unsteady_lift(aspect_ratio: float, reduced_frequency: float, motion: str = "pitch",
                  pitch_axis_a: float = -0.5, heave_amplitude: float = 1.0,
                  harmonics: int = DEFAULT_HARMONICS, radial: int = DEFAULT_RADIAL, stations: int = 96,
                  reflection: bool = True, chord_average: bool = True) -> UnsteadyLift:
    """2D (Theodorsen strip) and 3D (Peters-He) lift and inflow of the prescribed motion.

    aspect_ratio AR = L/b (> 1); reduced_frequency k = omega b/U (>= 0); motion: a key of MOTIONS;
    pitch_axis_a: semichords aft of mid-chord (seed: quarter chord, -1/2); heave_amplitude: h_hat/b
    per radian of theta_hat; harmonics, radial: Peters-He M, N; stations: Gauss points on (0, 1).
    """
    if motion not in MOTIONS:
        raise ValueError(f"motion: expected one of {', '.join(MOTIONS)}, got {motion!r}")
    if not (np.isfinite(aspect_ratio) and aspect_ratio > 1.0):
        raise ValueError(f"aspect_ratio: expected AR = L/b > 1, got {aspect_ratio!r}")
    if not (np.isfinite(reduced_frequency) and reduced_frequency >= 0.0):
        raise ValueError(f"reduced_frequency: expected k = omega b / U >= 0, got {reduced_frequency!r}")
    if not (np.isfinite(pitch_axis_a) and -1.0 <= pitch_axis_a <= 1.0):
        raise ValueError(f"pitch_axis_a: expected semichords aft of mid-chord in [-1, 1], got {pitch_axis_a!r}")
    if not np.isfinite(heave_amplitude):
        raise ValueError(f"heave_amplitude: expected a finite number (h_hat / b per rad), got {heave_amplitude!r}")
    if isinstance(stations, bool) or not isinstance(stations, (int, np.integer)) or stations < 8:
        raise ValueError(f"stations: expected an integer >= 8, got {stations!r}")
    k, a = float(reduced_frequency), float(pitch_axis_a)
    xg, wg = np.polynomial.legendre.leggauss(int(stations))
    x, weight = 0.5 * (xg + 1.0), 0.5 * wg
    shapes = MOTIONS[motion]
    theta = np.asarray(shapes.pitch(x), dtype=float)
    h_b = heave_amplitude * np.asarray(shapes.heave(x), dtype=float)
    w = theta * (1.0 + 1j * k * (0.5 - a)) - 1j * k * h_b
    noncirc = np.pi * (k * k * h_b + 1j * k * theta + a * k * k * theta)
    c = lift_deficiency_2d(k)
    wing = fixed_wing_inflow(x, weight, 1.0 / aspect_ratio, harmonics, radial, reflection, chord_average)
    r3 = harmonic_response(wing, k, w)
    circ_2d = 2.0 * np.pi * c * w
    return UnsteadyLift(float(aspect_ratio), k, motion, a, float(heave_amplitude), int(harmonics), int(radial),
                        wing.n_states, x, weight, w, circ_2d + noncirc, r3.circulatory_lift + noncirc,
                        circ_2d, r3.circulatory_lift, (1.0 - c) * w, r3.inflow)
