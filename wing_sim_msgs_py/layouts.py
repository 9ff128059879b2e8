"""The one definition of every wing_sim message layout, independent of the message library (no ROS import).

Each function builds a message through `m`, a namespace of constructors named like the ROS types
(`m.JointState(header=..., name=..., ...)`, keyword arguments only, omitted fields at their
defaults) plus `m.byte(int)` for `byte` fields:
- `wing_sim_msgs_py.conversions` passes the rclpy message classes (the node, the tools that publish);
- `wing_sim.bags.writer` passes rosbags typestore classes (bags written straight from the model,
  serialized by rosbags without rclpy).
So the node and `wing-sim simulate --bag` cannot drift apart in what a topic carries.
Arrays are passed as lists of Python floats; `m` converts them to what its library stores.

Frame `wing_root` (topics.FRAME_ROOT): x forward, y root -> tip along the undeformed elastic axis,
z up. Bending v (m, up) is +z; a nose-up twist phi (rad) is a rotation of -phi about +y; a tip-up
root bending moment is +x; a nose-up root torsion moment is -y.
"""
from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from wing_sim_msgs_py import topics

__all__ = ["TYPES", "LINE_STRIP", "ADD", "PROGRESS_WAITING", "time", "floats", "value_text",
           "joint_state", "tip_state", "modal_state", "tip_pose", "root_loads", "wing_shape", "applied_inputs",
           "diagnostics", "clock", "airspeed", "control_surfaces", "recorder_progress", "TEMPLATED",
           "joint_state_values", "tip_state_values", "modal_state_values", "tip_pose_values", "root_loads_values",
           "wing_shape_values", "applied_inputs_values", "tip_imu_values", "tip_state_row", "modal_state_row", "tip_pose_row",
           "root_loads_row", "applied_inputs_row", "tip_imu_row"]

TYPES = {
    "Time": "builtin_interfaces/msg/Time", "Header": "std_msgs/msg/Header",
    "JointState": "sensor_msgs/msg/JointState", "TimeReference": "sensor_msgs/msg/TimeReference",
    "PoseStamped": "geometry_msgs/msg/PoseStamped", "Pose": "geometry_msgs/msg/Pose",
    "Point": "geometry_msgs/msg/Point", "Quaternion": "geometry_msgs/msg/Quaternion",
    "WrenchStamped": "geometry_msgs/msg/WrenchStamped", "Wrench": "geometry_msgs/msg/Wrench",
    "Vector3": "geometry_msgs/msg/Vector3", "Marker": "visualization_msgs/msg/Marker",
    "ColorRGBA": "std_msgs/msg/ColorRGBA", "Float64": "std_msgs/msg/Float64",
    "Float64MultiArray": "std_msgs/msg/Float64MultiArray", "MultiArrayLayout": "std_msgs/msg/MultiArrayLayout",
    "MultiArrayDimension": "std_msgs/msg/MultiArrayDimension", "DiagnosticArray": "diagnostic_msgs/msg/DiagnosticArray",
    "DiagnosticStatus": "diagnostic_msgs/msg/DiagnosticStatus", "KeyValue": "diagnostic_msgs/msg/KeyValue",
    "Clock": "rosgraph_msgs/msg/Clock",
}
"""Constructor name in `m` -> ROS type string, for every type the layouts build."""

LINE_STRIP, ADD = 4, 0            # visualization_msgs/Marker constants
PROGRESS_WAITING = "waiting"      # header.frame_id of a recorder progress report sent before anything was written


def time(m, time_s):
    """builtin_interfaces/Time for a time in seconds (rounded to the nanosecond); an m.Time passes through."""
    if isinstance(time_s, m.Time):
        return time_s
    t = float(time_s)
    if not math.isfinite(t) or t < 0.0:
        raise ValueError(f"time_s must be finite and >= 0, got {time_s!r}")
    sec, nanosec = divmod(int(round(t * 1e9)), 1_000_000_000)
    return m.Time(sec=sec, nanosec=nanosec)


