"""Flutter-suppression design: LQG on the measured outputs of the sampled, actuator-augmented plant.

The design plant at airspeed U (m/s) and node step dt_s (s), built with python-control:

  continuous: the linearised wing (`AeroelasticModel.linear_system`) with each flap's servo appended
  (`actuator.with_actuators`): state [x, beta, beta_t], input beta_cmd (rad);
  sampled: zero-order hold over one tick (`control.sample_system`), plus one state c_prev holding the
  command of the previous tick, because the measurement of tick k (`sensors.SensorModel`) sees the
  servo acceleration w^2 (c_prev - beta) - ... of the command that tick applied:

      s[k+1] = Ad s[k] + Bd c[k],   c_prev[k+1] = c[k]
      y[k]   = Cy s[k] + Dy c_prev[k]          (sensors.SENSOR_NAMES)
      z[k]   = tip deflection (m), tip twist (rad), root bending moment (N m)

  The command c[k] computed from y[k] is applied over the next tick (k -> k+1): the one-tick
  input delay of the node's loop (and of `closed_loop.run_closed_loop`).

With a turbulence spec (gust-load alleviation) the continuous plant also carries the turbulence
shaping filter (`disturbances.turbulence.shaping_filter`: dx_f/dt = A_f x_f + B_f n, w_g = C_f x_f,
n unit-intensity white noise) driving the gust input column B_w: s = [x, beta, beta_t, x_f, c_prev].
Its noise over one tick has the exact covariance Q_turbulence (Van Loan), which the Kalman filter
takes as process noise, so the estimator sees the disturbance and the regulator (weighting the root
bending moment) feeds the estimated gust forward. Gust column B_w (ZOH, the plant without filter)
is kept for frequency responses to w_g.

LQG (`control.dlqr`, `control.dlqe`; python-control falls back to scipy's Riccati solvers when
slycot is missing): state feedback minimising sum z' Wz z + r c^2 (+ a tiny state weight), and a
current-estimate Kalman filter with process noise on the command (w_cmd, rad^2), on the first
bending and torsion rates (w_modal) and, with turbulence, Q_turbulence; measurement noise variances per sensor. The controller is
the estimator with the state feedback: x_c = predicted plant state, u = -K x_hat[k|k].
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy.linalg import expm

from wing_sim.control.controller import DiscreteController
from wing_sim.control.sensors import SENSOR_NAMES, SensorModel
from wing_sim.disturbances.turbulence import shaping_filter
from wing_sim.dynamics.actuator import with_actuators

__all__ = ["LQGWeights", "DesignPlant", "design_plant", "noise_covariance", "design_lqg"]


@dataclass(frozen=True)
class LQGWeights:
    """Design weights. Regulator: tip deflection (1/m^2), tip twist (1/rad^2), command (1/rad^2).
    Kalman: process noise on the command (rad^2) and on the first bending / torsion modal rate
    (per tick, (m/s)^2, (rad/s)^2), measurement noise variances of the SENSOR_NAMES channels."""

    tip_deflection: float = 1.0
    tip_twist: float = 100.0
    command: float = 1.0
    root_bending_moment: float = 0.0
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

    A (N, N), B (N, F) on s = [x, beta, beta_t, (x_f,) c_prev]; Cy, Dy = 0 (y = Cy s); Cz (3, N);
    Bw (N, 1) the ZOH gust column (m/s of w_g, zero on x_f); Q_turbulence (N, N) the turbulence
    noise covariance per tick (zeros without a filter), n_turbulence the filter's state count."""

    A: np.ndarray
    B: np.ndarray
    Cy: np.ndarray
    Cz: np.ndarray
    dt_s: float
    airspeed_mps: float
    n_aeroelastic: int
    n_modes: int
    n_flaps: int
    Bw: np.ndarray
    Q_turbulence: np.ndarray
    n_turbulence: int = 0

    def control_system(self):
        """python-control StateSpace c -> y (discrete, dt_s)."""
        import control

        return control.ss(self.A, self.B, self.Cy, np.zeros((self.Cy.shape[0], self.B.shape[1])), self.dt_s)

    def kick_state(self, tip_phi1: float, tip_velocity_mps: float) -> np.ndarray:
        """Plant state of a first-bending-mode velocity kick giving the tip tip_velocity_mps (m/s)."""
        s = np.zeros(self.A.shape[0])
        s[self.n_modes] = tip_velocity_mps / tip_phi1
        return s


