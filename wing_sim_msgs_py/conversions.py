"""Pure conversions between plain data (floats, numpy arrays; SI units) and wing_sim's ROS messages.

Every `*_msg` builder takes a stamp (builtin_interfaces/Time, or seconds as a float) and returns a
new rclpy message, built by the layout of `wing_sim_msgs_py.layouts` (the one definition, shared
with the rosbags path of wing_sim.bags.writer); every `*_from_msg` reader returns plain data (a
frozen dataclass of floats/arrays) and reads rclpy and rosbags messages alike.
JointState messages fill position, velocity AND effort (effort zeros where unused): rclpy's
serializer pads an empty last array in a way rosbags' CDR reader rejects.

Frame `wing_root` (topics.FRAME_ROOT): x forward, y root -> tip along the undeformed elastic axis,
z up. Bending v (m, up) is +z; a nose-up twist phi (rad) is a rotation of -phi about +y; a tip-up
root bending moment is +x; a nose-up root torsion moment is -y.
"""
from __future__ import annotations

import importlib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState, TimeReference
from std_msgs.msg import Float64, Float64MultiArray
from visualization_msgs.msg import Marker

from wing_sim_msgs_py import cdr, layouts, topics
from wing_sim_msgs_py.topics import ERROR, OK, STALE, WARN  # DiagnosticStatus levels, re-exported

__all__ = [
    "stamp", "seconds", "message_class",
    "airspeed_msg", "airspeed_from_msg", "control_surfaces_msg", "control_surfaces_from_msg",
    "TipState", "tip_state_msg", "tip_state_from_msg",
    "ModalState", "modal_state_msg", "modal_state_from_msg",
    "TipPose", "tip_pose_msg", "tip_pose_from_msg",
    "RootLoads", "root_loads_msg", "root_loads_from_msg", "TipImu", "tip_imu_msg", "tip_imu_from_msg",
    "control_surfaces_stamped_msg", "control_surfaces_stamped_from_msg",
    "WingShape", "wing_shape_msg", "wing_shape_from_msg",
    "AppliedInputs", "applied_inputs_msg", "applied_inputs_from_msg", "gust_msg", "gust_from_msg",
    "DiagnosticRecord", "diagnostics_msg", "diagnostics_from_msg", "OK", "WARN", "ERROR", "STALE",
    "clock_msg", "clock_from_msg", "RecorderProgress", "recorder_progress_msg", "recorder_progress_from_msg",
    "rclpy_fielddefs", "StateBytes",
]


# ---------------------------------------------------------------- time

def stamp(time_s) -> Time:
    """builtin_interfaces/Time for a time in seconds (rounded to the nanosecond); a Time passes through."""
    return layouts.time(_RCLPY, time_s)


def seconds(time_msg) -> float:
    """Seconds of a builtin_interfaces/Time (or of a message's header.stamp, or of a Clock)."""
    t = getattr(time_msg, "header", None)
    t = t.stamp if t is not None else getattr(time_msg, "clock", time_msg)
    return t.sec + 1e-9 * t.nanosec


def message_class(type_name: str):
    """The rclpy message/service class for a type string like 'sensor_msgs/msg/JointState'."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


_RCLPY = SimpleNamespace(byte=lambda value: bytes([value]),
                         **{name: message_class(type_name) for name, type_name in layouts.TYPES.items()})
"""The layouts' message namespace for rclpy: the message classes, `byte` fields as bytes."""


def _joint(msg: JointState, name: str) -> int:
    try:
        return list(msg.name).index(name)
    except ValueError:
        raise ValueError(f"JointState has no joint {name!r} (names: {list(msg.name)})") from None


# ---------------------------------------------------------------- commands

def airspeed_msg(airspeed_mps: float) -> Float64:
    """std_msgs/Float64 airspeed command, m/s."""
    return layouts.airspeed(_RCLPY, airspeed_mps)


def airspeed_from_msg(msg: Float64) -> float:
    """Airspeed command in m/s (not validated: the node decides what it accepts)."""
    return float(msg.data)


def control_surfaces_msg(flap_rad) -> Float64MultiArray:
    """std_msgs/Float64MultiArray of flap commands, rad, one entry per flap (dimension label 'flaps')."""
    return layouts.control_surfaces(_RCLPY, flap_rad)


def control_surfaces_from_msg(msg: Float64MultiArray) -> np.ndarray:
    """Flap commands (rad) as a float array, in message order (not validated)."""
    return np.asarray(msg.data, dtype=float)


