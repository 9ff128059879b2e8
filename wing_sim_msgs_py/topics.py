"""Names of the wing_sim ROS interface: node, topics, services, frames, joints, message types.

Plain strings only (no ROS import), so the bag tools and the recorder can use them without rclpy.
Node-relative names start with `~/` and resolve against the node's name and namespace
(`fully_qualified`); absolute names (`/diagnostics`, `/clock`) do not.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "NODE_NAME", "CONTROLLER_NODE_NAME", "FRAME_ROOT", "FRAME_TIP", "TIP_IMU", "CONTROL_SURFACES_STAMPED", "ENABLE",
    "TIP_JOINTS", "GUST_JOINT", "DIAGNOSTIC_NAME", "HARDWARE_ID", "SHAPE_NAMESPACE",
    "OK", "WARN", "ERROR", "STALE",
    "Endpoint", "AIRSPEED", "CONTROL_SURFACES", "TIP_STATE", "MODAL_STATE", "TIP_POSE", "ROOT_LOADS",
    "WING_SHAPE", "APPLIED_INPUTS", "DIAGNOSTICS", "CLOCK", "RESET", "PAUSE", "KICK", "RECORDER_PROGRESS",
    "GUST", "TRIGGER_GUST",
    "SUBSCRIPTIONS", "PUBLICATIONS", "SERVICES", "RECORDED_TOPICS", "PER_TICK_TOPICS",
    "modal_joint_names", "input_joint_names", "flap_joint_names", "fully_qualified", "resolved_names",
]

NODE_NAME = "wing_sim"
FRAME_ROOT = "wing_root"
"""Frame of every stamped wing message: origin on the elastic axis at the root, x forward (toward
the leading edge), y along the undeformed elastic axis root -> tip, z up (REP 103 axes of a left
wing). Bending v is +z; a nose-up twist phi is a rotation of -phi about +y."""
FRAME_TIP = "wing_tip"
"""Frame of ~/tip_imu: origin on the elastic axis at the tip, the wing_root axes turned with the tip
twist (a rotation of -phi about +y, the orientation of ~/tip_pose); the bending slope is not in it."""
CONTROLLER_NODE_NAME = "wing_sim_controller"
TIP_JOINTS = ("tip_deflection", "tip_twist")
DIAGNOSTIC_NAME = "simulation"   # DiagnosticStatus.name is "<node name>: simulation"
HARDWARE_ID = "wing_sim"
OK, WARN, ERROR, STALE = 0, 1, 2, 3   # DiagnosticStatus levels as ints
SHAPE_NAMESPACE = "wing_shape"   # Marker.ns of the elastic-axis LINE_STRIP
GUST_JOINT = "gust_velocity"     # last joint of ~/applied_inputs (recordings made before it have none)


@dataclass(frozen=True)
class Endpoint:
    """One topic or service: name (node-relative `~/x` or absolute `/x`), ROS type, QoS key in `qos`."""

    name: str
    type: str
    qos: str = "default"
    doc: str = ""


AIRSPEED = Endpoint("~/airspeed", "std_msgs/msg/Float64", "command", "free-stream speed command, m/s")
CONTROL_SURFACES = Endpoint("~/control_surfaces", "std_msgs/msg/Float64MultiArray", "command",
                            "flap deflection commands, rad, one entry per flap")
CONTROL_SURFACES_STAMPED = Endpoint(
    "~/control_surfaces_stamped", "sensor_msgs/msg/JointState", "command",
    "flap commands (rad, joints flap_1..F, position) stamped with the measurement tick they answer (lockstep)")
TIP_IMU = Endpoint("~/tip_imu", "sensor_msgs/msg/Imu", "state",
                   "tip accelerometer (m/s^2) and rate gyro (rad/s) in wing_tip, from the model's state derivative")
TIP_STATE = Endpoint("~/tip_state", "sensor_msgs/msg/JointState", "state",
                     "tip_deflection (m, m/s), tip_twist (rad, rad/s)")
MODAL_STATE = Endpoint("~/modal_state", "sensor_msgs/msg/JointState", "state",
                       "bending_1..P (m, m/s), torsion_1..Q (rad, rad/s): modal amplitudes and rates")
TIP_POSE = Endpoint("~/tip_pose", "geometry_msgs/msg/PoseStamped", "state",
                    "elastic-axis tip in wing_root, twist as orientation")
ROOT_LOADS = Endpoint("~/root_loads", "geometry_msgs/msg/WrenchStamped", "state",
                      "root shear force (N) and bending/torsion moments (N m) in wing_root")
WING_SHAPE = Endpoint("~/wing_shape", "visualization_msgs/msg/Marker", "shape",
                      "deformed elastic axis, LINE_STRIP in wing_root (lower rate)")
APPLIED_INPUTS = Endpoint("~/applied_inputs", "sensor_msgs/msg/JointState", "state",
                          "inputs of this tick: airspeed (m/s, m/s^2), flap_k_command (rad), flap_k (rad, rad/s), "
                          "kick (m/s tip-velocity impulse), gust_velocity (m/s: the vertical gust w_g at the end "
                          "of the tick, topic + turbulence + 1-cos gusts)")
DIAGNOSTICS = Endpoint("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "diagnostics",
                       "real-time factor, step time, overruns, rejected inputs, validity, flutter margin")
CLOCK = Endpoint("/clock", "rosgraph_msgs/msg/Clock", "clock", "simulated time (when publish_clock is true)")

RESET = Endpoint("~/reset", "std_srvs/srv/Trigger", doc="back to rest at initial_airspeed; clears ERROR")
PAUSE = Endpoint("~/pause", "std_srvs/srv/SetBool", doc="data=true pauses stepping, false resumes")
KICK = Endpoint("~/kick", "std_srvs/srv/Trigger", doc="tip-velocity impulse of kick_tip_velocity m/s")
ENABLE = Endpoint("~/enable", "std_srvs/srv/SetBool",
                  doc="wing_sim_controller: data=true closes the loop (state reset), false sends zero commands")
GUST = Endpoint("~/gust", "std_msgs/msg/Float64", "command",
                "vertical gust velocity, m/s, positive up, at the leading edge; held, added to the turbulence "
                "and any 1-cos gust")
TRIGGER_GUST = Endpoint("~/trigger_gust", "std_srvs/srv/Trigger",
                        doc="a 1-cos gust of gust_amplitude_mps, gust_gradient_m reaching the wing at the next tick")
RECORDER_PROGRESS = Endpoint("~/recorder_progress", "sensor_msgs/msg/TimeReference", "progress",
                             "published by each wing_sim_recorder: time_ref = simulated time up to which every "
                             "per-tick topic is written to its bag, source = the recorder's node name; "
                             "header.frame_id 'waiting' before anything is written (the node's backpressure)")

SUBSCRIPTIONS = (AIRSPEED, CONTROL_SURFACES, GUST, CONTROL_SURFACES_STAMPED)
PUBLICATIONS = (TIP_STATE, MODAL_STATE, TIP_POSE, ROOT_LOADS, TIP_IMU, WING_SHAPE, APPLIED_INPUTS, DIAGNOSTICS, CLOCK)
SERVICES = (RESET, PAUSE, KICK, TRIGGER_GUST)
RECORDED_TOPICS = SUBSCRIPTIONS + PUBLICATIONS
"""What a recording of a run holds: the commands and everything the node publishes."""
PER_TICK_TOPICS = (TIP_STATE, MODAL_STATE, TIP_POSE, ROOT_LOADS, APPLIED_INPUTS, CLOCK)
"""Topics published on every (state_decimation-th) tick: what a recorder's progress report covers."""


