"""Discrete "1-cos" gusts (CS-25.341(a) / FAR 25.341(a) shape) and the 25.341 design-amplitude rule.

    w_g(t) = (U_ds / 2) (1 - cos(pi U (t - t0) / H))   for t0 <= t <= t0 + 2 H / U, else 0,

w_g vertical, m/s, positive up, at the leading edge; H the gust gradient (m, half the gust length),
U_ds the design gust velocity (m/s), U the airspeed (m/s), t0 the time the gust reaches the wing.

Amplitude rule, CS-25.341(a)(4)-(6) (EASA CS-25, Amendment 27; FAR 25.341(a) is the same rule in
feet): U_ds = U_ref F_g (H / 107 m)^(1/6), H between 9 m and 107 m, with the reference gust
velocity U_ref (EAS) 17.07 m/s at sea level, falling linearly to 13.41 m/s at 4572 m and on to
6.36 m/s at 18288 m, and the flight-profile alleviation factor F_g = (F_gz + F_gm) / 2,
F_gz = 1 - Z_mo / 76200 m, F_gm = sqrt(R2 tan(pi R1 / 4)), R1 = MLW / MTOW, R2 = MZFW / MTOW;
F_g = 1 at the maximum operating altitude Z_mo.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["OneMinusCosineGust", "cs25_gust_amplitude", "cs25_reference_velocity", "cs25_alleviation_factor",
           "parse_gust", "CS25_GRADIENT_RANGE_M"]

CS25_GRADIENT_RANGE_M = (9.0, 107.0)
_U_REF = ((0.0, 17.07), (4572.0, 13.41), (18288.0, 6.36))  # altitude m, U_ref m/s EAS


@dataclass(frozen=True)
class OneMinusCosineGust:
    """Plain data of one 1-cos gust: amplitude_mps U_ds (m/s, signed: negative is a down gust),
    gradient_m H (m, > 0), start_s t0 (s, when it reaches the leading edge)."""

    amplitude_mps: float = 1.0
    gradient_m: float = 10.0
    start_s: float = 0.0

    def __post_init__(self):
        for name, value in (("amplitude", self.amplitude_mps), ("gradient", self.gradient_m), ("start", self.start_s)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"gust {name}: must be a finite number, got {value!r}")
        if self.gradient_m <= 0:
            raise ValueError(f"gust gradient: must be a positive length in m, got {self.gradient_m!r}")

    def duration_s(self, airspeed_mps: float) -> float:
        """2 H / U: how long the gust acts (s); infinite at zero airspeed."""
        return 2.0 * self.gradient_m / airspeed_mps if airspeed_mps > 0 else math.inf

    def velocity(self, t_s, airspeed_mps: float) -> np.ndarray:
        """w_g (m/s) at time(s) t_s for airspeed U (m/s); zero before t0, after t0 + 2 H / U and at U = 0."""
        t = np.asarray(t_s, dtype=float) - self.start_s
        if not airspeed_mps > 0:
            return np.zeros_like(t)
        phase = math.pi * airspeed_mps * t / self.gradient_m
        inside = (t >= 0.0) & (phase <= 2.0 * math.pi)
        return np.where(inside, 0.5 * self.amplitude_mps * (1.0 - np.cos(phase)), 0.0)


def cs25_reference_velocity(altitude_m: float) -> float:
    """U_ref (m/s EAS) of CS-25.341(a)(5)(i) at an altitude (m), linear between the tabulated points."""
    if not 0.0 <= altitude_m <= _U_REF[-1][0]:
        raise ValueError(f"altitude_m: CS-25.341 tabulates 0..18288 m, got {altitude_m!r}")
    heights, speeds = zip(*_U_REF)
    return float(np.interp(altitude_m, heights, speeds))


def cs25_alleviation_factor(max_operating_altitude_m: float, landing_to_takeoff_mass: float,
                            zero_fuel_to_takeoff_mass: float) -> float:
    """F_g of CS-25.341(a)(6) from Z_mo (m), R1 = MLW/MTOW and R2 = MZFW/MTOW (each in (0, 1])."""
    for name, r in (("landing_to_takeoff_mass", landing_to_takeoff_mass),
                    ("zero_fuel_to_takeoff_mass", zero_fuel_to_takeoff_mass)):
        if not 0.0 < r <= 1.0:
            raise ValueError(f"{name}: a mass ratio in (0, 1], got {r!r}")
    f_gz = 1.0 - max_operating_altitude_m / 76200.0
    f_gm = math.sqrt(zero_fuel_to_takeoff_mass * math.tan(math.pi * landing_to_takeoff_mass / 4.0))
    return 0.5 * (f_gz + f_gm)


def cs25_gust_amplitude(gradient_m: float, reference_velocity_mps: float, alleviation_factor: float = 1.0) -> float:
    """U_ds = U_ref F_g (H / 107 m)^(1/6) (m/s EAS) of CS-25.341(a)(4), H in 9..107 m."""
    lo, hi = CS25_GRADIENT_RANGE_M
    if not lo <= gradient_m <= hi:
        raise ValueError(f"gradient_m: CS-25.341 gusts have H in {lo:g}..{hi:g} m, got {gradient_m!r}")
    return reference_velocity_mps * alleviation_factor * (gradient_m / hi) ** (1.0 / 6.0)


def parse_gust(text: str, option: str = "--gust") -> OneMinusCosineGust:
    """'1cos:amplitude=1,gradient=10,start=2' -> OneMinusCosineGust (m/s, m, s); errors name the key."""
    shape, _, rest = text.partition(":")
    if shape.strip() != "1cos":
        raise ValueError(f"{option}: the gust shape must be 1cos, got {shape.strip()!r} in {text!r}")
    keys = {"amplitude": "amplitude_mps", "gradient": "gradient_m", "start": "start_s"}
    values = {}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, eq, val = (part.strip() for part in item.partition("="))
        if not eq or key not in keys:
            raise ValueError(f"{option}: unknown key {key!r} (known: {', '.join(keys)}) in {text!r}")
        try:
            values[keys[key]] = float(val)
        except ValueError:
            raise ValueError(f"{option}: {key} must be a number, got {val!r}") from None
    try:
        return OneMinusCosineGust(**values)
    except ValueError as exc:
        raise ValueError(f"{option}: {exc}") from None