def control_surfaces_stamped_msg(time_s, flap_rad) -> JointState:
    """~/control_surfaces_stamped: joints flap_1..F, position = command (rad), stamped with the time
    (s) of the measurement the command answers; velocity and effort zeros."""
    data = layouts.floats(flap_rad)
    return layouts.joint_state(_RCLPY, time_s, topics.flap_joint_names(len(data)), data, np.zeros(len(data)))


def control_surfaces_stamped_from_msg(msg: JointState) -> tuple[float, np.ndarray]:
    """(stamp s, flap commands rad) in message order (not validated)."""
    return seconds(msg), np.asarray(msg.position, dtype=float)


# ---------------------------------------------------------------- tip and modal state

@dataclass(frozen=True)
class TipState:
    """Elastic-axis tip: deflection (m, up) and twist (rad, nose up), their rates, at time_s."""

    time_s: float
    tip_deflection_m: float
    tip_twist_rad: float
    tip_deflection_rate_mps: float
    tip_twist_rate_rad_s: float


def tip_state_msg(time_s, tip_deflection_m, tip_twist_rad, tip_deflection_rate_mps, tip_twist_rate_rad_s) -> JointState:
    """~/tip_state: joints tip_deflection (m, m/s), tip_twist (rad, rad/s); effort zeros."""
    return layouts.tip_state(_RCLPY, time_s, tip_deflection_m, tip_twist_rad, tip_deflection_rate_mps,
                             tip_twist_rate_rad_s)


def tip_state_from_msg(msg: JointState) -> TipState:
    d, t = _joint(msg, "tip_deflection"), _joint(msg, "tip_twist")
    return TipState(seconds(msg), msg.position[d], msg.position[t], msg.velocity[d], msg.velocity[t])


@dataclass(frozen=True)
class ModalState:
    """Generalized coordinates eta = [q_1..q_P (m), p_1..p_Q (rad)] and their rates at time_s."""

    time_s: float
    n_bending: int
    eta: np.ndarray
    eta_d: np.ndarray


def modal_state_msg(time_s, eta, eta_d, n_bending: int) -> JointState:
    """~/modal_state: joints bending_1..P, torsion_1..Q; position eta, velocity eta_d; effort zeros."""
    return layouts.modal_state(_RCLPY, time_s, eta, eta_d, n_bending)


def modal_state_from_msg(msg: JointState) -> ModalState:
    n_bending = sum(1 for n in msg.name if n.startswith("bending_"))
    return ModalState(seconds(msg), n_bending, np.asarray(msg.position, float), np.asarray(msg.velocity, float))


# ---------------------------------------------------------------- pose, loads, shape

@dataclass(frozen=True)
class TipPose:
    """Tip of the elastic axis: spanwise position (m), deflection (m, up), twist (rad, nose up)."""

    time_s: float
    span_m: float
    tip_deflection_m: float
    tip_twist_rad: float


def tip_pose_msg(time_s, span_m, tip_deflection_m, tip_twist_rad) -> PoseStamped:
    """~/tip_pose in wing_root: position (0, span_m, tip_deflection_m); orientation = twist
    (rotation of -tip_twist_rad about +y). Bending slope is not in the orientation."""
    return layouts.tip_pose(_RCLPY, time_s, span_m, tip_deflection_m, tip_twist_rad)


def tip_pose_from_msg(msg: PoseStamped) -> TipPose:
    q = msg.pose.orientation
    return TipPose(seconds(msg), msg.pose.position.y, msg.pose.position.z, -2.0 * math.atan2(q.y, q.w))


@dataclass(frozen=True)
class RootLoads:
    """Root shear force (N, up), bending moment (N m, tip up), torsion moment (N m, nose up)."""

    time_s: float
    root_shear_n: float
    root_bending_moment_nm: float
    root_torsion_nm: float


def root_loads_msg(time_s, root_shear_n, root_bending_moment_nm, root_torsion_nm) -> WrenchStamped:
    """~/root_loads in wing_root: force.z = shear, torque.x = bending moment, torque.y = -torsion."""
    return layouts.root_loads(_RCLPY, time_s, root_shear_n, root_bending_moment_nm, root_torsion_nm)


def root_loads_from_msg(msg: WrenchStamped) -> RootLoads:
    w = msg.wrench
    return RootLoads(seconds(msg), w.force.z, w.torque.x, -w.torque.y)


