"""The node's parameters as ROS parameters: declared from `realtime.parameters.PARAMETER_TABLE` with
their descriptions, ranges and constraints, and read back as one plain dict."""
from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from wing_sim.realtime.parameters import AERO_MODELS, PARAMETER_TABLE, TURBULENCE_MODES

__all__ = ["declare_parameters", "parameter_values"]

_KIND_NOTE = {"rebuild": " (a change rebuilds the model and resets it)", "startup": " (start-up only)", "live": ""}


def _descriptor(name: str, default, text: str, kind: str, rng) -> ParameterDescriptor:
    d = ParameterDescriptor(description=text + _KIND_NOTE[kind])
    if rng is not None and isinstance(default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(rng[0]), to_value=float(rng[1]), step=0.0)]
    elif rng is not None and isinstance(default, int) and not isinstance(default, bool):
        d.integer_range = [IntegerRange(from_value=int(rng[0]), to_value=int(rng[1]), step=1)]
    if name == "airspeed_limits":
        d.additional_constraints = "two values, 0 <= min < max, m/s"
    if name == "aero_model":
        d.additional_constraints = "one of " + ", ".join(AERO_MODELS)
    if name == "turbulence_model":
        d.additional_constraints = "one of " + ", ".join(TURBULENCE_MODES)
    return d


def declare_parameters(node) -> None:
    """Declare every parameter of PARAMETER_TABLE on the rclpy `node`."""
    for name, (default, text, kind, rng) in PARAMETER_TABLE.items():
        node.declare_parameter(name, default, _descriptor(name, default, text, kind, rng))


def parameter_values(node) -> dict:
    """{name: value} of every parameter of PARAMETER_TABLE as `node` holds them (airspeed_limits a list)."""
    out = {}
    for name in PARAMETER_TABLE:
        v = node.get_parameter(name).value
        out[name] = list(v) if name == "airspeed_limits" else v
    return out
