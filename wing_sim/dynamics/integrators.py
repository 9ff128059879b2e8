"""Time integration of the aeroelastic equations: a fixed-step RK4 for real time, an adaptive reference.

The system integrated is the first-order form of seed Eq. 26 (see `wing_sim.dynamics.aeroelastic`), state
x = [eta, eta_t, x_a], flap inputs u = [beta (rad), beta_t (rad/s), beta_tt (rad/s^2)] per flap:

  (M0 + M4(eta) - Mq(U)) eta_tt = (Kq(U) - K0) eta + (Cq(U) - C0) eta_t + E(U) x_a + Fu(U) u - f_nl(eta, eta_t)
  x_a_t = A(U) x_a + B0(U) eta + B1(U) eta_t + B2(U) eta_tt + Bu(U) u

`AeroelasticRHS` evaluates this right-hand side from arrays precomputed out of the model's public
data (the aerodynamic U-polynomial coefficients, the structure, the NonlinearBeam tensor matrices),
with preallocated work buffers: it equals `AeroelasticModel.derivative` to rounding, at a fraction
of its cost. Airspeed changes rebuild the operator from its U^0, U^1, U^2 parts (a few array adds).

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
from scipy.linalg import lapack

__all__ = [
    "AeroelasticRHS", "RK4", "StepStability", "rk4_amplification", "rk4_stability_radius",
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


class AeroelasticRHS:
    """Fast right-hand side x_t = f(x; U, u) of an `AeroelasticModel`, with preallocated buffers.

    aerodynamics=False drops every aerodynamic term (the bare, possibly nonlinear, beam in vacuo: the
    aerodynamic states then stay at zero); damping=False drops structural damping. Call
    `set_airspeed(U)` (m/s) before evaluating; `input_forcing(u)` turns a flap input vector u (3F)
    into the forcing vector that `evaluate` takes.
    """

    def __init__(self, model, aerodynamics: bool = True, damping: bool = True):
        s = model.structure
        self.model = model
        self.n = n = s.n_modes
        self.P = s.basis.n_bending
        self.Q = s.basis.n_torsion
        self.na = na = model.n_aero_states
        self.n_states = N = 2 * n + na
        self.n_inputs = nu = model.n_inputs
        coeffs = model.aero.coefficients
        # U-polynomial parts (p = 0, 1, 2) of the mass, the state map G and the input map H
        self._mass = [np.zeros((n, n)) for _ in range(3)]
        self._G = [np.zeros((n + na, N)) for _ in range(3)]
        self._H = [np.zeros((n + na, nu)) for _ in range(3)]
        self._B2 = [np.zeros((na, n)) for _ in range(3)]
        self._mass[0] += s.mass
        self._G[0][:n, :n] -= s.stiffness
        if damping:
            self._G[0][:n, n:2 * n] -= s.damping
        if aerodynamics:
            for p, c in enumerate(coeffs):
                self._mass[p] -= c.Mq
                self._G[p][:n] += np.hstack([c.Kq, c.Cq, c.E])
                self._G[p][n:] += np.hstack([c.B0, c.B1, c.A])
                self._H[p][:n] += c.Fu
                self._H[p][n:] += c.Bu
                self._B2[p] += c.B2
        self._has_B2 = any(np.any(b) for b in self._B2)
        # LAPACK's Cholesky solve reads one triangle only: use it only for a symmetric mass matrix
        self._symmetric = all(np.allclose(m, m.T, rtol=0, atol=1e-13 * max(np.abs(m).max(), 1e-300)) for m in self._mass)
        self.airspeed_mps = math.nan
        self.mass = np.zeros((n, n))
        self.G = np.zeros((n + na, N))
        self.H = np.zeros((n + na, nu))
        self.B2 = np.zeros((na, n))
        self._minv = np.zeros((n, n))
        self._g = np.zeros(n + na)
        self._eta_dd = np.zeros(n)
        self._tmp = np.zeros(n + na)
        self._setup_nonlinear(model.nonlinear)

    # -- nonlinear beam: one matrix acting on the outer product of y = [q, p, q_d] with itself -------
    def _setup_nonlinear(self, beam) -> None:
        self.nonlinear = beam is not None and bool(beam.stiffness or beam.inertia)
        self.state_mass = bool(self.nonlinear and beam.inertia)
        if not self.nonlinear:
            return
        P, Q, n = self.P, self.Q, self.n
        p2, q2, m = P * P, Q * Q, n + P  # y = x[:n + P] = [q (P), p (Q), q_d (P)]
        block = lambda lo, size: (np.arange(lo, lo + size)[:, None] * m + np.arange(lo, lo + size)[None, :]).ravel()
        cols_qq, cols_pp, cols_qdqd = block(0, P), block(P, Q), block(n, P)
        # rows: [k (P^2): coefficient matrix of q in f_q | x (Q^2): of p in f_p | M4 (P^2)]
        W = np.zeros((2 * p2 + q2, m * m))
        W[:p2, cols_qdqd] = beam.inertia_pairs
        W[:p2, cols_qq] = beam.bending_stiffness
        W[:p2, cols_pp] = beam.mixed_stiffness.T
        W[p2:p2 + q2, cols_qq] = beam.mixed_stiffness
        W[p2 + q2:, cols_qq] = beam.inertia_cross
        self._W = W
        self._yy = np.zeros((m, m))
        self._yy_flat = self._yy.reshape(-1)
        self._r = np.zeros(2 * p2 + q2)
        self._rk = self._r[:p2].reshape(P, P)
        self._rx = self._r[p2:p2 + q2].reshape(Q, Q)
        self._rm = self._r[p2 + q2:].reshape(P, P)
        self._fnl = np.zeros(n)
        self._mtot = np.zeros((n, n), order="F")

    def set_airspeed(self, airspeed_mps: float) -> None:
        """Build the operator at airspeed U (m/s); a no-op when U is unchanged."""
        U = float(airspeed_mps)
        if U == self.airspeed_mps:
            return
        if not math.isfinite(U) or U < 0:
            raise ValueError(f"airspeed_mps: must be finite and non-negative, got {airspeed_mps!r}")
        for target, parts in ((self.mass, self._mass), (self.G, self._G), (self.H, self._H), (self.B2, self._B2)):
            np.multiply(parts[2], U * U, out=target)
            target += parts[0]
            target += U * parts[1]
        if not self.state_mass:  # with a state-dependent mass each evaluation solves instead
            self._minv[...] = np.linalg.inv(self.mass)
        self.airspeed_mps = U

    def input_forcing(self, u: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Forcing vector H(U) u (n + n_a) of inputs u = [beta, beta_t, beta_tt (3F), w_g m/s]."""
        out = np.zeros(self.n + self.na) if out is None else out
        if self.n_inputs:
            np.dot(self.H, u, out=out)
        else:
            out[:] = 0.0
        return out

    def nonlinear_terms(self, x: np.ndarray) -> np.ndarray:
        """f_nl(eta, eta_d) of state x into an internal buffer (and M4(q) into self._rm); returns f_nl (n,)."""
        P, n = self.P, self.n
        y = x[:n + P]
        np.multiply.outer(y, y, out=self._yy)
        np.dot(self._W, self._yy_flat, out=self._r)
        np.dot(self._rk, x[:P], out=self._fnl[:P])
        np.dot(self._rx, x[P:n], out=self._fnl[P:])
        return self._fnl

    def evaluate(self, x: np.ndarray, forcing: np.ndarray, out: np.ndarray) -> np.ndarray:
        """out = x_t for state x (n_states) and forcing = input_forcing(u); returns out."""
        n = self.n
        g = self._g
        np.dot(self.G, x, out=g)
        g += forcing
        eta_dd = self._eta_dd
        if self.nonlinear:
            g[:n] -= self.nonlinear_terms(x)
        if self.state_mass:
            m = self._mtot
            m[...] = self.mass
            m[:self.P, :self.P] += self._rm
            info = 1
            if self._symmetric:
                _, sol, info = lapack.dposv(m, g[:n], lower=0, overwrite_a=1, overwrite_b=0)
            if info != 0:  # not positive definite (cannot happen for a physical mass): general solve
                m[...] = self.mass
                m[:self.P, :self.P] += self._rm
                sol = np.linalg.solve(m, g[:n])
            eta_dd[:] = sol
        else:
            np.dot(self._minv, g[:n], out=eta_dd)
        out[:n] = x[n:2 * n]
        out[n:2 * n] = eta_dd
        out[2 * n:] = g[n:]
        if self._has_B2:
            out[2 * n:] += self.B2 @ eta_dd
        return out

    def __call__(self, x: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """Convenience: x_t (a new array) at the current airspeed with inputs u (3F) or none."""
        forcing = self.input_forcing(np.zeros(self.n_inputs) if u is None else np.asarray(u, float))
        return self.evaluate(np.asarray(x, float), forcing, np.empty(self.n_states))

    def linear_eigenvalues(self, airspeed_mps: float) -> np.ndarray:
        """Eigenvalues (1/s) of the linearisation of this right-hand side about x = 0 at U."""
        self.set_airspeed(airspeed_mps)
        n = self.n
        acc = np.linalg.solve(self.mass, self.G[:n])
        A = np.zeros((self.n_states, self.n_states))
        A[:n, n:2 * n] = np.eye(n)
        A[n:2 * n] = acc
        A[2 * n:] = self.G[n:] + self.B2 @ acc
        return np.linalg.eigvals(A)


class RK4:
    """Classical 4th-order Runge-Kutta step for `AeroelasticRHS`, allocation-free after construction.

    The inputs are sampled at the step's start, middle and end (forcing vectors f0, fm, f1), so a
    smoothly varying flap input keeps the method's accuracy; the airspeed is held over a step.
    """

    order = RK4_ORDER

    def __init__(self, rhs: AeroelasticRHS):
        self.rhs = rhs
        n = rhs.n_states
        self.k1, self.k2, self.k3, self.k4 = (np.zeros(n) for _ in range(4))
        self.xs = np.zeros(n)

    def step(self, x: np.ndarray, h: float, f0: np.ndarray, fm: np.ndarray, f1: np.ndarray) -> None:
        """Advance x (in place) by h seconds."""
        f, xs = self.rhs.evaluate, self.xs
        k1, k2, k3, k4 = self.k1, self.k2, self.k3, self.k4
        f(x, f0, k1)
        np.multiply(k1, 0.5 * h, out=xs)
        xs += x
        f(xs, fm, k2)
        np.multiply(k2, 0.5 * h, out=xs)
        xs += x
        f(xs, fm, k3)
        np.multiply(k3, h, out=xs)
        xs += x
        f(xs, f1, k4)
        k2 += k3
        k2 *= 2.0
        k1 += k2
        k1 += k4
        k1 *= h / 6.0
        x += k1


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