@dataclass(frozen=True)
class TipImu:
    """Tip IMU in wing_tip: linear acceleration (3, m/s^2), angular velocity (3, rad/s), twist (rad)."""

    time_s: float
    linear_acceleration_mps2: np.ndarray
    angular_velocity_rad_s: np.ndarray
    tip_twist_rad: float


def tip_imu_msg(time_s, linear_acceleration_mps2, angular_velocity_rad_s, tip_twist_rad,
                acceleration_variance: float = 0.0, angular_rate_variance: float = 0.0) -> Imu:
    """~/tip_imu: sensor_msgs/Imu in wing_tip; orientation = the frame's twist in wing_root (rotation of
    -tip_twist_rad about +y, covariance unknown: zeros), diagonal covariances = the noise variances."""
    msg = Imu()
    msg.header.stamp = stamp(time_s)
    msg.header.frame_id = topics.FRAME_TIP
    half = -0.5 * float(tip_twist_rad)
    msg.orientation.y, msg.orientation.w = math.sin(half), math.cos(half)
    a = layouts.floats(linear_acceleration_mps2, 3, "linear_acceleration_mps2")
    w = layouts.floats(angular_velocity_rad_s, 3, "angular_velocity_rad_s")
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = a
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = w
    msg.linear_acceleration_covariance = [float(acceleration_variance) if i % 4 == 0 else 0.0 for i in range(9)]
    msg.angular_velocity_covariance = [float(angular_rate_variance) if i % 4 == 0 else 0.0 for i in range(9)]
    return msg


def tip_imu_from_msg(msg: Imu) -> TipImu:
    a, w, q = msg.linear_acceleration, msg.angular_velocity, msg.orientation
    return TipImu(seconds(msg), np.array([a.x, a.y, a.z]), np.array([w.x, w.y, w.z]), -2.0 * math.atan2(q.y, q.w))


@dataclass(frozen=True)
class WingShape:
    """Deformed elastic axis: span stations s_m (m) and deflections v_m (m, up)."""

    time_s: float
    s_m: np.ndarray
    v_m: np.ndarray


def wing_shape_msg(time_s, s_m, v_m, line_width_m: float = 0.05,
                   rgba=(0.1, 0.4, 0.9, 1.0), marker_id: int = 0) -> Marker:
    """~/wing_shape: LINE_STRIP through (0, s, v(s)) in wing_root (ns topics.SHAPE_NAMESPACE)."""
    return layouts.wing_shape(_RCLPY, time_s, s_m, v_m, line_width_m, rgba, marker_id)


def wing_shape_from_msg(msg: Marker) -> WingShape:
    return WingShape(seconds(msg), np.array([p.y for p in msg.points]), np.array([p.z for p in msg.points]))


# ---------------------------------------------------------------- applied inputs

@dataclass(frozen=True)
class AppliedInputs:
    """What one tick applied: airspeed given to the model (m/s) and its rate (m/s^2), flap commands
    given to the actuator model (rad), actuator flap angles (rad) and rates (rad/s), kick (m/s),
    vertical gust velocity at the end of the tick (m/s; 0 in recordings made before it was sent)."""

    time_s: float
    airspeed_mps: float
    airspeed_rate_mps2: float
    flap_command_rad: np.ndarray
    flap_rad: np.ndarray
    flap_rate_rad_s: np.ndarray
    kick_mps: float
    gust_mps: float = 0.0


def applied_inputs_msg(time_s, airspeed_mps, airspeed_rate_mps2, flap_command_rad, flap_rad,
                       flap_rate_rad_s, kick_mps=0.0, gust_mps=0.0) -> JointState:
    """~/applied_inputs: joints airspeed, flap_k_command, flap_k, kick, gust_velocity (topics.input_joint_names).
    position: m/s, rad, rad, m/s, m/s; velocity: m/s^2, 0, rad/s, 0, 0; effort zeros."""
    return layouts.applied_inputs(_RCLPY, time_s, airspeed_mps, airspeed_rate_mps2, flap_command_rad, flap_rad,
                                  flap_rate_rad_s, kick_mps, gust_mps)