def floats(values, n: int | None = None, what: str = "values") -> list[float]:
    """values as a flat list of Python floats (checked to have n entries)."""
    out = np.asarray(values, dtype=float).ravel()
    if n is not None and out.size != n:
        raise ValueError(f"{what} must have {n} entries, got {out.size}")
    return out.tolist()


def _header(m, time_s, frame_id: str = topics.FRAME_ROOT):
    return m.Header(stamp=time(m, time_s), frame_id=frame_id)


def joint_state(m, time_s, names, position, velocity, effort=None):
    """sensor_msgs/JointState in wing_root; effort zeros where unused (rclpy's serializer pads an
    empty last array in a way rosbags' CDR reader rejects: PLATFORM-NOTES)."""
    n = len(names)
    return m.JointState(header=_header(m, time_s), name=list(names), position=floats(position, n, "position"),
                        velocity=floats(velocity, n, "velocity"),
                        effort=floats(np.zeros(n) if effort is None else effort, n, "effort"))


def tip_state(m, time_s, tip_deflection_m, tip_twist_rad, tip_deflection_rate_mps, tip_twist_rate_rad_s):
    """~/tip_state: joints tip_deflection (m, m/s), tip_twist (rad, rad/s); effort zeros."""
    return joint_state(m, time_s, topics.TIP_JOINTS, [tip_deflection_m, tip_twist_rad],
                       [tip_deflection_rate_mps, tip_twist_rate_rad_s])


def modal_state(m, time_s, eta, eta_d, n_bending: int):
    """~/modal_state: joints bending_1..P, torsion_1..Q; position eta, velocity eta_d; effort zeros."""
    eta = np.asarray(eta, dtype=float)
    if not 0 <= n_bending <= eta.size:
        raise ValueError(f"n_bending must be in 0..{eta.size}, got {n_bending}")
    return joint_state(m, time_s, topics.modal_joint_names(n_bending, eta.size - n_bending), eta, eta_d)


def tip_pose(m, time_s, span_m, tip_deflection_m, tip_twist_rad):
    """~/tip_pose in wing_root: position (0, span_m, tip_deflection_m); orientation = twist
    (rotation of -tip_twist_rad about +y). Bending slope is not in the orientation."""
    half = -0.5 * float(tip_twist_rad)
    pose = m.Pose(position=m.Point(x=0.0, y=float(span_m), z=float(tip_deflection_m)),
                  orientation=m.Quaternion(x=0.0, y=math.sin(half), z=0.0, w=math.cos(half)))
    return m.PoseStamped(header=_header(m, time_s), pose=pose)


def root_loads(m, time_s, root_shear_n, root_bending_moment_nm, root_torsion_nm):
    """~/root_loads in wing_root: force.z = shear, torque.x = bending moment, torque.y = -torsion."""
    wrench = m.Wrench(force=m.Vector3(x=0.0, y=0.0, z=float(root_shear_n)),
                      torque=m.Vector3(x=float(root_bending_moment_nm), y=-float(root_torsion_nm), z=0.0))
    return m.WrenchStamped(header=_header(m, time_s), wrench=wrench)


