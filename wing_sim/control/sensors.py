"""The sensors a flutter controller has: a tip IMU and the root bending moment (one model for the
ROS node and the offline closed loop).

Tip frame `wing_tip`: origin on the elastic axis at the tip, the axes of `wing_root` (x forward,
y root -> tip, z up) turned with the tip twist phi (a rotation of -phi about +y, as `~/tip_pose`;
the bending slope is not in the frame). In it, with v the tip deflection (m, up), v' = dv/ds the
tip bending slope and phi the twist (rad, nose up):

    linear acceleration (m/s^2) = (sin(phi) v_tt, 0, cos(phi) v_tt)
    angular velocity (rad/s)    = (cos(phi) v'_t, -phi_t, -sin(phi) v'_t)

v_tt comes from the model's state derivative (the aeroelastic right-hand side at the current
state, airspeed, actuator inputs and gust velocity), not from differencing. There is no gravity in the model, so
the accelerometer reads the kinematic acceleration. The root bending moment (N m, tip-up positive)
is the Simulator's (EI v''(0)). `SENSOR_NAMES` are the measurement channels a controller sees;
their linearisation about the undeformed wing (`SensorModel.linear_outputs`) is what the design
uses. Optional white noise: each channel gets an independent N(0, sigma^2) sample per reading,
drawn from one seeded generator in a fixed order (7 draws a reading), so a run is reproducible.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wing_sim.dynamics.kernel import FastRHS
from wing_sim.structure.beam_modes import bending_shapes

__all__ = ["SENSOR_NAMES", "SensorNoise", "SensorReading", "SensorModel"]

SENSOR_NAMES = ("tip_acceleration_z_mps2", "tip_angular_rate_x_rad_s", "tip_angular_rate_y_rad_s",
                "root_bending_moment_nm")
"""Measurement channels of a controller, in the order of `SensorReading.vector()`."""


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of white measurement noise: acceleration m/s^2, angular rate rad/s,
    root bending moment N m (0 = none); seed of the generator."""

    acceleration_mps2: float = 0.0
    angular_rate_rad_s: float = 0.0
    root_moment_nm: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in ("acceleration_mps2", "angular_rate_rad_s", "root_moment_nm"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}: a noise standard deviation must be finite and >= 0, got {value!r}")

    @property
    def active(self) -> bool:
        return bool(self.acceleration_mps2 or self.angular_rate_rad_s or self.root_moment_nm)


@dataclass(frozen=True)
class SensorReading:
    """One reading at time_s: tip linear acceleration (3, m/s^2) and angular velocity (3, rad/s) in
    `wing_tip`, root bending moment (N m)."""

    time_s: float
    linear_acceleration_mps2: np.ndarray
    angular_velocity_rad_s: np.ndarray
    root_bending_moment_nm: float

    def vector(self) -> np.ndarray:
        """The SENSOR_NAMES channels: (a_z, omega_x, omega_y, root bending moment)."""
        a, w = self.linear_acceleration_mps2, self.angular_velocity_rad_s
        return np.array([a[2], w[0], w[1], self.root_bending_moment_nm])


class SensorModel:
    """Readings of the sensors from a `Simulator` (`measure`) and their linearisation (`linear_outputs`)."""

    def __init__(self, model, noise: SensorNoise = SensorNoise()):
        basis = model.structure.basis
        self.model = model
        self.noise = noise
        self._P, self._n = basis.n_bending, basis.n_modes
        L = basis.length_m
        self._tip_phi, self._tip_theta = basis.tip_phi.copy(), basis.tip_theta.copy()
        self._tip_slope = bending_shapes(np.array([L]), L, self._P, 1)[0]
        self._root_moment = model.model.ei_flap_n_m2 * bending_shapes(np.zeros(1), L, self._P, 2)[0]
        self._rhs = FastRHS(model)               # the compiled right-hand side the Simulator steps
        self._xdot = np.zeros(self._rhs.n_states)
        self._u = np.zeros(self._rhs.n_inputs)
        self._gust_index = getattr(model, "gust_input", None)
        self._sigma = np.repeat([noise.acceleration_mps2, noise.angular_rate_rad_s, noise.root_moment_nm], [3, 3, 1])
        self.reset()

    def reset(self) -> None:
        """Restart the noise sequence from the seed."""
        self._rng = np.random.default_rng(self.noise.seed)

    def warm_up(self, airspeed_mps: float) -> None:
        """Load the compiled right-hand side before a real-time loop starts (its first call in a
        process costs 12-19 ms on this VM, measured as the first tick of the node); the noise
        sequence and every later reading are unchanged."""
        self.tip_acceleration(np.zeros(self._rhs.n_states), airspeed_mps, np.zeros(self._rhs.n_inputs))

    def tip_acceleration(self, x: np.ndarray, airspeed_mps: float, u: np.ndarray) -> float:
        """v_tt at the tip (m/s^2) of state x at airspeed U with inputs u = [beta, beta_t, beta_tt (3F), w_g m/s]."""
        self._rhs.derivative(x, airspeed_mps, u, self._xdot)
        n, P = self._n, self._P
        return float(self._tip_phi @ self._xdot[n:n + P])

    def measure(self, sim) -> SensorReading:
        """The reading of `sim` (a Simulator) at its current state, with noise when configured."""
        x, n, P = sim.x, self._n, self._P
        u = self._u
        u[:3 * sim.n_flaps] = sim.actuator.inputs()
        if self._gust_index is not None:
            u[self._gust_index] = sim.gust_mps
        acc = self.tip_acceleration(x, sim.airspeed_mps, u)
        phi = float(self._tip_theta @ x[P:n])
        phi_t = float(self._tip_theta @ x[n + P:2 * n])
        slope_t = float(self._tip_slope @ x[n:n + P])
        c, s = math.cos(phi), math.sin(phi)
        values = np.array([s * acc, 0.0, c * acc, c * slope_t, -phi_t, -s * slope_t, float(self._root_moment @ x[:P])])
        draws = self._rng.standard_normal(7)
        if self.noise.active:
            values += self._sigma * draws
        return SensorReading(sim.time_s, values[:3], values[3:6], float(values[6]))

    def linear_outputs(self, system) -> tuple[np.ndarray, np.ndarray]:
        """(C, D) with y = C x + D u the SENSOR_NAMES channels linearised about the undeformed wing,
        for a `LinearSystem` (x: aeroelastic state; u = [beta, beta_t, beta_tt] per flap, then w_g)."""
        n, P = self._n, self._P
        N, nu = system.A.shape[0], system.B.shape[1]
        C, D = np.zeros((4, N)), np.zeros((4, nu))
        C[0] = self._tip_phi @ system.A[n:n + P]
        D[0] = self._tip_phi @ system.B[n:n + P]
        C[1, n:n + P] = self._tip_slope
        C[2, n + P:2 * n] = -self._tip_theta
        C[3, :P] = self._root_moment
        return C, D