def applied_inputs_from_msg(msg: JointState) -> AppliedInputs:
    """Also reads recordings made before the gust_velocity joint (gust_mps 0 there)."""
    gust = bool(msg.name) and msg.name[-1] == topics.GUST_JOINT
    n = (len(msg.name) - 2 - int(gust)) // 2
    p, v = np.asarray(msg.position, float), np.asarray(msg.velocity, float)
    return AppliedInputs(seconds(msg), float(p[0]), float(v[0]), p[1:1 + n], p[1 + n:1 + 2 * n],
                         v[1 + n:1 + 2 * n], float(p[1 + 2 * n]), float(p[-1]) if gust else 0.0)


def gust_msg(gust_mps: float) -> Float64:
    """std_msgs/Float64 vertical gust velocity, m/s, positive up (~/gust)."""
    return Float64(data=float(gust_mps))


def gust_from_msg(msg: Float64) -> float:
    """Vertical gust velocity in m/s (not validated: the node decides what it accepts)."""
    return float(msg.data)


# ---------------------------------------------------------------- diagnostics and clock

@dataclass(frozen=True)
class DiagnosticRecord:
    """One DiagnosticStatus as plain data: level (0 OK, 1 WARN, 2 ERROR, 3 STALE), values as strings."""

    time_s: float
    name: str
    level: int
    message: str
    hardware_id: str
    values: dict

    def number(self, key: str) -> float:
        """A value parsed as float (ValueError naming the key if absent or not numeric)."""
        try:
            return float(self.values[key])
        except (KeyError, ValueError):
            raise ValueError(f"diagnostic {self.name!r}: no numeric value {key!r}") from None


def diagnostics_msg(time_s, level: int, message: str, values: Mapping[str, object],
                    node_name: str = topics.NODE_NAME) -> DiagnosticArray:
    """/diagnostics: one status named '<node_name>: simulation'; values formatted to round-trip
    (floats with repr, bools 'true'/'false')."""
    return layouts.diagnostics(_RCLPY, time_s, level, message, values, node_name)


def diagnostics_from_msg(msg: DiagnosticArray) -> list[DiagnosticRecord]:
    t = seconds(msg)
    out = []
    for s in msg.status:
        level = s.level[0] if isinstance(s.level, (bytes, bytearray)) else int(s.level)
        out.append(DiagnosticRecord(t, s.name, int(level), s.message, s.hardware_id,
                                    {kv.key: kv.value for kv in s.values}))
    return out


def clock_msg(time_s) -> Clock:
    """/clock: rosgraph_msgs/Clock of the simulated time (s)."""
    return layouts.clock(_RCLPY, time_s)


def clock_from_msg(msg: Clock) -> float:
    return seconds(msg)


# ---------------------------------------------------------------- recorder progress

@dataclass(frozen=True)
class RecorderProgress:
    """A recorder's report: its node name, and the simulated time (s) up to which it has written
    every per-tick topic (None: nothing written yet)."""

    source: str
    written_time_s: float | None


def recorder_progress_msg(source: str, written_time_s: float | None) -> TimeReference:
    """~/recorder_progress: time_ref (and header.stamp) = written_time_s, source = recorder name;
    before anything is written time_ref is 0 and header.frame_id is 'waiting'."""
    return layouts.recorder_progress(_RCLPY, source, written_time_s)


def recorder_progress_from_msg(msg: TimeReference) -> RecorderProgress:
    waiting = msg.header.frame_id == layouts.PROGRESS_WAITING
    return RecorderProgress(msg.source, None if waiting else msg.time_ref.sec + 1e-9 * msg.time_ref.nanosec)


# ---------------------------------------------------------------- per-tick messages as CDR bytes

_PRIMITIVES = {"double": "float64", "float": "float32", "boolean": "bool", "octet": "byte"}


def _field_type(type_string: str, out: dict) -> tuple:
    """An rclpy field type string ('sequence<double>', 'double[9]', 'std_msgs/Header', 'string') as a
    rosbags field definition (node type, detail), nested message types added to `out`."""
    if type_string.startswith("sequence<"):
        return 4, (_field_type(type_string[9:-1].split(",")[0], out), 0)
    if type_string.endswith("]"):
        inner, size = type_string[:-1].rsplit("[", 1)
        return 3, (_field_type(inner, out), int(size))
    if "/" in type_string:
        package, name = type_string.split("/")
        full = f"{package}/msg/{name}"
        rclpy_fielddefs(message_class(full), out)
        return 2, full
    return 1, (_PRIMITIVES.get(type_string, type_string.split("<")[0]), 0)


