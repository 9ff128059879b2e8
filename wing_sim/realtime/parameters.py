"""The parameters of the real-time simulation (what `wing_sim_node` declares): defaults, descriptions,
ranges, how a change applies, their cross-checks, and the Simulator a parameter set builds (no ROS)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from wing_sim.dynamics.aeroelastic import NODE_AERO_MODELS

__all__ = ["AERO_MODELS", "PARAMETER_TABLE", "PARAMETER_DEFAULTS", "REBUILD_PARAMETERS", "RECORDED_PARAMETERS",
           "TURBULENCE_MODES", "TURBULENCE_PARAMETERS", "turbulence_spec", "validate_parameters",
           "build_simulator", "linear_stability_speeds", "sensor_noise", "PACING_PARAMETERS",
           "SENSOR_NOISE_PARAMETERS", "ParameterChange", "plan_change"]

AERO_MODELS = NODE_AERO_MODELS  # the subset of the library's registry that the node offers
TURBULENCE_MODES = ("off", "dryden", "von_karman")
TURBULENCE_PARAMETERS = ("turbulence_model", "turbulence_sigma_mps", "turbulence_length_scale_m", "turbulence_seed")

# name: (default, description, kind, range) ; kind in {"rebuild", "live", "startup"}.
# "rebuild": the change rebuilds the model (state reset to rest) when it builds; otherwise refused.
# "startup": refused at runtime (restart the node).
PARAMETER_TABLE = {
    "wing": ("hale", "wing preset name (config/wings) or path to a wing YAML file", "rebuild", None),
    "aero_model": ("wagner", f"aerodynamic model: {' | '.join(NODE_AERO_MODELS)}", "rebuild", None),
    "bending_modes": (5, "number of bending modes P", "rebuild", (1, 8)),
    "torsion_modes": (5, "number of torsion modes Q", "rebuild", (1, 8)),
    "nonlinear_stiffness": (True, "third-order stiffness terms (seed Eqs. 1-2)", "rebuild", None),
    "nonlinear_inertia": (True, "third-order inertia terms (seed Eqs. 1-2)", "rebuild", None),
    "structural_damping": (-1.0, "modal damping ratio of every mode; -1 = the wing file's value", "rebuild", (-1.0, 1.0)),
    "rate_hz": (1000, "ticks per simulated second; each tick advances 1/rate_hz s", "rebuild", (10, 10000)),
    "real_time_factor": (1.0, "simulated s per wall s; 0 = as fast as possible", "live", (0.0, 100.0)),
    "max_catchup_ticks": (50, "ticks run at most per wake-up when behind schedule", "live", (1, 10000)),
    "publish_clock": (False, "publish /clock with the simulated time", "live", None),
    "initial_airspeed": (0.0, "airspeed at start-up and after ~/reset, m/s", "live", (0.0, 1000.0)),
    "airspeed_limits": ([0.0, 80.0], "[min, max] accepted airspeed commands, m/s", "live", None),
    "airspeed_slew_rate": (5.0, "airspeed slew limit, m/s^2; 0 = commands apply at once", "live", (0.0, 1.0e4)),
    "kick_tip_velocity": (0.5, "tip-velocity impulse of ~/kick, m/s", "live", (-100.0, 100.0)),
    "state_decimation": (1, "publish the state topics every N-th tick", "live", (1, 10000)),
    "shape_rate_hz": (20.0, "~/wing_shape rate in simulated time, Hz; 0 = off", "live", (0.0, 1000.0)),
    "shape_points": (33, "points of the ~/wing_shape LINE_STRIP", "live", (2, 1000)),
    "diagnostics_rate_hz": (1.0, "/diagnostics rate in wall-clock time, Hz", "live", (0.1, 100.0)),
    "rerun": ("off", "rerun sink: off | save:PATH | connect[:URL] | spawn | serve[:WEB[:GRPC]]", "startup", None),
    "rerun_exaggeration": (1.0, "rerun 3D wing: deflection and twist drawn this many times true scale", "startup",
                           (0.1, 1000.0)),
    "start_paused": (False, "start with stepping paused (resume with ~/pause false)", "startup", None),
    "turbulence_model": ("off", "continuous vertical turbulence: off | dryden | von_karman", "live", None),
    "turbulence_sigma_mps": (1.0, "rms vertical turbulence velocity, m/s", "live", (0.0, 20.0)),
    "turbulence_length_scale_m": (533.4, "turbulence length scale L, m (MIL-HDBK-1797: 533.4 m above 610 m)", "live",
                                  (1.0, 1.0e4)),
    "turbulence_seed": (0, "seed of the turbulence noise (same seed, rate and airspeed: same series)", "live",
                        (0, 2**31 - 1)),
    "gust_amplitude_mps": (1.0, "U_ds of the 1-cos gust fired by ~/trigger_gust, m/s (negative: down)", "live",
                           (-50.0, 50.0)),
    "gust_gradient_m": (10.0, "gradient H (half length) of that gust, m (CS-25.341: 9..107 m)", "live", (0.5, 1000.0)),
    "sensor_noise_acceleration": (0.0, "white noise std of the tip accelerometer, m/s^2 (0 = none)", "live", (0.0, 1.0e3)),
    "sensor_noise_angular_rate": (0.0, "white noise std of the tip rate gyro, rad/s (0 = none)", "live", (0.0, 1.0e3)),
    "sensor_noise_root_moment": (0.0, "white noise std of the root bending moment, N m (0 = none)", "live", (0.0, 1.0e6)),
    "sensor_noise_seed": (0, "seed of the sensor noise generator (restarted on a change or reset)", "live", (0, 2**31 - 1)),
    "lockstep": (False, "step tick k+1 only after the stamped command answering tick k arrived (needs "
                 "real_time_factor 0)", "live", None),
    "lockstep_timeout_s": (1.0, "lockstep: wall time to wait for a command before stepping anyway (counted), s",
                           "live", (1.0e-3, 3600.0)),
    "realtime_priority": (0, "SCHED_FIFO priority of the stepping thread (1..99; 0 = normal scheduling)", "startup", (0, 99)),
}
PARAMETER_DEFAULTS = {k: v[0] for k, v in PARAMETER_TABLE.items()}
REBUILD_PARAMETERS = tuple(k for k, v in PARAMETER_TABLE.items() if v[2] == "rebuild")
# stored with a recording (bag custom_data): what defines the model, and the pacing it ran at
RECORDED_PARAMETERS = REBUILD_PARAMETERS + ("real_time_factor",)
PACING_PARAMETERS = ("real_time_factor", "max_catchup_ticks", "rate_hz")       # a change restarts the schedule
SENSOR_NOISE_PARAMETERS = ("sensor_noise_acceleration", "sensor_noise_angular_rate", "sensor_noise_root_moment",
                           "sensor_noise_seed")                                 # a change rebuilds the sensor model


def validate_parameters(values: dict) -> str | None:
    """Cross-checks of a complete parameter set; returns the reason it is refused, or None.
    (Types and scalar ranges are enforced by the parameter descriptors; this checks them again so a
    direct call is safe, plus what a descriptor cannot say.)"""
    for name, (default, _, _, rng) in PARAMETER_TABLE.items():
        v = values[name]
        if isinstance(default, bool):
            if not isinstance(v, bool):
                return f"{name} must be a bool, got {v!r}"
        elif isinstance(default, (int, float)) and not isinstance(default, bool):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or (isinstance(default, int) and not isinstance(v, int)):
                return f"{name} must be {'an integer' if isinstance(default, int) else 'a number'}, got {v!r}"
            if not math.isfinite(v):
                return f"{name} must be finite, got {v!r}"
            if rng is not None and not rng[0] <= v <= rng[1]:
                return f"{name} = {v} is outside [{rng[0]}, {rng[1]}]"
    if values["turbulence_model"] not in TURBULENCE_MODES:
        return f"turbulence_model must be one of {TURBULENCE_MODES}, got {values['turbulence_model']!r}"
    if values["aero_model"] not in AERO_MODELS:
        return f"aero_model must be one of {AERO_MODELS}, got {values['aero_model']!r}"
    damping = values["structural_damping"]
    if damping != -1.0 and not 0.0 <= damping < 1.0:
        return f"structural_damping must be -1 (wing file) or in [0, 1), got {damping}"
    limits = list(values["airspeed_limits"])
    if len(limits) != 2 or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in limits):
        return f"airspeed_limits must be two finite numbers [min, max] m/s, got {limits!r}"
    if not 0.0 <= limits[0] < limits[1]:
        return f"airspeed_limits must satisfy 0 <= min < max, got {limits!r}"
    if not limits[0] <= values["initial_airspeed"] <= limits[1]:
        return f"initial_airspeed {values['initial_airspeed']} m/s is outside airspeed_limits {limits!r}"
    if not str(values["wing"]).strip():
        return "wing must name a preset or a wing file"
    rerun = str(values["rerun"])
    if rerun != "off":
        from wing_sim.viz.rerun_stream import parse_sink  # imports rerun: only when a sink is asked for

        try:
            parse_sink(rerun)
        except ValueError as exc:
            return str(exc)
    if values["lockstep"] and values["real_time_factor"] != 0.0:
        return "lockstep needs real_time_factor 0: the controller's answer, not the wall clock, paces the ticks"
    if values["realtime_priority"] > 0 and values["real_time_factor"] == 0.0:
        return ("realtime_priority needs real_time_factor > 0: a free-running loop at real-time priority "
                "would starve the machine")
    return None


@dataclass
class ParameterChange:
    """A requested change of the running parameter set: the would-be set `new`, the names whose value
    `changed`, and why it is refused (`reason`, None: it may apply; a rebuild can still fail)."""

    new: dict
    changed: set
    reason: str | None

    @property
    def rebuild(self) -> set:
        """The changed parameters that rebuild the model."""
        return self.changed & set(REBUILD_PARAMETERS)


def plan_change(values: dict, updates: dict) -> ParameterChange:
    """Check the parameter `updates` (name: value; names outside PARAMETER_TABLE are ignored) against
    the running set `values`: the whole would-be set is validated, and start-up-only ones are refused."""
    new = dict(values)
    for name, value in updates.items():
        if name in PARAMETER_TABLE:
            new[name] = list(value) if name == "airspeed_limits" else value
    changed = {k for k in PARAMETER_TABLE if new[k] != values[k]}
    if not changed:
        return ParameterChange(new, changed, None)
    reason = validate_parameters(new)
    startup_only = sorted(k for k in changed if PARAMETER_TABLE[k][2] == "startup")
    if reason is None and startup_only:
        reason = f"{', '.join(startup_only)} can only be chosen at start-up; restart the node"
    return ParameterChange(new, changed, reason)


def build_simulator(values: dict):
    """The library Simulator for a parameter set (raises ValueError & co. naming what is wrong)."""
    from wing_sim.dynamics.simulator import Simulator

    damping = values["structural_damping"]
    return Simulator.from_params(
        wing=str(values["wing"]), aero_model=str(values["aero_model"]),
        bending_modes=int(values["bending_modes"]), torsion_modes=int(values["torsion_modes"]),
        nonlinear_stiffness=bool(values["nonlinear_stiffness"]), nonlinear_inertia=bool(values["nonlinear_inertia"]),
        structural_damping=None if damping == -1.0 else float(damping), dt_s=1.0 / int(values["rate_hz"]))


def turbulence_spec(values: dict):
    """The TurbulenceSpec of a parameter set, or None when turbulence_model is off."""
    if values["turbulence_model"] == "off":
        return None
    from wing_sim.disturbances.turbulence import TurbulenceSpec

    return TurbulenceSpec(str(values["turbulence_model"]), float(values["turbulence_sigma_mps"]),
                          float(values["turbulence_length_scale_m"]), int(values["turbulence_seed"]))


def sensor_noise(values: dict):
    """The `SensorNoise` of a parameter set."""
    from wing_sim.control.sensors import SensorNoise

    return SensorNoise(float(values["sensor_noise_acceleration"]), float(values["sensor_noise_angular_rate"]),
                       float(values["sensor_noise_root_moment"]), int(values["sensor_noise_seed"]))


def linear_stability_speeds(model) -> tuple[float, float]:
    """(flutter, divergence) speeds of the linearised model in m/s (NaN where none below 100 m/s or
    the analysis fails), for the flutter-margin diagnostic. About 0.1 s for 5+5 modes."""
    try:
        from wing_sim.analysis.flutter import flutter_analysis

        result = flutter_analysis(model, track=False)
    except Exception:  # the margin is information, not a reason to refuse a model
        return float("nan"), float("nan")
    nan_if_none = lambda v: float("nan") if v is None else float(v)
    return nan_if_none(result.flutter_speed_mps), nan_if_none(result.divergence_speed_mps)