def design_plant(model, airspeed_mps: float, dt_s: float, turbulence=None) -> DesignPlant:
    """The sampled, actuator-augmented plant with the previous-command state (module docstring);
    turbulence: a `TurbulenceSpec` whose shaping filter joins the plant, or None."""
    import control

    if not (math.isfinite(airspeed_mps) and airspeed_mps >= 0):
        raise ValueError(f"airspeed_mps: must be finite and >= 0, got {airspeed_mps!r}")
    system = model.linear_system(airspeed_mps)
    Cs, Ds = SensorModel(model).linear_outputs(system)
    basis, n = model.structure.basis, model.n_modes
    Cz = np.zeros((3, system.A.shape[0]))
    Cz[0, :basis.n_bending] = basis.tip_phi
    Cz[1, basis.n_bending:n] = basis.tip_theta
    Cz[2] = Cs[3]
    flaps = model.model.flaps
    F = len(flaps)
    A, B, Cy, Dy = with_actuators(replace(system, C=Cs, D=Ds), flaps)
    Bw, Dw = B[:, F:F + 1], Dy[:, F:F + 1]  # the gust column w_g (m/s) follows the flap commands
    B, Dy = B[:, :F], Dy[:, :F]
    Cz = np.hstack([Cz, np.zeros((3, 2 * F))])
    Bw_d = control.sample_system(control.ss(A, Bw, Cy, Dw), dt_s, method="zoh").B
    m, Bn = 0, None
    if turbulence is not None:
        Af, Bf, Cf = shaping_filter(turbulence, airspeed_mps)
        m = Af.shape[0]
        A = np.block([[A, Bw @ Cf], [np.zeros((m, A.shape[0])), Af]])
        B, Bw_d = np.vstack([B, np.zeros((m, F))]), np.vstack([Bw_d, np.zeros((m, 1))])
        Bn = np.vstack([np.zeros((A.shape[0] - m, 1)), Bf])
        Cy, Cz = np.hstack([Cy, Dw @ Cf]), np.hstack([Cz, np.zeros((3, m))])
    sampled = control.sample_system(control.ss(A, B, Cy, Dy), dt_s, method="zoh")
    N = A.shape[0]
    Q = np.zeros((N + F, N + F))
    if Bn is not None:
        Q[:N, :N] = noise_covariance(A, Bn, dt_s)
    Ad = np.block([[sampled.A, np.zeros((N, F))], [np.zeros((F, N + F))]])
    Bd = np.vstack([sampled.B, np.eye(F)])
    return DesignPlant(Ad, Bd, np.hstack([Cy, Dy]), np.hstack([Cz, np.zeros((3, F))]), float(dt_s),
                       float(airspeed_mps), system.A.shape[0], n, F, np.vstack([Bw_d, np.zeros((F, 1))]), Q, m)


def noise_covariance(A: np.ndarray, B: np.ndarray, dt_s: float) -> np.ndarray:
    """Covariance over one step dt_s of the state driven by unit-intensity white noise through B:
    int_0^dt e^{As} B B^T e^{A^T s} ds (Van Loan, 1978), symmetrised."""
    N = A.shape[0]
    van_loan = np.block([[-A, B @ B.T], [np.zeros((N, N)), A.T]])
    E = expm(van_loan * dt_s)
    phi = E[N:, N:].T
    Q = phi @ E[:N, N:]
    return 0.5 * (Q + Q.T)


def design_lqg(model, airspeed_mps: float, dt_s: float, weights: LQGWeights = LQGWeights(),
               schedule: str = "none", turbulence=None) -> DiscreteController:
    """The LQG controller designed at one airspeed (module docstring); turbulence: a `TurbulenceSpec`
    whose shaping filter joins the design plant (gust-load alleviation), or None."""
    import control

    plant = design_plant(model, airspeed_mps, dt_s, turbulence)
    if plant.n_flaps == 0:
        raise ValueError("wing: has no flaps to control")
    A, B, Cy, Cz = plant.A, plant.B, plant.Cy, plant.Cz
    N, n = A.shape[0], plant.n_modes
    Q = (Cz.T @ np.diag([weights.tip_deflection, weights.tip_twist, weights.root_bending_moment]) @ Cz
         + weights.state_regularisation * np.eye(N))
    Q = 0.5 * (Q + Q.T)
    R = weights.command * np.eye(plant.n_flaps)
    K, _, regulator_poles = control.dlqr(A, B, Q, R)
    P_ = model.structure.basis.n_bending
    G = np.hstack([B, np.zeros((N, 2))])
    G[n, -2] = G[n + P_, -1] = dt_s      # a velocity increment of the first bending / torsion mode per tick
    Qn = np.diag([weights.process_command] * plant.n_flaps + [weights.process_modal] * 2)
    G, Qn = np.hstack([G, np.eye(N)]), np.block([[Qn, np.zeros((Qn.shape[0], N))],
                                                 [np.zeros((N, Qn.shape[0])), plant.Q_turbulence]])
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
            "modes": [model.structure.basis.n_bending, model.structure.basis.n_torsion],
            "turbulence": None if turbulence is None else asdict(turbulence)}
    ctrl = DiscreteController(
        A=closed @ (I - M @ Cy), B=closed @ M, C=-K @ (I - M @ Cy), D=-K @ M, dt_s=float(dt_s),
        input_names=SENSOR_NAMES, output_names=tuple(f"flap_{f + 1}_command_rad" for f in range(plant.n_flaps)),
        design_airspeed_mps=float(airspeed_mps), schedule=schedule, command_limit_rad=limits,
        weights={k: list(v) if isinstance(v, tuple) else v for k, v in asdict(weights).items()}, info=info)
    ctrl.info["controller_spectral_radius"] = float(np.abs(np.linalg.eigvals(ctrl.A)).max())
    return ctrl