def rclpy_fielddefs(cls, out: dict | None = None) -> dict:
    """Field definitions of an rclpy message class and the types it nests, in the format of a rosbags
    typestore's `fielddefs` (what cdr.layout_offsets walks): type name -> ((), [(field, (node type, detail))])."""
    out = {} if out is None else out
    name = f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"
    if name not in out:
        out[name] = ((), [])
        out[name] = ((), [(field, _field_type(t, out)) for field, t in cls.get_fields_and_field_types().items()])
    return out


class StateBytes:
    """The node's per-tick messages as CDR bytes, for rclpy's Publisher.publish(bytes): cdr.Templates of
    rclpy's own serialisation of each layout (the run's joint names and frames), filled by the layouts'
    block twins. The same bytes as serialize_message of the *_msg builders (test_cdr.py)."""

    ENTRIES = (topics.TIP_STATE, topics.MODAL_STATE, topics.TIP_POSE, topics.ROOT_LOADS, topics.TIP_IMU,
               topics.APPLIED_INPUTS, topics.CLOCK)

    def __init__(self, n_bending: int, n_modes: int, n_flaps: int, span_m: float):
        from rclpy.serialization import serialize_message

        z, f, v3 = np.zeros(n_modes), np.zeros(n_flaps), np.zeros(3)
        references = {topics.TIP_STATE: tip_state_msg(0.0, 0.0, 0.0, 0.0, 0.0),
                      topics.MODAL_STATE: modal_state_msg(0.0, z, z, n_bending),
                      topics.TIP_POSE: tip_pose_msg(0.0, span_m, 0.0, 0.0),
                      topics.ROOT_LOADS: root_loads_msg(0.0, 0.0, 0.0, 0.0),
                      topics.TIP_IMU: tip_imu_msg(0.0, v3, v3, 0.0),
                      topics.APPLIED_INPUTS: applied_inputs_msg(0.0, 0.0, 0.0, f, f, f, 0.0, 0.0),
                      topics.CLOCK: clock_msg(0.0)}
        self.span_m = float(span_m)
        self.templates = {e: cdr.Template(serialize_message(msg), *cdr.layout_offsets(
            rclpy_fielddefs(type(msg)), msg, e.type)) for e, msg in references.items()}
        self._one = {e: t.one for e, t in self.templates.items()}

    def tip_state(self, stamp_ns: int, tip_deflection_m, tip_twist_rad, tip_deflection_rate_mps, tip_twist_rate_rad_s) -> bytes:
        return self._one[topics.TIP_STATE](layouts.tip_state_row(
            tip_deflection_m, tip_twist_rad, tip_deflection_rate_mps, tip_twist_rate_rad_s), stamp_ns)

    def modal_state(self, stamp_ns: int, eta, eta_d) -> bytes:
        return self._one[topics.MODAL_STATE](layouts.modal_state_row(eta, eta_d), stamp_ns)

    def tip_pose(self, stamp_ns: int, tip_deflection_m, tip_twist_rad) -> bytes:
        return self._one[topics.TIP_POSE](layouts.tip_pose_row(self.span_m, tip_deflection_m, tip_twist_rad), stamp_ns)

    def root_loads(self, stamp_ns: int, root_shear_n, root_bending_moment_nm, root_torsion_nm) -> bytes:
        return self._one[topics.ROOT_LOADS](layouts.root_loads_row(
            root_shear_n, root_bending_moment_nm, root_torsion_nm), stamp_ns)

    def tip_imu(self, stamp_ns: int, linear_acceleration_mps2, angular_velocity_rad_s, tip_twist_rad,
                acceleration_variance: float = 0.0, angular_rate_variance: float = 0.0) -> bytes:
        return self._one[topics.TIP_IMU](layouts.tip_imu_row(
            tip_twist_rad, linear_acceleration_mps2, angular_velocity_rad_s, acceleration_variance,
            angular_rate_variance), stamp_ns)

    def applied_inputs(self, stamp_ns: int, airspeed_mps, airspeed_rate_mps2, flap_command_rad, flap_rad,
                       flap_rate_rad_s, kick_mps=0.0, gust_mps=0.0) -> bytes:
        return self._one[topics.APPLIED_INPUTS](layouts.applied_inputs_row(
            airspeed_mps, airspeed_rate_mps2, flap_command_rad, flap_rad, flap_rate_rad_s, kick_mps, gust_mps), stamp_ns)

    def clock(self, stamp_ns: int) -> bytes:
        return self._one[topics.CLOCK]((), stamp_ns)
