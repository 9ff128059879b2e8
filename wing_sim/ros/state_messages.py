"""The state messages of one tick: tip state, modal state, tip pose, root loads, tip IMU and the
applied inputs, all with one stamp, published on the node's publishers (topic name -> publisher) as
CDR bytes (wing_sim_msgs_py.conversions.StateBytes: byte templates of rclpy's own serialisation;
rclpy's Publisher.publish takes serialised bytes and skips building and converting a message)."""
from __future__ import annotations

from wing_sim_msgs_py import cdr, topics

__all__ = ["publish_state"]


def publish_state(pub: dict, raw, st, reading, noise, *, airspeed_mps: float, airspeed_rate_mps2: float,
                  flap_command_rad, kick_mps: float, gust_mps: float) -> None:
    """Publish the SimState `st` of a tick with the sensor `reading` (its `noise`: SensorNoise) as the
    CDR bytes of `raw` (a conversions.StateBytes for the model's modes, flaps and span), and the inputs
    applied at the tick: airspeed (m/s) and its rate (m/s^2), flap commands (rad), the tip-velocity
    kick (m/s) and the gust (m/s)."""
    t = cdr.stamp_ns(st.time_s)   # one stamp shared by all state messages of the tick
    pub[topics.TIP_STATE.name].publish(raw.tip_state(
        t, st.tip_deflection_m, st.tip_twist_rad, st.tip_deflection_rate_mps, st.tip_twist_rate_rad_s))
    pub[topics.MODAL_STATE.name].publish(raw.modal_state(t, st.eta, st.eta_d))
    pub[topics.TIP_POSE.name].publish(raw.tip_pose(t, st.tip_deflection_m, st.tip_twist_rad))
    pub[topics.ROOT_LOADS.name].publish(raw.root_loads(t, st.root_shear_n, reading.root_bending_moment_nm,
                                                       st.root_torsion_nm))
    pub[topics.TIP_IMU.name].publish(raw.tip_imu(
        t, reading.linear_acceleration_mps2, reading.angular_velocity_rad_s, st.tip_twist_rad,
        noise.acceleration_mps2 ** 2, noise.angular_rate_rad_s ** 2))
    pub[topics.APPLIED_INPUTS.name].publish(raw.applied_inputs(
        t, airspeed_mps, airspeed_rate_mps2, flap_command_rad, st.flap_rad, st.flap_rate_rad_s, kick_mps, gust_mps))
