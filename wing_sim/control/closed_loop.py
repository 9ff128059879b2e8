"""The nonlinear wing with a discrete controller in the loop, tick by tick, as the node runs it.

Tick k+1 (k = 0, 1, ...): apply a kick due at tick k, step the Simulator one dt_s with the flap
command c[k] (c[0] = 0: no measurement yet), read the sensors (`sensors.SensorModel.measure`: the
state after the tick), then the controller computes c[k+1] from that reading and the tick's
airspeed. So the command computed from tick k's measurement applies over tick k+1 (the one-tick
delay), through the same actuator model with its deflection and rate limits. This is the order in
which `wing_sim_node` in lockstep steps, publishes, and waits for the controller's answer, so the
two agree to rounding. The controller is switched on from `on_time_s` (reset to zero state then;
zero commands before).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from wing_sim.control.sensors import SENSOR_NAMES, SensorModel, SensorNoise

__all__ = ["ClosedLoopHistory", "run_closed_loop"]


@dataclass
class ClosedLoopHistory:
    """Per-tick record (SI units), one row per tick after tick 0 (time_s = ticks * dt_s)."""

    time_s: np.ndarray
    tip_deflection_m: np.ndarray
    tip_twist_rad: np.ndarray
    flap_command_rad: np.ndarray
    flap_rad: np.ndarray
    flap_rate_rad_s: np.ndarray
    sensors: np.ndarray
    airspeed_mps: np.ndarray
    valid: bool = True
    reason: str = ""
    info: dict = field(default_factory=dict)

    def columns(self) -> dict[str, np.ndarray]:
        cols = {"time_s": self.time_s, "airspeed_mps": self.airspeed_mps, "tip_deflection_m": self.tip_deflection_m,
                "tip_twist_rad": self.tip_twist_rad}
        for f in range(self.flap_rad.shape[1]):
            cols[f"flap_{f + 1}_command_rad"] = self.flap_command_rad[:, f]
            cols[f"flap_{f + 1}_rad"] = self.flap_rad[:, f]
            cols[f"flap_{f + 1}_rate_rad_s"] = self.flap_rate_rad_s[:, f]
        for j, name in enumerate(SENSOR_NAMES):
            cols[name] = self.sensors[:, j]
        return cols

    def save(self, path: str) -> None:
        """Write the columns as .npz or .csv."""
        cols = self.columns()
        if str(path).endswith(".npz"):
            np.savez_compressed(path, valid=self.valid, reason=self.reason, **cols)
        elif str(path).endswith(".csv"):
            np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols), comments="")
        else:
            raise ValueError(f"output: expected a .csv or .npz file name, got {path!r}")


def run_closed_loop(sim, controller, duration_s: float, airspeed_mps, kicks: tuple[tuple[float, float], ...] = (),
                    on_time_s: float | None = 0.0, noise: SensorNoise = SensorNoise(), gust=None,
                    record_every: int = 1) -> ClosedLoopHistory:
    """Run `sim` (a Simulator, from its current state) for duration_s with `controller` in the loop.

    airspeed_mps: a number or a function of the time at the start of the tick (s); kicks:
    (time_s, tip velocity m/s) impulses applied before the tick that starts at time_s (a kick at 0
    is applied before the first tick, as the node's ~/kick before it starts); on_time_s: the
    controller's commands are used from this time on (None: never, an open-loop run); gust: a
    `wing_sim.disturbances.gust_input.GustInput` giving w_g (m/s) per tick (as `simulate`), or None;
    record_every: keep every n-th tick in the history (long turbulence runs; the loop still runs every tick).
    """
    if isinstance(record_every, bool) or not isinstance(record_every, int) or record_every < 1:
        raise ValueError(f"record_every: must be an integer >= 1, got {record_every!r}")
    if not math.isclose(controller.dt_s, sim.dt_s, rel_tol=1e-12):
        raise ValueError(f"controller: designed for dt {controller.dt_s} s, the simulator steps {sim.dt_s} s")
    if len(controller.output_names) != sim.n_flaps:
        raise ValueError(f"controller: {len(controller.output_names)} command(s), the wing has {sim.n_flaps} flap(s)")
    if tuple(controller.input_names) != SENSOR_NAMES:
        raise ValueError(f"controller: inputs {controller.input_names} are not the sensors {SENSOR_NAMES}")
    speed: Callable[[float], float] = airspeed_mps if callable(airspeed_mps) else (lambda t, v=float(airspeed_mps): v)
    sensors = SensorModel(sim.model, noise)
    dt, n_ticks = sim.dt_s, int(round(duration_s / sim.dt_s))
    pending = sorted((int(round(t / dt)), float(v)) for t, v in kicks)
    on_tick = None if on_time_s is None else int(round(on_time_s / dt))
    F = sim.n_flaps
    logs = {k: [] for k in ("t", "v", "phi", "cmd", "beta", "rate", "y", "U")}
    command = np.zeros(F)
    controller.reset()
    done = 0
    for k in range(n_ticks):
        while pending and pending[0][0] <= k:
            sim.kick(pending.pop(0)[1])
        applied = command.copy()
        U = speed(k * dt)
        if not sim.step(U, applied, gust.pair(U) if gust is not None else 0.0):
            break
        done = k + 1
        y = sensors.measure(sim).vector()
        if on_tick is not None and k + 1 >= on_tick:
            if k + 1 == on_tick:
                controller.reset()
            command = controller.step(y, sim.airspeed_mps)
        if (k + 1) % record_every:
            continue
        tip = sim.tip()
        for key, value in zip(logs, (sim.time_s, tip[0], tip[1], applied, sim.actuator.beta.copy(),
                                     sim.actuator.beta_t.copy(), y, sim.airspeed_mps)):
            logs[key].append(value)
    arr = lambda key, width=None: np.array(logs[key]).reshape(len(logs["t"]), -1) if width else np.array(logs[key])
    return ClosedLoopHistory(arr("t"), arr("v"), arr("phi"), arr("cmd", F), arr("beta", F), arr("rate", F),
                             arr("y", len(SENSOR_NAMES)), arr("U"), sim.valid, sim.reason,
                             {"dt_s": dt, "ticks": done, "record_every": record_every,
                              "on_time_s": on_time_s, "noise": noise.__dict__})
