"""Flutter-suppression design: LQG on the measured outputs of the sampled, actuator-augmented plant.

The design plant at airspeed U (m/s) and node step dt_s (s), built with python-control:

  continuous: the linearised wing (`AeroelasticModel.linear_system`) with each flap's servo appended
  (`actuator.with_actuators`): state [x, beta, beta_t], input beta_cmd (rad);
  sampled: zero-order hold over one tick (`control.sample_system`), plus one state c_prev holding the
  command of the previous tick, because the measurement of tick k (`sensors.SensorModel`) sees the
  servo acceleration w^2 (c_prev - beta) - ... of the command that tick applied:

      s[k+1] = Ad s[k] + Bd c[k],   c_prev[k+1] = c[k]
      y[k]   = Cy s[k] + Dy c_prev[k]          (sensors.SENSOR_NAMES)
      z[k]   = tip deflection (m), tip twist (rad)

  The command c[k] computed from y[k] is applied over the next tick (k -> k+1): the one-tick
  input delay of the node's loop (and of `closed_loop.run_closed_loop`).

LQG (`control.dlqr`, `control.dlqe`; python-control falls back to scipy's Riccati solvers when
slycot is missing): state feedback minimising sum z' Wz z + r c^2 (+ a tiny state weight), and a
current-estimate Kalman filter with process noise on the command (w_cmd, rad^2) and on the first
bending and torsion rates (w_modal), measurement noise variances per sensor. The controller is
the estimator with the state feedback: x_c = predicted plant state, u = -K x_hat[k|k].
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from wing_sim.control.controller import DiscreteController
from wing_sim.control.sensors import SENSOR_NAMES, SensorModel
from wing_sim.dynamics.actuator import with_actuators

__all__ = ["LQGWeights", "DesignPlant", "design_plant", "design_lqg"]


@dataclass(frozen=True)
class LQGWeights:
    """Design weights. Regulator: tip deflection (1/m^2), tip twist (1/rad^2), command (1/rad^2).
    Kalman: process noise on the command (rad^2) and on the first bending / torsion modal rate
    (per tick, (m/s)^2, (rad/s)^2), measurement noise variances of the SENSOR_NAMES channels."""

    tip_deflection: float = 1.0
    tip_twist: float = 100.0
    command: float = 1.0
    state_regularisation: float = 1e-8
    process_command: float = 1e-2
    process_modal: float = 1.0
    measurement: tuple[float, float, float, float] = (1e4, 1e-6, 1e-6, 1.0)

    def __post_init__(self):
        for name, value in asdict(self).items():
            values = value if isinstance(value, tuple) else (value,)
            if not all(isinstance(v, (int, float)) and math.isfinite(v) and v >= 0 for v in values):
                raise ValueError(f"{name}: weights must be finite and >= 0, got {value!r}")
        if not self.command > 0 or not all(v > 0 for v in self.measurement):
            raise ValueError("command and measurement weights must be positive")
        if len(self.measurement) != len(SENSOR_NAMES):
            raise ValueError(f"measurement: one variance per sensor ({', '.join(SENSOR_NAMES)})")


@dataclass(frozen=True)
class DesignPlant:
    """The sampled plant of the module docstring (plain arrays) at airspeed_mps, step dt_s.

    A (N, N), B (N, F) on s = [x, beta, beta_t, c_prev]; Cy, Dy = 0 (y = Cy s); Cz (2, N)."""

    A: np.ndarray
    B: np.ndarray
    Cy: np.ndarray
    Cz: np.ndarray
    dt_s: float
    airspeed_mps: float
    n_aeroelastic: int
    n_modes: int
    n_flaps: int

    def control_system(self):
        """python-control StateSpace c -> y (discrete, dt_s)."""
        import control

        return control.ss(self.A, self.B, self.Cy, np.zeros((self.Cy.shape[0], self.B.shape[1])), self.dt_s)

    def kick_state(self, tip_phi1: float, tip_velocity_mps: float) -> np.ndarray:
        """Plant state of a first-bending-mode velocity kick giving the tip tip_velocity_mps (m/s)."""
        s = np.zeros(self.A.shape[0])
        s[self.n_modes] = tip_velocity_mps / tip_phi1
        return s


def design_plant(model, airspeed_mps: float, dt_s: float) -> DesignPlant:
    """The sampled, actuator-augmented plant with the previous-command state (module docstring)."""
    import control

    if not (math.isfinite(airspeed_mps) and airspeed_mps >= 0):
        raise ValueError(f"airspeed_mps: must be finite and >= 0, got {airspeed_mps!r}")
    system = model.linear_system(airspeed_mps)
    Cs, Ds = SensorModel(model).linear_outputs(system)
    basis, n = model.structure.basis, model.n_modes
    Cz = np.zeros((2, system.A.shape[0]))
    Cz[0, :basis.n_bending] = basis.tip_phi
    Cz[1, basis.n_bending:n] = basis.tip_theta
    flaps = model.model.flaps
    F = len(flaps)
    A, B, Cy, Dy = with_actuators(replace(system, C=Cs, D=Ds), flaps)
    B, Dy = B[:, :F], Dy[:, :F]              # the flap commands (a gust input, if any, follows them)
    Cz = np.hstack([Cz, np.zeros((2, 2 * F))])
    sampled = control.sample_system(control.ss(A, B, Cy, Dy), dt_s, method="zoh")
    N = A.shape[0]
    Ad = np.block([[sampled.A, np.zeros((N, F))], [np.zeros((F, N + F))]])
    Bd = np.vstack([sampled.B, np.eye(F)])
    return DesignPlant(Ad, Bd, np.hstack([Cy, Dy]), np.hstack([Cz, np.zeros((2, F))]), float(dt_s),
                       float(airspeed_mps), system.A.shape[0], n, F)


def design_lqg(model, airspeed_mps: float, dt_s: float, weights: LQGWeights = LQGWeights(),
               schedule: str = "none") -> DiscreteController:
    """The LQG flutter-suppression controller designed at one airspeed (module docstring)."""
    import control

    plant = design_plant(model, airspeed_mps, dt_s)
    if plant.n_flaps == 0:
        raise ValueError("wing: has no flaps to control")
    A, B, Cy, Cz = plant.A, plant.B, plant.Cy, plant.Cz
    N, n = A.shape[0], plant.n_modes
    Q = Cz.T @ np.diag([weights.tip_deflection, weights.tip_twist]) @ Cz + weights.state_regularisation * np.eye(N)
    R = weights.command * np.eye(plant.n_flaps)
    K, _, regulator_poles = control.dlqr(A, B, Q, R)
    P_ = model.structure.basis.n_bending
    G = np.hstack([B, np.zeros((N, 2))])
    G[n, -2] = G[n + P_, -1] = dt_s      # a velocity increment of the first bending / torsion mode per tick
    Qn = np.diag([weights.process_command] * plant.n_flaps + [weights.process_modal] * 2)
    Rn = np.diag(weights.measurement)
    _, P, estimator_poles = control.dlqe(A, G, Cy, Qn, Rn)
    M = P @ Cy.T @ np.linalg.inv(Cy @ P @ Cy.T + Rn)       # current-estimate gain
    I = np.eye(N)
    closed = A - B @ K
    limits = np.array([f.limit_rad for f in model.model.flaps])
    info = {"method": "LQG (dlqr + dlqe, current estimator)", "plant_states": int(N),
            "regulator_spectral_radius": float(np.abs(regulator_poles).max()),
            "estimator_spectral_radius": float(np.abs(estimator_poles).max()),
            "wing": model.model.name, "aero_model": model.aero.name,
            "modes": [model.structure.basis.n_bending, model.structure.basis.n_torsion]}
    ctrl = DiscreteController(
        A=closed @ (I - M @ Cy), B=closed @ M, C=-K @ (I - M @ Cy), D=-K @ M, dt_s=float(dt_s),
        input_names=SENSOR_NAMES, output_names=tuple(f"flap_{f + 1}_command_rad" for f in range(plant.n_flaps)),
        design_airspeed_mps=float(airspeed_mps), schedule=schedule, command_limit_rad=limits,
        weights={k: list(v) if isinstance(v, tuple) else v for k, v in asdict(weights).items()}, info=info)
    ctrl.info["controller_spectral_radius"] = float(np.abs(np.linalg.eigvals(ctrl.A)).max())
    return ctrl