def wing_shape(m, time_s, s_m, v_m, line_width_m: float = 0.05, rgba=(0.1, 0.4, 0.9, 1.0), marker_id: int = 0):
    """~/wing_shape: LINE_STRIP through (0, s, v(s)) in wing_root (ns topics.SHAPE_NAMESPACE)."""
    s = floats(s_m)
    v = floats(v_m, len(s), "v_m")
    r, g, b, a = (float(c) for c in rgba)
    return m.Marker(header=_header(m, time_s), ns=topics.SHAPE_NAMESPACE, id=int(marker_id), type=LINE_STRIP,
                    action=ADD, pose=m.Pose(position=m.Point(x=0.0, y=0.0, z=0.0),
                                            orientation=m.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
                    scale=m.Vector3(x=float(line_width_m), y=0.0, z=0.0), color=m.ColorRGBA(r=r, g=g, b=b, a=a),
                    points=[m.Point(x=0.0, y=si, z=vi) for si, vi in zip(s, v)])


def applied_inputs(m, time_s, airspeed_mps, airspeed_rate_mps2, flap_command_rad, flap_rad, flap_rate_rad_s,
                   kick_mps=0.0, gust_mps=0.0):
    """~/applied_inputs: joints airspeed, flap_k_command, flap_k, kick, gust_velocity (topics.input_joint_names).
    position: m/s, rad, rad, m/s, m/s; velocity: m/s^2, 0, rad/s, 0, 0; effort zeros."""
    cmd = np.asarray(flap_command_rad, float).ravel()
    n = cmd.size
    flap = np.asarray(flap_rad, float).ravel()
    rate = np.asarray(flap_rate_rad_s, float).ravel()
    if flap.size != n or rate.size != n:
        raise ValueError(f"flap_rad and flap_rate_rad_s must have {n} entries like flap_command_rad")
    position = np.concatenate([[airspeed_mps], cmd, flap, [kick_mps, gust_mps]])
    velocity = np.concatenate([[airspeed_rate_mps2], np.zeros(n), rate, [0.0, 0.0]])
    return joint_state(m, time_s, topics.input_joint_names(n), position, velocity)


def value_text(value) -> str:
    """A diagnostic value as text that round-trips (floats with repr, bools 'true'/'false')."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def diagnostics(m, time_s, level: int, message: str, values: Mapping[str, object], node_name: str = topics.NODE_NAME):
    """/diagnostics: one status named '<node_name>: simulation' (levels 0 OK, 1 WARN, 2 ERROR, 3 STALE)."""
    if int(level) not in (0, 1, 2, 3):
        raise ValueError(f"level must be 0..3, got {level!r}")
    status = m.DiagnosticStatus(level=m.byte(int(level)), name=f"{node_name}: {topics.DIAGNOSTIC_NAME}",
                                message=str(message), hardware_id=topics.HARDWARE_ID,
                                values=[m.KeyValue(key=str(k), value=value_text(v)) for k, v in values.items()])
    return m.DiagnosticArray(header=m.Header(stamp=time(m, time_s), frame_id=""), status=[status])


def clock(m, time_s):
    """/clock: rosgraph_msgs/Clock of the simulated time (s)."""
    return m.Clock(clock=time(m, time_s))


def airspeed(m, airspeed_mps: float):
    """std_msgs/Float64 airspeed command, m/s."""
    return m.Float64(data=float(airspeed_mps))


def control_surfaces(m, flap_rad):
    """std_msgs/Float64MultiArray of flap commands, rad, one entry per flap (dimension label 'flaps')."""
    data = floats(flap_rad)
    layout = m.MultiArrayLayout(dim=[m.MultiArrayDimension(label="flaps", size=len(data), stride=len(data))],
                                data_offset=0)
    return m.Float64MultiArray(layout=layout, data=data)


def recorder_progress(m, source: str, written_time_s: float | None):
    """~/recorder_progress: time_ref (and header.stamp) = written_time_s, source = recorder name;
    before anything is written time_ref is 0 and header.frame_id is 'waiting'."""
    t = time(m, 0.0 if written_time_s is None else written_time_s)
    return m.TimeReference(header=m.Header(stamp=t, frame_id=PROGRESS_WAITING if written_time_s is None else ""),
                           time_ref=time(m, t), source=str(source))


# ---------------------------------------------------------------- blocks of ticks (wing_sim_msgs_py.cdr)
# The vectorised twins of the per-tick layouts above: every float64 of N messages in serialisation
# order, (N, k), for cdr.Template.fill (strings and stamps are the template's). Same arithmetic as
# the scalar layouts (math.sin/cos for the quaternion), so the bytes are the same: test_cdr.py.

TEMPLATED = ("tip_state", "modal_state", "tip_pose", "root_loads", "applied_inputs", "tip_imu")
"""The layouts with a block twin `<name>_values`."""


def _columns(*arrays) -> np.ndarray:
    cols = [np.asarray(a, dtype=float) for a in arrays]
    n = max(c.shape[0] for c in cols if c.ndim)
    return np.column_stack([c if c.ndim == 2 else np.broadcast_to(c, (n,)) for c in cols])


def joint_state_values(position, velocity) -> np.ndarray:
    """joint_state values for N ticks: position (N, n), velocity (N, n); effort zeros -> (N, 3n)."""
    p = np.asarray(position, dtype=float)
    v = np.asarray(velocity, dtype=float)
    if p.ndim != 2 or v.shape != p.shape:
        raise ValueError(f"position and velocity must both be (N, n), got {p.shape} and {v.shape}")
    return np.hstack([p, v, np.zeros_like(p)])


def tip_state_values(tip_deflection_m, tip_twist_rad, tip_deflection_rate_mps, tip_twist_rate_rad_s) -> np.ndarray:
    """tip_state values for N ticks (each argument (N,)) -> (N, 6)."""
    return joint_state_values(_columns(tip_deflection_m, tip_twist_rad),
                              _columns(tip_deflection_rate_mps, tip_twist_rate_rad_s))


def modal_state_values(eta, eta_d) -> np.ndarray:
    """modal_state values for N ticks: eta, eta_d (N, n) -> (N, 3n)."""
    return joint_state_values(eta, eta_d)


def tip_pose_values(span_m: float, tip_deflection_m, tip_twist_rad) -> np.ndarray:
    """tip_pose values for N ticks: position (0, span, v), orientation (0, sin(-phi/2), 0, cos(-phi/2)) -> (N, 7)."""
    half = (-0.5 * np.asarray(tip_twist_rad, dtype=float)).tolist()
    return _columns(0.0, float(span_m), tip_deflection_m, 0.0, [math.sin(h) for h in half], 0.0,
                    [math.cos(h) for h in half])


def root_loads_values(root_shear_n, root_bending_moment_nm, root_torsion_nm) -> np.ndarray:
    """root_loads values for N ticks: force (0, 0, shear), torque (moment, -torsion, 0) -> (N, 6)."""
    return _columns(0.0, 0.0, root_shear_n, root_bending_moment_nm, -np.asarray(root_torsion_nm, dtype=float), 0.0)


def applied_inputs_values(airspeed_mps, airspeed_rate_mps2, flap_command_rad, flap_rad, flap_rate_rad_s,
                          kick_mps, gust_mps) -> np.ndarray:
    """applied_inputs values for N ticks: scalars (N,), flap arrays (N, n_flaps) -> (N, 3 (2 n_flaps + 3))."""
    cmd = np.asarray(flap_command_rad, dtype=float)
    position = _columns(airspeed_mps, cmd, flap_rad, kick_mps, gust_mps)
    velocity = _columns(airspeed_rate_mps2, np.zeros_like(cmd), flap_rate_rad_s, 0.0, 0.0)
    return joint_state_values(position, velocity)


def wing_shape_values(s_m, v_m, line_width_m: float = 0.05) -> np.ndarray:
    """~/wing_shape (`wing_shape`) values for N messages of k points: pose position (0, 0, 0),
    orientation (0, 0, 0, 1), scale (line width, 0, 0), points (0, s, v) for s_m (k,) and v_m (N, k)
    -> (N, 10 + 3k); the color is float32, fixed by the template."""
    s = np.asarray(s_m, dtype=float)
    v = np.asarray(v_m, dtype=float)
    if s.ndim != 1 or v.ndim != 2 or v.shape[1] != s.size:
        raise ValueError(f"s_m must be (k,) and v_m (N, k), got {s.shape} and {v.shape}")
    out = np.zeros((v.shape[0], 10 + 3 * s.size))
    out[:, 6], out[:, 7] = 1.0, float(line_width_m)
    out[:, 11::3], out[:, 12::3] = s, v
    return out


def tip_imu_values(tip_twist_rad, linear_acceleration_mps2, angular_velocity_rad_s, acceleration_variance: float = 0.0,
                   angular_rate_variance: float = 0.0) -> np.ndarray:
    """~/tip_imu (sensor_msgs/Imu, conversions.tip_imu_msg) values for N ticks: orientation (0, sin(-phi/2),
    0, cos(-phi/2)), its covariance zeros, angular velocity (N, 3) and its diagonal covariance, linear
    acceleration (N, 3) and its diagonal covariance -> (N, 37)."""
    half = (-0.5 * np.asarray(tip_twist_rad, dtype=float)).tolist()
    return _columns(0.0, [math.sin(h) for h in half], 0.0, [math.cos(h) for h in half], *([0.0] * 9),
                    np.asarray(angular_velocity_rad_s, dtype=float), *_diagonal(angular_rate_variance),
                    np.asarray(linear_acceleration_mps2, dtype=float), *_diagonal(acceleration_variance))


# ---------------------------------------------------------------- one tick (wing_sim_msgs_py.cdr.Template.one)
# The same values as one row of the block twins, as a list of Python floats: numpy's per-call
# overhead on one tick's dozens of tiny columns costs more than the message (the node publishes
# tick by tick). test_cdr.py holds both against the serialisers byte for byte.

def _diagonal(variance: float) -> list[float]:
    return [float(variance) if i % 4 == 0 else 0.0 for i in range(9)]


def tip_state_row(tip_deflection_m, tip_twist_rad, tip_deflection_rate_mps, tip_twist_rate_rad_s) -> list[float]:
    """One tick of tip_state_values."""
    return [float(tip_deflection_m), float(tip_twist_rad), float(tip_deflection_rate_mps), float(tip_twist_rate_rad_s),
            0.0, 0.0]


def modal_state_row(eta, eta_d) -> list[float]:
    """One tick of modal_state_values (eta, eta_d: arrays of the n modes)."""
    eta, eta_d = np.asarray(eta, dtype=float).tolist(), np.asarray(eta_d, dtype=float).tolist()
    return eta + eta_d + [0.0] * len(eta)


def tip_pose_row(span_m: float, tip_deflection_m, tip_twist_rad) -> list[float]:
    """One tick of tip_pose_values."""
    half = -0.5 * float(tip_twist_rad)
    return [0.0, float(span_m), float(tip_deflection_m), 0.0, math.sin(half), 0.0, math.cos(half)]


def root_loads_row(root_shear_n, root_bending_moment_nm, root_torsion_nm) -> list[float]:
    """One tick of root_loads_values."""
    return [0.0, 0.0, float(root_shear_n), float(root_bending_moment_nm), -float(root_torsion_nm), 0.0]


def applied_inputs_row(airspeed_mps, airspeed_rate_mps2, flap_command_rad, flap_rad, flap_rate_rad_s, kick_mps,
                       gust_mps) -> list[float]:
    """One tick of applied_inputs_values (flap arrays of the n flaps)."""
    cmd = np.asarray(flap_command_rad, dtype=float).tolist()
    position = [float(airspeed_mps), *cmd, *np.asarray(flap_rad, dtype=float).tolist(), float(kick_mps), float(gust_mps)]
    velocity = [float(airspeed_rate_mps2), *([0.0] * len(cmd)), *np.asarray(flap_rate_rad_s, dtype=float).tolist(),
                0.0, 0.0]
    return position + velocity + [0.0] * len(position)


def tip_imu_row(tip_twist_rad, linear_acceleration_mps2, angular_velocity_rad_s, acceleration_variance: float = 0.0,
                angular_rate_variance: float = 0.0) -> list[float]:
    """One tick of tip_imu_values (3-vectors)."""
    half = -0.5 * float(tip_twist_rad)
    return [0.0, math.sin(half), 0.0, math.cos(half), *([0.0] * 9),
            *np.asarray(angular_velocity_rad_s, dtype=float).tolist(), *_diagonal(angular_rate_variance),
            *np.asarray(linear_acceleration_mps2, dtype=float).tolist(), *_diagonal(acceleration_variance)]
