"""Flap actuators: 2nd-order servo with rate limit and saturation, one per flap (docs/model.md).

For each flap, with natural frequency w = Flap.bandwidth_rad_s and damping ratio zeta (0.7):

    beta_tt = w^2 (sat(beta_c) - beta) - 2 zeta w beta_t,   |beta_t| <= Flap.rate_limit_rad_s,
    |beta| <= Flap.limit_rad,   sat(beta_c) = clip(beta_c, -limit, +limit)

The linear part is advanced with its exact zero-order-hold discretisation (matrix exponential, so
any step is stable); then the rate and position limits are applied. The acceleration reported is
the servo law at the limited state, set to zero where a limit holds the motion (rate at its limit
and accelerating further, or deflection at its stop and moving further out). Units: rad, rad/s, rad/s^2.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from wing_sim.wing import Flap

__all__ = ["FlapActuator", "ACTUATOR_DAMPING_RATIO", "with_actuators"]

ACTUATOR_DAMPING_RATIO = 0.7


class FlapActuator:
    """Bank of F flap servos; `advance(command_rad, dt_s)` moves them, `inputs()` gives u = [beta, beta_t, beta_tt]."""

    def __init__(self, flaps: tuple[Flap, ...], damping_ratio: float = ACTUATOR_DAMPING_RATIO):
        if not 0 < damping_ratio:
            raise ValueError(f"damping_ratio: must be positive, got {damping_ratio!r}")
        self.flaps = tuple(flaps)
        self.n_flaps = F = len(self.flaps)
        self.damping_ratio = float(damping_ratio)
        self.omega_rad_s = np.array([f.bandwidth_rad_s for f in self.flaps], dtype=float)
        self.limit_rad = np.array([f.limit_rad for f in self.flaps], dtype=float)
        self.rate_limit_rad_s = np.array([f.rate_limit_rad_s for f in self.flaps], dtype=float)
        self.beta = np.zeros(F)
        self.beta_t = np.zeros(F)
        self.beta_tt = np.zeros(F)
        self.command_rad = np.zeros(F)
        self._u = np.zeros(3 * F)
        self._discrete: dict[float, tuple[np.ndarray, ...]] = {}

    def reset(self) -> None:
        """All flaps at rest at zero deflection, zero command."""
        for a in (self.beta, self.beta_t, self.beta_tt, self.command_rad):
            a[:] = 0.0

    def _transition(self, dt_s: float):
        """Per-flap ZOH discretisation (a11, a12, a21, a22, g1, g2) of [beta, beta_t] over dt_s."""
        out = self._discrete.get(dt_s)
        if out is None:
            F = self.n_flaps
            coeffs = np.zeros((6, F))
            for f, w in enumerate(self.omega_rad_s):
                # augmented [beta, beta_t, beta_c]: exact ZOH of the command
                a = np.array([[0.0, 1.0, 0.0], [-w * w, -2 * self.damping_ratio * w, w * w], [0.0, 0.0, 0.0]])
                e = expm(a * dt_s)
                coeffs[:, f] = e[0, 0], e[0, 1], e[1, 0], e[1, 1], e[0, 2], e[1, 2]
            if len(self._discrete) > 8:
                self._discrete.clear()
            out = self._discrete[dt_s] = tuple(coeffs)
        return out

    def saturate(self, command_rad: np.ndarray) -> np.ndarray:
        """Commanded deflections clipped to each flap's limit_rad (a new array)."""
        return np.clip(command_rad, -self.limit_rad, self.limit_rad)

    def advance(self, command_rad: np.ndarray, dt_s: float) -> None:
        """Hold `command_rad` (F,) for dt_s seconds and move the servos (in place).

        Plain float arithmetic per flap (F is small): a few microseconds per call, no allocation.
        """
        if self.n_flaps == 0:
            return
        if not dt_s > 0:
            raise ValueError(f"dt_s: must be positive, got {dt_s!r}")
        a11, a12, a21, a22, g1, g2 = self._transition(float(dt_s))
        zeta2 = 2.0 * self.damping_ratio
        for f in range(self.n_flaps):
            limit, rate_limit, w = float(self.limit_rad[f]), float(self.rate_limit_rad_s[f]), float(self.omega_rad_s[f])
            cmd = min(max(float(command_rad[f]), -limit), limit)
            b0, r0 = float(self.beta[f]), float(self.beta_t[f])
            if cmd == b0 and r0 == 0.0 and self.beta_tt[f] == 0.0:
                self.command_rad[f] = cmd
                continue  # at rest on its command
            beta = a11[f] * b0 + a12[f] * r0 + g1[f] * cmd
            rate = a21[f] * b0 + a22[f] * r0 + g2[f] * cmd
            rate = min(max(rate, -rate_limit), rate_limit)
            travel = rate_limit * dt_s  # a rate limit active over the step caps the travel too
            beta = min(max(beta, b0 - travel), b0 + travel)
            if abs(beta) >= limit:
                beta = math.copysign(limit, beta)
                if rate * beta > 0:
                    rate = 0.0
            acc = w * w * (cmd - beta) - zeta2 * w * rate
            if (abs(rate) >= rate_limit and acc * rate > 0) or (abs(beta) >= limit and acc * beta > 0):
                acc = 0.0
            self.command_rad[f], self.beta[f], self.beta_t[f], self.beta_tt[f] = cmd, beta, rate, acc

    def settled_on(self, command_rad: np.ndarray) -> bool:
        """True when every servo rests on its (saturated) command: advancing it would change nothing."""
        for f in range(self.n_flaps):
            limit = self.limit_rad[f]
            cmd = min(max(float(command_rad[f]), -limit), limit)
            if cmd != self.beta[f] or self.beta_t[f] != 0.0 or self.beta_tt[f] != 0.0:
                return False
        return True

    def derivative(self, beta: np.ndarray, rate: np.ndarray, command_rad: np.ndarray) -> np.ndarray:
        """Continuous-time servo law: (beta_t, beta_tt) (2F) at (beta, rate) under command (for adaptive solvers).

        The same law as `advance`: the command saturated; the rate held at its limit (beta_tt = 0) while
        the law would push it further; the deflection held at its stop while moving further out.
        """
        F = self.n_flaps
        cmd = np.clip(np.asarray(command_rad, float), -self.limit_rad, self.limit_rad)
        w = self.omega_rad_s
        rate = np.clip(rate, -self.rate_limit_rad_s, self.rate_limit_rad_s)
        acc = w * w * (cmd - beta) - 2.0 * self.damping_ratio * w * rate
        acc[(np.abs(rate) >= self.rate_limit_rad_s) & (acc * rate > 0)] = 0.0
        stop = (np.abs(beta) >= self.limit_rad) & (rate * beta >= 0)
        beta_t = np.where(stop, 0.0, rate)
        acc[stop & (acc * beta > 0)] = 0.0
        out = np.empty(2 * F)
        out[:F], out[F:] = beta_t, acc
        return out

    def inputs(self, out: np.ndarray | None = None) -> np.ndarray:
        """u = [beta (F) rad, beta_t (F) rad/s, beta_tt (F) rad/s^2] of the current servo state (into the first
        3F entries of `out`, which may be longer: the model's further inputs are left as they are)."""
        out = self._u if out is None else out
        F = self.n_flaps
        out[:F] = self.beta
        out[F:2 * F] = self.beta_t
        out[2 * F:3 * F] = self.beta_tt
        return out


