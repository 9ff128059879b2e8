"""The state messages of one tick: tip state, modal state, tip pose, root loads, tip IMU and the
applied inputs, all with one stamp, published on the node's publishers (topic name -> publisher).

The messages go out as CDR bytes (rclpy's Publisher.publish takes serialised bytes): the byte
templates of wing_sim_msgs_py.conversions.StateBytes, made once per model from rclpy's own
serialisation of the conversions builders (so they carry the builders' layout: joint names,
frames, zero fields), with only the stamp and the numbers written at every tick.
Why: building six rclpy messages anew (every nested Header, Time, Vector3 ... through keyword
constructors) was most of a 1 kHz tick's CPU time, and under SCHED_FIFO that CPU share is what
the kernel's real-time limits act on (docs/ros_interface.md, "Stepping and pacing"); refilling
made-once messages in place removed the building, the bytes also remove rclpy's conversion and
serialisation of each message in `publish` (bench/state_publish.py measures the three ways).
test_state_messages.py checks the bytes against the builders', test_cdr.py on edge values.
"""
from __future__ import annotations

import numpy as np

from wing_sim_msgs_py import cdr, topics
from wing_sim_msgs_py import conversions as cv

__all__ = ["StateMessages"]


class StateMessages:
    """The per-tick messages of a model with n_bending bending modes, n_modes modes in all,
    n_flaps flaps and span span_m (m); make a new one when the model changes."""

    def __init__(self, *, n_bending: int, n_modes: int, n_flaps: int, span_m: float):
        self.n_flaps = int(n_flaps)
        self.raw = cv.StateBytes(n_bending, n_modes, n_flaps, span_m)

    def serialized(self, st, reading, noise, *, airspeed_mps: float, airspeed_rate_mps2: float, flap_command_rad,
                   kick_mps: float, gust_mps: float) -> list[tuple[str, bytes]]:
        """(topic name, CDR bytes) of every state topic for the SimState `st` of a tick with the sensor
        `reading` (its `noise`: SensorNoise) and the inputs applied at the tick: airspeed (m/s) and its
        rate (m/s^2), flap commands (rad), the tip-velocity kick (m/s) and the gust (m/s)."""
        cmd = np.ravel(np.asarray(flap_command_rad, dtype=float))
        if cmd.size != self.n_flaps:
            raise ValueError(f"flap_command_rad must have {self.n_flaps} entries, got {cmd.size}")
        raw, t = self.raw, cdr.stamp_ns(st.time_s)   # one stamp shared by all state messages of the tick
        # first what a controller answers the tick from (root loads, tip IMU, applied inputs): it
        # computes while the other three go out (in lockstep the next tick waits for its answer)
        return [
            (topics.ROOT_LOADS.name, raw.root_loads(t, st.root_shear_n, reading.root_bending_moment_nm,
                                                    st.root_torsion_nm)),
            (topics.TIP_IMU.name, raw.tip_imu(t, reading.linear_acceleration_mps2, reading.angular_velocity_rad_s,
                                              st.tip_twist_rad, noise.acceleration_mps2 ** 2,
                                              noise.angular_rate_rad_s ** 2)),
            (topics.APPLIED_INPUTS.name, raw.applied_inputs(t, airspeed_mps, airspeed_rate_mps2, cmd, st.flap_rad,
                                                            st.flap_rate_rad_s, kick_mps, gust_mps)),
            (topics.TIP_STATE.name, raw.tip_state(t, st.tip_deflection_m, st.tip_twist_rad, st.tip_deflection_rate_mps,
                                                  st.tip_twist_rate_rad_s)),
            (topics.MODAL_STATE.name, raw.modal_state(t, st.eta, st.eta_d)),
            (topics.TIP_POSE.name, raw.tip_pose(t, st.tip_deflection_m, st.tip_twist_rad))]

    def clock(self, time_s: float) -> bytes:
        """/clock of a simulated time (s) as CDR bytes."""
        return self.raw.clock(cdr.stamp_ns(time_s))

    def publish(self, pub: dict, st, reading, noise, **inputs) -> None:
        """Serialise (see `serialized`, same keyword inputs) and publish on `pub` (topic name -> publisher)."""
        for name, data in self.serialized(st, reading, noise, **inputs):
            pub[name].publish(data)
