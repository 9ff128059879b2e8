"""A discrete-time controller as a file, and running it tick by tick.

    x_c[k+1] = A x_c[k] + B y[k],   u[k] = g(U) (C x_c[k] + D y[k])

y: the measurement of tick k (`input_names`, SI units, e.g. `sensors.SENSOR_NAMES`), u: the flap
commands (rad, `output_names`) that the wing applies over the next tick (k -> k+1). g(U) is the
gain schedule: 1 for `schedule` "none", min(1, (U / U_design)^2) for "dynamic_pressure" (the loop
gain follows the flap's aerodynamic effectiveness, so it opens at U = 0). Commands are clipped to
`command_limit_rad` (the flap deflection limit; the actuator saturates there anyway).

File (.npz): A, B, C, D, dt_s, input_names, output_names, design_airspeed_mps, schedule,
command_limit_rad, weights (a JSON text of the design weights) and info (JSON).

A gain-scheduled controller (`ScheduledController`, schedule "interpolated") carries K designs of one
state dimension at airspeeds U_1 < ... < U_K: the same keys with A, B, C, D stacked (K, ., .) and
design_airspeed_mps (K,), weights and info JSON lists. At airspeed U its matrices are interpolated
linearly in U between the two neighbouring designs (the controller state is the estimate of the
plant state, in the same coordinates at every design speed, so it carries across), held at U_K
above, and below U_1 the first design with the factor min(1, (U / U_1)^2). `load_controller`
returns either kind; both step, reset and freeze (`at(U)`: the LTI controller in effect at U).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["DiscreteController", "ScheduledController", "SCHEDULES", "load_controller"]

SCHEDULES = ("none", "dynamic_pressure")
INTERPOLATED = "interpolated"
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

    def at(self, airspeed_mps: float | None) -> DiscreteController:
        """The unscheduled LTI controller in effect at airspeed U (m/s): C and D times g(U)."""
        g = self.gain(airspeed_mps)
        return DiscreteController(self.A, self.B, g * self.C, g * self.D, self.dt_s, self.input_names,
                                  self.output_names, self.design_airspeed_mps, "none", self.command_limit_rad,
                                  self.weights, self.info)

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


class ScheduledController:
    """Designs at several airspeeds, interpolated in airspeed (module docstring); steps like a
    `DiscreteController`."""

    schedule = INTERPOLATED

    def __init__(self, designs):
        designs = sorted(designs, key=lambda d: d.design_airspeed_mps)
        if len(designs) < 2:
            raise ValueError("designs: a scheduled controller needs at least two design airspeeds")
        first = designs[0]
        for d in designs[1:]:
            if (d.A.shape, d.B.shape, d.C.shape) != (first.A.shape, first.B.shape, first.C.shape) or \
                    d.input_names != first.input_names or d.output_names != first.output_names or \
                    not math.isclose(d.dt_s, first.dt_s, rel_tol=1e-12):
                raise ValueError("designs: every design needs the same states, inputs, outputs and dt_s")
        speeds = [d.design_airspeed_mps for d in designs]
        if len(set(speeds)) != len(speeds) or speeds[0] <= 0:
            raise ValueError(f"design_airspeed_mps: distinct positive airspeeds needed, got {speeds}")
        self.designs = designs
        self.dt_s, self.input_names, self.output_names = first.dt_s, first.input_names, first.output_names
        self.command_limit_rad = first.command_limit_rad
        self.design_airspeed_mps = tuple(speeds)
        self.weights = [d.weights for d in designs]
        self.info = {"designs": [d.info for d in designs]}
        self.x = np.zeros(first.n_states)
        self._frozen: tuple[float | None, DiscreteController | None] = (math.nan, None)

    @property
    def n_states(self) -> int:
        return self.x.size

    def at(self, airspeed_mps: float | None) -> DiscreteController:
        """The LTI controller in effect at airspeed U (m/s) (module docstring; U None: the last design)."""
        if airspeed_mps is not None and airspeed_mps == self._frozen[0]:
            return self._frozen[1]
        speeds, d = np.array(self.design_airspeed_mps), self.designs
        U = speeds[-1] if airspeed_mps is None else float(airspeed_mps)
        if U <= speeds[0]:
            g = min(1.0, (U / speeds[0]) ** 2)
            mats = (d[0].A, d[0].B, g * d[0].C, g * d[0].D)
        elif U >= speeds[-1]:
            mats = (d[-1].A, d[-1].B, d[-1].C, d[-1].D)
        else:
            i = int(np.searchsorted(speeds, U)) - 1
            a = (U - speeds[i]) / (speeds[i + 1] - speeds[i])
            lo, hi = d[i], d[i + 1]
            mats = tuple((1 - a) * m0 + a * m1 for m0, m1 in zip((lo.A, lo.B, lo.C, lo.D), (hi.A, hi.B, hi.C, hi.D)))
        frozen = DiscreteController(*mats, self.dt_s, self.input_names, self.output_names, U, "none",
                                    self.command_limit_rad)
        self._frozen = (airspeed_mps, frozen)
        return frozen

    def gain(self, airspeed_mps: float | None) -> float:
        """1: the schedule lives in the interpolated matrices (`at`)."""
        return 1.0

    def reset(self) -> None:
        """Controller state to zero."""
        self.x[:] = 0.0

    def step(self, y, airspeed_mps: float | None = None) -> np.ndarray:
        """The command (rad, clipped) of the controller in effect at U for measurement y; advances the state."""
        frozen = self.at(airspeed_mps)
        frozen.x = self.x
        u = frozen.step(y)
        self.x = frozen.x
        return u

    def save(self, path: str) -> None:
        """Write the .npz controller file (stacked designs)."""
        if not str(path).endswith(".npz"):
            raise ValueError(f"output: expected a .npz file name, got {path!r}")
        stack = lambda name: np.stack([getattr(d, name) for d in self.designs])
        np.savez(path, A=stack("A"), B=stack("B"), C=stack("C"), D=stack("D"), dt_s=self.dt_s,
                 input_names=np.array(self.input_names), output_names=np.array(self.output_names),
                 design_airspeed_mps=np.array(self.design_airspeed_mps), schedule=INTERPOLATED,
                 command_limit_rad=self.command_limit_rad, weights=json.dumps(self.weights),
                 info=json.dumps([d.info for d in self.designs]))


def load_controller(path: str) -> DiscreteController | ScheduledController:
    """Read a controller file written by `DiscreteController.save` or `ScheduledController.save`
    (ValueError naming what is wrong)."""
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise ValueError(f"controller file {path}: cannot be read ({exc})") from None
    missing = [k for k in _KEYS if k not in data.files]
    if missing:
        raise ValueError(f"controller file {path}: missing {', '.join(missing)}")
    if str(data["schedule"]) == INTERPOLATED:
        return _load_scheduled(path, data)
    return DiscreteController(
        A=data["A"], B=data["B"], C=data["C"], D=data["D"], dt_s=float(data["dt_s"]),
        input_names=tuple(data["input_names"].tolist()), output_names=tuple(data["output_names"].tolist()),
        design_airspeed_mps=float(data["design_airspeed_mps"]), schedule=str(data["schedule"]),
        command_limit_rad=data["command_limit_rad"], weights=json.loads(str(data["weights"])),
        info=json.loads(str(data["info"])))


def _load_scheduled(path: str, data) -> ScheduledController:
    speeds = np.atleast_1d(data["design_airspeed_mps"]).astype(float)
    weights, info = json.loads(str(data["weights"])), json.loads(str(data["info"]))
    if data["A"].ndim != 3 or not (len(speeds) == data["A"].shape[0] == len(weights) == len(info)):
        raise ValueError(f"controller file {path}: an interpolated schedule needs one A, B, C, D, weights and info "
                         "per design airspeed")
    try:
        return ScheduledController([DiscreteController(
            A=data["A"][k], B=data["B"][k], C=data["C"][k], D=data["D"][k], dt_s=float(data["dt_s"]),
            input_names=tuple(data["input_names"].tolist()), output_names=tuple(data["output_names"].tolist()),
            design_airspeed_mps=float(speeds[k]), schedule="none", command_limit_rad=data["command_limit_rad"],
            weights=weights[k], info=info[k]) for k in range(len(speeds))])
    except ValueError as exc:
        raise ValueError(f"controller file {path}: {exc}") from None
