"""The one interface every aerodynamic model offers the structure.

An aerodynamic model is linear in the structural kinematics and in its own states. Given the
generalized coordinates eta (n), their rates and accelerations, the flap inputs
u = [beta (F) rad, beta_dot (F) rad/s, beta_ddot (F) rad/s^2] and its states x_a (n_a), it returns
the generalized aerodynamic loads and its own state derivatives:

    loads   Q      = Mq eta_dd + Cq eta_d + Kq eta + E x_a + Fu u        (N for bending, N m for torsion)
    states  x_a_d  = A x_a + B0 eta + B1 eta_d + B2 eta_dd + Bu u

Every matrix is a polynomial of degree <= 2 in the airspeed U (m/s), stored as its U^0, U^1, U^2
coefficients, so that a time-varying U costs a few additions per step. Wagner, Peters 2D and
Peters-He 3D all return this form; the assembly (`wing_sim.dynamics.aeroelastic`) couples any of them to the
structure through the same path.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

__all__ = ["AeroSystem", "AeroModel", "airspeed_polynomial", "zero_system", "check_count", "join"]


@dataclass(frozen=True)
class AeroSystem:
    """Aerodynamic operator matrices (see module docstring) at one airspeed, or one U-power of them."""

    Mq: np.ndarray  # (n, n)
    Cq: np.ndarray  # (n, n)
    Kq: np.ndarray  # (n, n)
    E: np.ndarray   # (n, n_a)
    Fu: np.ndarray  # (n, n_u): 3F flap inputs, then any appended (the gust velocity)
    A: np.ndarray   # (n_a, n_a)
    B0: np.ndarray  # (n_a, n)
    B1: np.ndarray  # (n_a, n)
    B2: np.ndarray  # (n_a, n)
    Bu: np.ndarray  # (n_a, n_u)

    def __add__(self, other: AeroSystem) -> AeroSystem:
        return AeroSystem(*(getattr(self, f.name) + getattr(other, f.name) for f in fields(self)))

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    def evaluate(self, eta, eta_d, eta_dd, x_a, u):
        """Loads and state derivatives for given kinematics (arrays as in the module docstring)."""
        loads = self.Mq @ eta_dd + self.Cq @ eta_d + self.Kq @ eta + self.E @ x_a + self.Fu @ u
        rates = self.A @ x_a + self.B0 @ eta + self.B1 @ eta_d + self.B2 @ eta_dd + self.Bu @ u
        return loads, rates


def zero_system(n: int, n_states: int, n_flaps: int) -> AeroSystem:
    """All-zero operator of the given sizes (building block for the polynomial coefficients)."""
    z = np.zeros
    nu = 3 * n_flaps
    return AeroSystem(z((n, n)), z((n, n)), z((n, n)), z((n, n_states)), z((n, nu)),
                      z((n_states, n_states)), z((n_states, n)), z((n_states, n)), z((n_states, n)), z((n_states, nu)))


@dataclass(frozen=True)
class AeroModel:
    """An aerodynamic model bound to one basis: its name, state count and U-polynomial coefficients.

    coefficients[p] multiplies U**p (p = 0, 1, 2). state_labels names each aerodynamic state.
    """

    name: str
    coefficients: tuple[AeroSystem, AeroSystem, AeroSystem]
    state_labels: tuple[str, ...] = ()

    @property
    def n_states(self) -> int:
        return self.coefficients[0].n_states

    @property
    def n_inputs(self) -> int:
        """Columns of Fu and Bu: the 3F flap inputs, then any further inputs the model appends."""
        return self.coefficients[0].Fu.shape[1]

    def at(self, airspeed_mps: float) -> AeroSystem:
        """The operator at airspeed U (m/s)."""
        return AeroSystem(*(airspeed_polynomial([getattr(c, f.name) for c in self.coefficients], airspeed_mps)
                            for f in fields(AeroSystem)))


def airspeed_polynomial(coefficients, airspeed_mps: float, out: np.ndarray | None = None) -> np.ndarray:
    """c0 + U c1 + U^2 c2 for the U-power coefficients (c0, c1, c2) of one operand (arrays of one shape).

    The one evaluation of the airspeed polynomial: `AeroModel.at` uses it per matrix, the compiled
    kernel (`wing_sim.dynamics.kernel`) on its packed operands. out: written in place if given.
    """
    c0, c1, c2 = coefficients
    U = float(airspeed_mps)
    out = np.multiply(c1, U, out=out)
    out += c0
    out += c2 * (U * U)
    return out


def check_count(name: str, value, low: int, high: int | None = None) -> int:
    """An integer option of an aerodynamic model (state, element, harmonic counts) in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low or (
            high is not None and value > high):
        bounds = f"in {low}..{high}" if high is not None else f">= {low}"
        raise ValueError(f"{name}: expected an integer {bounds}, got {value!r}")
    return int(value)


def join(first: AeroModel, second: AeroModel) -> AeroModel:
    """One operator of two models acting on the same structure: states [x_a1, x_a2], inputs [u1, u2].

    Structural-kinematics loads add (Mq, Cq, Kq), each model's states load through its own E and are
    driven by its own inputs (Bu block-diagonal); the name is the first model's.
    """
    def combine(a: AeroSystem, b: AeroSystem) -> AeroSystem:
        zeros = np.zeros
        return AeroSystem(
            Mq=a.Mq + b.Mq, Cq=a.Cq + b.Cq, Kq=a.Kq + b.Kq, E=np.hstack([a.E, b.E]), Fu=np.hstack([a.Fu, b.Fu]),
            A=np.block([[a.A, zeros((a.n_states, b.n_states))], [zeros((b.n_states, a.n_states)), b.A]]),
            B0=np.vstack([a.B0, b.B0]), B1=np.vstack([a.B1, b.B1]), B2=np.vstack([a.B2, b.B2]),
            Bu=np.block([[a.Bu, zeros((a.n_states, b.Fu.shape[1]))], [zeros((b.n_states, a.Fu.shape[1])), b.Bu]]))

    coefficients = tuple(combine(a, b) for a, b in zip(first.coefficients, second.coefficients))
    return AeroModel(first.name, coefficients, first.state_labels + second.state_labels)
