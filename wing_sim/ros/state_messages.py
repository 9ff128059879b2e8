"""The state messages of one tick: tip state, modal state, tip pose, root loads, tip IMU and the
applied inputs, all with one stamp, published on the node's publishers (topic name -> publisher).

The messages are made once per model by the conversions builders (so they carry the builders'
layout: joint names, frames, zero fields) and only their numbers are refilled at every tick.
Why: building six rclpy messages anew (every nested Header, Time, Vector3 ... through keyword
constructors) was most of a 1 kHz tick's CPU time, and under SCHED_FIFO that CPU share is what
the kernel's real-time limits act on (docs/ros_interface.md, "Stepping and pacing"). rclpy
serialises a message inside `publish`, so refilling it afterwards cannot change what was sent.
test_state_messages.py checks the bytes against the builders'.
"""
from __future__ import annotations

import math
from array import array

import numpy as np

from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import topics

__all__ = ["StateMessages"]


def _doubles(values) -> array:
    """values (scalars or arrays) as one flat float64 array.array, what rclpy stores for float64[]."""
    return array("d", np.concatenate([np.ravel(np.asarray(v, dtype=float)) for v in values]).tobytes())


class StateMessages:
    """The per-tick messages of a model with n_bending bending modes, n_modes modes in all,
    n_flaps flaps and span span_m (m); make a new one when the model changes."""

    def __init__(self, *, n_bending: int, n_modes: int, n_flaps: int, span_m: float):
        z, f, v3 = np.zeros(n_modes), np.zeros(n_flaps), np.zeros(3)
        self.n_flaps = int(n_flaps)
        self._tip_state = cv.tip_state_msg(0.0, 0.0, 0.0, 0.0, 0.0)
        self._modal_state = cv.modal_state_msg(0.0, z, z, n_bending)
        self._tip_pose = cv.tip_pose_msg(0.0, span_m, 0.0, 0.0)
        self._root_loads = cv.root_loads_msg(0.0, 0.0, 0.0, 0.0)
        self._tip_imu = cv.tip_imu_msg(0.0, v3, v3, 0.0)
        self._imu_variances = (0.0, 0.0)
        self._applied_inputs = cv.applied_inputs_msg(0.0, 0.0, 0.0, f, f, f, 0.0, 0.0)
        self._flap_zeros = np.zeros(n_flaps)

    def fill(self, st, reading, noise, *, airspeed_mps: float, airspeed_rate_mps2: float, flap_command_rad,
             kick_mps: float, gust_mps: float) -> list:
        """(topic name, message) of every state topic for the SimState `st` of a tick with the sensor
        `reading` (its `noise`: SensorNoise) and the inputs applied at the tick: airspeed (m/s) and its
        rate (m/s^2), flap commands (rad), the tip-velocity kick (m/s) and the gust (m/s). The
        messages are this object's own: valid until the next call."""
        t = cv.stamp(st.time_s)   # one stamp shared by all state messages of the tick
        m = self._tip_state
        m.header.stamp = t
        m.position = _doubles((st.tip_deflection_m, st.tip_twist_rad))
        m.velocity = _doubles((st.tip_deflection_rate_mps, st.tip_twist_rate_rad_s))
        m = self._modal_state
        m.header.stamp = t
        m.position, m.velocity = _doubles((st.eta,)), _doubles((st.eta_d,))
        half = -0.5 * float(st.tip_twist_rad)
        m = self._tip_pose
        m.header.stamp = t
        m.pose.position.z = float(st.tip_deflection_m)
        m.pose.orientation.y, m.pose.orientation.w = math.sin(half), math.cos(half)
        m = self._root_loads
        m.header.stamp = t
        m.wrench.force.z = float(st.root_shear_n)
        m.wrench.torque.x, m.wrench.torque.y = float(reading.root_bending_moment_nm), -float(st.root_torsion_nm)
        self._fill_imu(t, reading, noise, half)
        cmd = np.ravel(np.asarray(flap_command_rad, dtype=float))
        if cmd.size != self.n_flaps:
            raise ValueError(f"flap_command_rad must have {self.n_flaps} entries, got {cmd.size}")
        m = self._applied_inputs
        m.header.stamp = t
        m.position = _doubles((airspeed_mps, cmd, st.flap_rad, kick_mps, gust_mps))
        m.velocity = _doubles((airspeed_rate_mps2, self._flap_zeros, st.flap_rate_rad_s, 0.0, 0.0))
        # first what a controller answers the tick from (root loads, tip IMU, applied inputs): it
        # computes while the other three go out (in lockstep the next tick waits for its answer)
        return [(topics.ROOT_LOADS.name, self._root_loads), (topics.TIP_IMU.name, self._tip_imu),
                (topics.APPLIED_INPUTS.name, self._applied_inputs), (topics.TIP_STATE.name, self._tip_state),
                (topics.MODAL_STATE.name, self._modal_state), (topics.TIP_POSE.name, self._tip_pose)]

    def _fill_imu(self, t, reading, noise, half: float) -> None:
        m = self._tip_imu
        m.header.stamp = t
        m.orientation.y, m.orientation.w = math.sin(half), math.cos(half)
        a = np.ravel(np.asarray(reading.linear_acceleration_mps2, dtype=float))
        w = np.ravel(np.asarray(reading.angular_velocity_rad_s, dtype=float))
        if a.size != 3 or w.size != 3:
            raise ValueError(f"the IMU reading must have 3 + 3 entries, got {a.size} + {w.size}")
        m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = a.tolist()
        m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = w.tolist()
        variances = (float(noise.acceleration_mps2) ** 2, float(noise.angular_rate_rad_s) ** 2)
        if variances != self._imu_variances:      # the noise changes with the model only: set when it does
            acc, rate = variances
            m.linear_acceleration_covariance = [acc if i % 4 == 0 else 0.0 for i in range(9)]
            m.angular_velocity_covariance = [rate if i % 4 == 0 else 0.0 for i in range(9)]
            self._imu_variances = variances

    def publish(self, pub: dict, st, reading, noise, **inputs) -> None:
        """Fill (see `fill`, same keyword inputs) and publish on `pub` (topic name -> publisher)."""
        for name, msg in self.fill(st, reading, noise, **inputs):
            pub[name].publish(msg)