def with_actuators(system, flaps, damping_ratio: float = ACTUATOR_DAMPING_RATIO):
    """The linear system driven through the servos: (A, B, C, D) with the flap commands (rad) as inputs.

    Appends [beta, beta_t] per flap with beta_tt = w^2 (beta_cmd - beta) - 2 zeta w beta_t (the
    linear part of `FlapActuator`, no rate or position limits). system: anything with A, B, C, D
    (a `LinearSystem`) whose first 3F inputs are [beta, beta_t, beta_tt]; a D that feeds those
    through (e.g. an accelerometer output) is carried into C and D. Inputs of the result: the F flap
    commands (rad), then the plant's inputs after its 3F flap inputs unchanged (the gust velocity w_g, m/s).
    """
    A, B, C, D = system.A, system.B, system.C, system.D
    n, F = A.shape[0], len(flaps)
    B_f, B_rest, D_f, D_rest = B[:, :3 * F], B[:, 3 * F:], D[:, :3 * F], D[:, 3 * F:]
    if F == 0:
        return A, B_rest, C, D_rest
    w = np.array([f.bandwidth_rad_s for f in flaps])
    act_A = np.block([[np.zeros((F, F)), np.eye(F)], [-np.diag(w**2), -np.diag(2.0 * damping_ratio * w)]])
    act_B = np.vstack([np.zeros((F, F)), np.diag(w**2)])
    # plant input u = [beta, beta_t, beta_tt] = [x1, x2, act_A[F:] x + act_B[F:] cmd]
    u_of_x = np.vstack([np.eye(2 * F), act_A[F:]])
    u_of_cmd = np.vstack([np.zeros((2 * F, F)), act_B[F:]])
    A_aug = np.block([[A, B_f @ u_of_x], [np.zeros((2 * F, n)), act_A]])
    B_aug = np.block([[B_f @ u_of_cmd, B_rest], [act_B, np.zeros((2 * F, B_rest.shape[1]))]])
    return A_aug, B_aug, np.hstack([C, D_f @ u_of_x]), np.hstack([D_f @ u_of_cmd, D_rest])
