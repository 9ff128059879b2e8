"""The assembled aeroelastic system: structure + any aerodynamic model, through one path.

State x = [eta (n), eta_t (n), x_a (n_a)], inputs u = [beta (F), beta_t (F), beta_tt (F), w_g] (rad, rad/s,
rad/s^2, and the vertical gust velocity m/s, `wing_sim.aero.gust`; its two Kuessner states end x_a).
With the aerodynamic operator of `wing_sim.aero.base` the equations are

  (M0 + M_nl(eta) - Mq) eta_tt = -(C0 - Cq) eta_t - (K0 - Kq) eta + E x_a + Fu u - f_nl(eta, eta_t)
  x_a_t = A x_a + B0 eta + B1 eta_t + B2 eta_tt + Bu u

(seed Eq. 26 in first-order form; M_nl, f_nl from the nonlinear beam when it is switched on).
The linear system x_t = A(U) x + B(U) u, y = C x gives tip deflection (m) and twist (rad) and their
rates, for flutter analysis and control design.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field

import numpy as np

from wing_sim.aero.base import AeroModel, AeroSystem, join
from wing_sim.aero.gust import GUST_INPUT_LABEL, kussner_gust_model
from wing_sim.structure.galerkin import Structure, build_structure
from wing_sim.wing import TypicalSection, Wing

__all__ = ["AeroelasticModel", "LinearSystem", "build_model", "AERO_MODELS", "NODE_AERO_MODELS", "AeroModelEntry"]

@dataclass(frozen=True)
class AeroModelEntry:
    """Where an aerodynamic model lives: module, factory function, and whether the ROS node offers it.

    The module may offer `breakpoints_m(wing, **options)` for quadrature edges (element boundaries).
    node: the real-time node's `aero_model` parameter accepts it (Peters-He 3D is offline only).
    """

    module: str
    factory: str
    node: bool


# The one list of aerodynamic models (the CLI's --aero choices, the node's aero_model values).
AERO_MODELS = {
    "wagner": AeroModelEntry("wing_sim.aero.wagner", "wagner_model", node=True),
    "peters2d": AeroModelEntry("wing_sim.aero.peters2d", "peters2d_model", node=True),
    "peters3d": AeroModelEntry("wing_sim.aero.peters3d", "peters3d_model", node=False),
}
NODE_AERO_MODELS = tuple(name for name, entry in AERO_MODELS.items() if entry.node)


@dataclass(frozen=True)
class LinearSystem:
    """x_t = A x + B u, y = C x + D u, with labels for states, inputs and outputs (plain arrays)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_labels: tuple[str, ...]
    input_labels: tuple[str, ...]
    output_labels: tuple[str, ...]
    airspeed_mps: float


