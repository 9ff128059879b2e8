"""Time-integration tools: RK4's stability region and sub-step sizing, and the adaptive reference.

The fixed-step integrator itself is the compiled RK4 of `wing_sim.dynamics.kernel` (the one
production right-hand side); this module says how large its step may be and provides the adaptive
reference solution that tests and studies compare it against.

Fixed step: classical 4th-order Runge-Kutta (order 4, 4 evaluations per step). Its absolute-stability
region {z : |1 + z + z^2/2 + z^3/6 + z^4/24| <= 1} reaches |z| = 2.785 on the negative real axis and
2 sqrt(2) = 2.828 on the imaginary axis (where it is weakly dissipative, |R(iy)|^2 = 1 - y^6/72 + y^8/576).
`stable_substeps` measures, for every eigenvalue lambda of the linearised A(U), the boundary radius of
that region along lambda's direction and picks the number of sub-steps so that dt_sub |lambda| stays
below `margin` (default 0.5) times it: a factor two in hand for nonlinear stiffening.

Reference: scipy `solve_ivp` (DOP853 by default, or Radau) at rtol 1e-10 with dense output.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

__all__ = [
    "StepStability", "rk4_amplification", "rk4_stability_radius",
    "stable_substeps", "integrate_reference", "RK4_ORDER", "RK4_REAL_AXIS_LIMIT", "RK4_IMAG_AXIS_LIMIT",
]

RK4_ORDER = 4
RK4_IMAG_AXIS_LIMIT = 2.0 * math.sqrt(2.0)  # |R(iy)| <= 1 exactly for y^2 <= 8
RK4_REAL_AXIS_LIMIT = 2.785293563405282     # root of |R(-x)| = 1 (R(-x) = 1), x > 0


def rk4_amplification(z):
    """Amplification factor R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 of classical RK4 (z = h lambda)."""
    z = np.asarray(z, dtype=complex)
    return 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))


def rk4_stability_radius(angle_rad: float) -> float:
    """Distance from 0 to the RK4 stability boundary along the ray z = r exp(i angle).

    Angles are folded into [pi/2, pi] (the region is symmetric about the real axis); a ray into the
    right half-plane (a growing physical mode) is given the imaginary-axis limit 2 sqrt(2), since such
    a mode should grow, not be damped, and the step must only resolve it.
    """
    theta = abs(math.remainder(float(angle_rad), 2.0 * math.pi))  # in [0, pi]
    theta = min(max(theta, 0.5 * math.pi), math.pi)
    direction = complex(math.cos(theta), math.sin(theta))
    unstable = lambda r: abs(rk4_amplification(r * direction)) > 1.0 + 1e-13
    radii = np.linspace(1e-3, 3.5, 3501)
    bad = np.flatnonzero(np.abs(rk4_amplification(radii * direction)) > 1.0 + 1e-13)
    hi = radii[bad[0]]
    lo = radii[bad[0] - 1] if bad[0] > 0 else 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
    return lo


@dataclass(frozen=True)
class StepStability:
    """How a step dt_s is split for RK4 stability.

    substeps: RK4 steps per dt_s; lambda_max_abs (1/s): largest |eigenvalue| of A(U);
    h_lambda_max: dt_sub * lambda_max_abs; limiting_ratio: max over eigenvalues of
    dt_sub |lambda| / (stability radius along lambda) (must be <= margin); margin as asked.
    """

    dt_s: float
    substeps: int
    lambda_max_abs: float
    h_lambda_max: float
    limiting_ratio: float
    margin: float

    @property
    def dt_sub_s(self) -> float:
        return self.dt_s / self.substeps


def stable_substeps(eigenvalues: np.ndarray, dt_s: float, margin: float = 0.5) -> StepStability:
    """RK4 sub-steps per dt_s so that dt_sub |lambda| <= margin * radius(arg lambda) for every lambda."""
    if not dt_s > 0 or not math.isfinite(dt_s):
        raise ValueError(f"dt_s: must be a positive finite step in s, got {dt_s!r}")
    if not 0 < margin <= 1:
        raise ValueError(f"margin: must lie in (0, 1], got {margin!r}")
    lam = np.asarray(eigenvalues, dtype=complex).ravel()
    lam = lam[np.abs(lam) > 0]
    if lam.size == 0:
        return StepStability(dt_s, 1, 0.0, 0.0, 0.0, margin)
    # the boundary radius varies smoothly with the angle: evaluate it on the distinct angles only
    angles = np.round(np.abs(np.angle(lam)), 6)
    radius = {a: rk4_stability_radius(a) for a in np.unique(angles)}
    ratio_per_dt = np.abs(lam) / np.array([radius[a] for a in angles])  # 1/s
    worst = float(ratio_per_dt.max())
    substeps = max(1, math.ceil(dt_s * worst / margin - 1e-12))
    h = dt_s / substeps
    return StepStability(dt_s, substeps, float(np.abs(lam).max()), h * float(np.abs(lam).max()), h * worst, margin)


def integrate_reference(fun: Callable[[float, np.ndarray], np.ndarray], t_span: tuple[float, float],
                        x0: np.ndarray, t_eval: np.ndarray | None = None, method: str = "DOP853",
                        rtol: float = 1e-10, atol: float = 1e-12, max_step: float = math.inf):
    """Adaptive reference solution of x_t = fun(t, x) (scipy solve_ivp); returns (t, X (len(t), n), stats).

    method 'DOP853' (explicit, 8th order) or 'Radau' (implicit, 5th order, for stiff variants).
    stats = {'nfev', 'method', 'rtol', 'atol'}. Raises RuntimeError if the solver fails.
    """
    if method not in ("DOP853", "Radau", "RK45", "LSODA", "BDF"):
        raise ValueError(f"method: expected DOP853 or Radau, got {method!r}")
    if not (rtol > 0 and atol > 0):
        raise ValueError(f"rtol/atol: must be positive, got {rtol!r}, {atol!r}")
    sol = solve_ivp(fun, t_span, np.asarray(x0, float), method=method, t_eval=t_eval, rtol=rtol, atol=atol,
                    max_step=max_step)
    if not sol.success:
        raise RuntimeError(f"reference integrator ({method}) failed: {sol.message}")
    stats = {"nfev": int(sol.nfev), "method": method, "rtol": rtol, "atol": atol}
    return sol.t, sol.y.T, stats
