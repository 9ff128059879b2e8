"""The state messages of one tick: tip state, modal state, tip pose, root loads, tip IMU and the
applied inputs, all with one stamp, published on the node's publishers (topic name -> publisher)."""
from __future__ import annotations

from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import topics

__all__ = ["publish_state"]


def publish_state(pub: dict, st, reading, noise, *, span_m: float, n_bending: int, airspeed_mps: float,
                  airspeed_rate_mps2: float, flap_command_rad, kick_mps: float, gust_mps: float) -> None:
    """Publish the SimState `st` of a tick with the sensor `reading` (its `noise`: SensorNoise), the
    wing span (m), the number of bending modes, and the inputs applied at the tick: airspeed (m/s) and
    its rate (m/s^2), flap commands (rad), the tip-velocity kick (m/s) and the gust (m/s)."""
    t = cv.stamp(st.time_s)   # one stamp shared by all state messages of the tick
    pub[topics.TIP_STATE.name].publish(cv.tip_state_msg(
        t, st.tip_deflection_m, st.tip_twist_rad, st.tip_deflection_rate_mps, st.tip_twist_rate_rad_s))
    pub[topics.MODAL_STATE.name].publish(cv.modal_state_msg(t, st.eta, st.eta_d, n_bending))
    pub[topics.TIP_POSE.name].publish(cv.tip_pose_msg(t, span_m, st.tip_deflection_m, st.tip_twist_rad))
    pub[topics.ROOT_LOADS.name].publish(cv.root_loads_msg(t, st.root_shear_n, reading.root_bending_moment_nm,
                                                          st.root_torsion_nm))
    pub[topics.TIP_IMU.name].publish(cv.tip_imu_msg(
        t, reading.linear_acceleration_mps2, reading.angular_velocity_rad_s, st.tip_twist_rad,
        noise.acceleration_mps2 ** 2, noise.angular_rate_rad_s ** 2))
    pub[topics.APPLIED_INPUTS.name].publish(cv.applied_inputs_msg(
        t, airspeed_mps, airspeed_rate_mps2, flap_command_rad, st.flap_rad, st.flap_rate_rad_s, kick_mps, gust_mps))