@dataclass(frozen=True)
class AeroelasticModel:
    """A structure coupled to an aerodynamic model; `nonlinear` is a NonlinearBeam or None."""

    structure: Structure
    aero: AeroModel
    model: Wing | TypicalSection
    nonlinear: object | None = None
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_modes(self) -> int:
        return self.structure.n_modes

    @property
    def n_aero_states(self) -> int:
        return self.aero.n_states

    @property
    def n_flaps(self) -> int:
        return self.structure.basis.n_flaps

    @property
    def n_states(self) -> int:
        return 2 * self.n_modes + self.n_aero_states

    @property
    def n_inputs(self) -> int:
        """Inputs u of the assembled operator (columns of Fu, Bu): 3F flap inputs first, then any others."""
        return self.aero.n_inputs

    @property
    def gust_input(self) -> int:
        """Index of the vertical gust velocity w_g (m/s) in the inputs u (after the 3F flap inputs)."""
        return 3 * self.n_flaps

    @property
    def gust_states(self) -> np.ndarray:
        """Indices into the aerodynamic states x_a of the Kuessner gust states z_j (m/s; `aero.gust`)."""
        return np.array([k for k, label in enumerate(self.aero.state_labels) if label.startswith("kussner_")], dtype=int)

    @property
    def mode_names(self) -> tuple[str, ...]:
        basis = self.structure.basis
        return tuple(f"bending_{k + 1}" for k in range(basis.n_bending)) + tuple(
            f"torsion_{j + 1}" for j in range(basis.n_torsion))

    @property
    def state_labels(self) -> tuple[str, ...]:
        names = self.mode_names
        return names + tuple(f"{m}_rate" for m in names) + self.aero.state_labels

    @property
    def input_labels(self) -> tuple[str, ...]:
        F = range(self.n_flaps)
        flaps = tuple(f"flap_{f + 1}_rad" for f in F) + tuple(f"flap_{f + 1}_rate_rad_s" for f in F) + tuple(
            f"flap_{f + 1}_accel_rad_s2" for f in F)
        return flaps + (GUST_INPUT_LABEL,)

    def output_matrix(self) -> np.ndarray:
        """(4, n_states) map to [tip deflection m, tip twist rad, their rates m/s, rad/s]."""
        basis, n = self.structure.basis, self.n_modes
        tip = np.zeros((2, n))
        tip[0, : basis.n_bending] = basis.tip_phi
        tip[1, basis.n_bending:] = basis.tip_theta
        C = np.zeros((4, self.n_states))
        C[:2, :n] = tip
        C[2:, n: 2 * n] = tip
        return C

    def aero_at(self, airspeed_mps: float) -> AeroSystem:
        """Aerodynamic operator at U, cached per airspeed value."""
        key = float(airspeed_mps)
        system = self._cache.get(key)
        if system is None:
            if len(self._cache) > 64:
                self._cache.clear()
            system = self._cache[key] = self.aero.at(key)
        return system

    def linear_system(self, airspeed_mps: float) -> LinearSystem:
        """Linearisation about the undeformed state at airspeed U (m/s)."""
        s, a, n = self.structure, self.aero_at(airspeed_mps), self.n_modes
        minv = np.linalg.inv(s.mass - a.Mq)
        acc = minv @ np.hstack([a.Kq - s.stiffness, a.Cq - s.damping, a.E])  # eta_tt = acc @ x + accu @ u
        accu = minv @ a.Fu
        na = self.n_aero_states
        A = np.zeros((self.n_states, self.n_states))
        A[:n, n: 2 * n] = np.eye(n)
        A[n: 2 * n] = acc
        A[2 * n:] = np.hstack([a.B0, a.B1, a.A]) + a.B2 @ acc
        B = np.vstack([np.zeros((n, accu.shape[1])), accu, a.Bu + a.B2 @ accu])
        C = self.output_matrix()
        assert A.shape[0] == 2 * n + na
        return LinearSystem(A, B, C, np.zeros((C.shape[0], B.shape[1])), self.state_labels, self.input_labels,
                            ("tip_deflection_m", "tip_twist_rad", "tip_deflection_rate_mps", "tip_twist_rate_rad_s"),
                            float(airspeed_mps))

    def derivative(self, x: np.ndarray, airspeed_mps: float, u: np.ndarray | None = None) -> np.ndarray:
        """x_t of the full (nonlinear when enabled) system at airspeed U and flap inputs u."""
        s, a, n = self.structure, self.aero_at(airspeed_mps), self.n_modes
        eta, eta_d, xa = x[:n], x[n: 2 * n], x[2 * n:]
        u = np.zeros(self.n_inputs) if u is None else u
        mass = s.mass - a.Mq
        force = (a.Cq - s.damping) @ eta_d + (a.Kq - s.stiffness) @ eta + a.E @ xa + a.Fu @ u
        if self.nonlinear is not None:
            mass = mass + self.nonlinear.inertia_matrix(eta)
            force = force - self.nonlinear.forces(eta, eta_d)
        eta_dd = np.linalg.solve(mass, force)
        xa_d = a.A @ xa + a.B0 @ eta + a.B1 @ eta_d + a.B2 @ eta_dd + a.Bu @ u
        return np.concatenate([eta_d, eta_dd, xa_d])


def _aero_factory(name: str):
    if name not in AERO_MODELS:
        raise ValueError(f"aero_model: unknown model {name!r} (known: {', '.join(AERO_MODELS)})")
    entry = AERO_MODELS[name]
    module = importlib.import_module(entry.module)
    return module, getattr(module, entry.factory)


def build_model(model: Wing | TypicalSection, bending_modes: int = 1, torsion_modes: int = 1,
                aero_model: str = "wagner", nonlinear_stiffness: bool = False, nonlinear_inertia: bool = False,
                damping_ratio: float | None = None, **aero_options) -> AeroelasticModel:
    """Assemble a wing (P = bending_modes, Q = torsion_modes) or section with the named aerodynamics.

    aero_options go to the aerodynamic factory (e.g. states=8, elements=5 for peters2d). Every model
    carries the vertical-gust lift (`wing_sim.aero.gust`): two Kuessner states after the model's own
    and the gust velocity w_g (m/s) as the last input.
    """
    module, factory = _aero_factory(aero_model)
    breakpoints = ()
    if isinstance(model, Wing) and hasattr(module, "breakpoints_m"):
        breakpoints = module.breakpoints_m(model, **aero_options)
    structure = build_structure(model, bending_modes, torsion_modes, damping_ratio, breakpoints)
    aero = factory(structure, model.flaps, model.air_density_kg_m3, **aero_options)
    aero = join(aero, kussner_gust_model(structure.basis, model.air_density_kg_m3))
    nonlinear = None
    if nonlinear_stiffness or nonlinear_inertia:
        if not isinstance(model, Wing):
            raise ValueError("nonlinear terms apply to a cantilever wing, not a typical section")
        from wing_sim.structure.nonlinear import NonlinearBeam

        nonlinear = NonlinearBeam(model, structure.basis, stiffness=nonlinear_stiffness, inertia=nonlinear_inertia)
    return AeroelasticModel(structure, aero, model, nonlinear)
