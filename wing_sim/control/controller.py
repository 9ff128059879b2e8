"""A discrete-time controller as a file, and running it tick by tick.

    x_c[k+1] = A x_c[k] + B y[k],   u[k] = g(U) (C x_c[k] + D y[k])

y: the measurement of tick k (`input_names`, SI units, e.g. `sensors.SENSOR_NAMES`), u: the flap
commands (rad, `output_names`) that the wing applies over the next tick (k -> k+1). g(U) is the
gain schedule: 1 for `schedule` "none", min(1, (U / U_design)^2) for "dynamic_pressure" (the loop
gain follows the flap's aerodynamic effectiveness, so it opens at U = 0). Commands are clipped to
`command_limit_rad` (the flap deflection limit; the actuator saturates there anyway).

File (.npz): A, B, C, D, dt_s, input_names, output_names, design_airspeed_mps, schedule,
command_limit_rad, weights (a JSON text of the design weights) and info (JSON).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["DiscreteController", "SCHEDULES", "load_controller"]

SCHEDULES = ("none", "dynamic_pressure")
_KEYS = ("A", "B", "C", "D", "dt_s", "input_names", "output_names", "design_airspeed_mps", "schedule",
         "command_limit_rad", "weights", "info")


@dataclass
class DiscreteController:
    """A discrete LTI controller with its description (module docstring); `step` runs it."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt_s: float
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    design_airspeed_mps: float
    schedule: str = "none"
    command_limit_rad: np.ndarray = field(default_factory=lambda: np.array([math.inf]))
    weights: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        self.A, self.B, self.C, self.D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (self.A, self.B, self.C, self.D))
        self.input_names, self.output_names = tuple(map(str, self.input_names)), tuple(map(str, self.output_names))
        n, ny, nu = self.A.shape[0], len(self.input_names), len(self.output_names)
        for name, m, shape in (("A", self.A, (n, n)), ("B", self.B, (n, ny)), ("C", self.C, (nu, n)), ("D", self.D, (nu, ny))):
            if m.shape != shape:
                raise ValueError(f"{name}: expected shape {shape}, got {m.shape}")
            if not np.all(np.isfinite(m)):
                raise ValueError(f"{name}: must be finite")
        if not (math.isfinite(self.dt_s) and self.dt_s > 0):
            raise ValueError(f"dt_s: must be a positive step in s, got {self.dt_s!r}")
        if self.schedule not in SCHEDULES:
            raise ValueError(f"schedule: expected one of {', '.join(SCHEDULES)}, got {self.schedule!r}")
        self.command_limit_rad = np.broadcast_to(np.asarray(self.command_limit_rad, float), (nu,)).copy()
        self.x = np.zeros(n)
        self.enabled = True

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    def gain(self, airspeed_mps: float | None) -> float:
        """The schedule factor g(U) (1 when unscheduled or U unknown)."""
        if self.schedule == "none" or airspeed_mps is None:
            return 1.0
        return min(1.0, (float(airspeed_mps) / self.design_airspeed_mps) ** 2)

    def reset(self) -> None:
        """Controller state to zero."""
        self.x[:] = 0.0

    def step(self, y, airspeed_mps: float | None = None) -> np.ndarray:
        """The command (rad, clipped to command_limit_rad) for measurement y; advances the state."""
        y = np.asarray(y, dtype=float).reshape(-1)
        if y.shape != (len(self.input_names),):
            raise ValueError(f"y: expected {len(self.input_names)} values ({', '.join(self.input_names)}), got {y.size}")
        u = self.gain(airspeed_mps) * (self.C @ self.x + self.D @ y)
        self.x = self.A @ self.x + self.B @ y
        return np.clip(u, -self.command_limit_rad, self.command_limit_rad)

    def save(self, path: str) -> None:
        """Write the .npz controller file."""
        if not str(path).endswith(".npz"):
            raise ValueError(f"output: expected a .npz file name, got {path!r}")
        np.savez(path, A=self.A, B=self.B, C=self.C, D=self.D, dt_s=self.dt_s, input_names=np.array(self.input_names),
                 output_names=np.array(self.output_names), design_airspeed_mps=self.design_airspeed_mps,
                 schedule=self.schedule, command_limit_rad=self.command_limit_rad, weights=json.dumps(self.weights),
                 info=json.dumps(self.info))


def load_controller(path: str) -> DiscreteController:
    """Read a controller file written by `DiscreteController.save` (ValueError naming what is wrong)."""
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise ValueError(f"controller file {path}: cannot be read ({exc})") from None
    missing = [k for k in _KEYS if k not in data.files]
    if missing:
        raise ValueError(f"controller file {path}: missing {', '.join(missing)}")
    return DiscreteController(
        A=data["A"], B=data["B"], C=data["C"], D=data["D"], dt_s=float(data["dt_s"]),
        input_names=tuple(data["input_names"].tolist()), output_names=tuple(data["output_names"].tolist()),
        design_airspeed_mps=float(data["design_airspeed_mps"]), schedule=str(data["schedule"]),
        command_limit_rad=data["command_limit_rad"], weights=json.loads(str(data["weights"])),
        info=json.loads(str(data["info"])))