def modal_joint_names(n_bending: int, n_torsion: int) -> list[str]:
    """Joint names of ~/modal_state: bending_1..P then torsion_1..Q (order of the coordinates eta)."""
    return [f"bending_{k}" for k in range(1, n_bending + 1)] + [f"torsion_{j}" for j in range(1, n_torsion + 1)]


def flap_joint_names(n_flaps: int) -> list[str]:
    """flap_1..F, in the order of the wing file's flap list and of ~/control_surfaces entries."""
    return [f"flap_{k}" for k in range(1, n_flaps + 1)]


def input_joint_names(n_flaps: int) -> list[str]:
    """Joint names of ~/applied_inputs: airspeed, flap_k_command.., flap_k.., kick, gust_velocity."""
    flaps = flap_joint_names(n_flaps)
    return ["airspeed"] + [f"{f}_command" for f in flaps] + flaps + ["kick", GUST_JOINT]


def fully_qualified(name: str, node_name: str = NODE_NAME, namespace: str = "/") -> str:
    """Resolve `~/x` to `/<namespace>/<node_name>/x`; absolute names are returned unchanged."""
    if isinstance(name, Endpoint):
        name = name.name
    if name.startswith("/"):
        return name
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    if name.startswith("~/"):
        return f"{ns}/{node_name}/{name[2:]}"
    if name == "~":
        return f"{ns}/{node_name}"
    return f"{ns}/{name}"


def resolved_names(node_name: str = NODE_NAME, namespace: str = "/") -> dict[str, str]:
    """{relative or absolute name: fully-qualified name} for every topic and service of the node."""
    return {e.name: fully_qualified(e.name, node_name, namespace) for e in RECORDED_TOPICS + SERVICES}
