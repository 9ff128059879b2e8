"""wing_sim.ros.state_messages: the per-tick messages, CDR bytes from templates, are the bytes rclpy
serialises for what the conversions builders make anew, tick after tick (a real Simulator and
SensorModel, rclpy's own serialiser, its stale alignment padding zeroed; no ROS graph needed)."""
import numpy as np
from rclpy.serialization import serialize_message

from wing_sim.control.sensors import SensorModel, SensorNoise
from wing_sim.dynamics.simulator import Simulator
from wing_sim.ros.state_messages import StateMessages
from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import topics


def built(st, reading, noise, n_bending, span_m, airspeed, rate, flaps, kick, gust):
    """The messages of one tick as the conversions builders make them (what the node sent before)."""
    t = cv.stamp(st.time_s)
    return {
        topics.TIP_STATE.name: cv.tip_state_msg(t, st.tip_deflection_m, st.tip_twist_rad, st.tip_deflection_rate_mps,
                                                st.tip_twist_rate_rad_s),
        topics.MODAL_STATE.name: cv.modal_state_msg(t, st.eta, st.eta_d, n_bending),
        topics.TIP_POSE.name: cv.tip_pose_msg(t, span_m, st.tip_deflection_m, st.tip_twist_rad),
        topics.ROOT_LOADS.name: cv.root_loads_msg(t, st.root_shear_n, reading.root_bending_moment_nm, st.root_torsion_nm),
        topics.TIP_IMU.name: cv.tip_imu_msg(t, reading.linear_acceleration_mps2, reading.angular_velocity_rad_s,
                                            st.tip_twist_rad, noise.acceleration_mps2 ** 2, noise.angular_rate_rad_s ** 2),
        topics.APPLIED_INPUTS.name: cv.applied_inputs_msg(t, airspeed, rate, flaps, st.flap_rad, st.flap_rate_rad_s,
                                                          kick, gust),
    }


def test_refilled_messages_serialise_like_the_builders_tick_after_tick():
    sim = Simulator.from_params()
    s_m, _, _ = sim.shape(2)
    span_m, n_bending = float(s_m[-1]), sim.model.structure.basis.n_bending
    sensors = SensorModel(sim.model, SensorNoise(acceleration_mps2=0.3, angular_rate_rad_s=0.02, seed=4))
    messages = StateMessages(n_bending=n_bending, n_modes=sim.state().eta.size, n_flaps=sim.n_flaps, span_m=span_m)
    rng = np.random.default_rng(7)
    sim.kick(0.5)
    for tick in range(5):
        flaps = rng.uniform(-0.05, 0.05, sim.n_flaps)
        airspeed, rate, kick, gust = 30.0 + tick, 0.25 * tick, 0.5 * (tick == 2), 0.1 * tick
        sim.step(airspeed, flaps, gust)
        st, reading = sim.state(), sensors.measure(sim)
        noise = sensors.noise if tick < 3 else SensorNoise()          # a live noise change: covariances follow
        got = messages.serialized(st, reading, noise, airspeed_mps=airspeed, airspeed_rate_mps2=rate,
                                  flap_command_rad=flaps, kick_mps=kick, gust_mps=gust)
        want = built(st, reading, noise, n_bending, span_m, airspeed, rate, flaps, kick, gust)
        assert sorted(name for name, _ in got) == sorted(want)      # the order is the node's publishing order
        templates = {e.name: t for e, t in messages.raw.templates.items()}
        for name, data in got:
            theirs = bytearray(serialize_message(want[name]))
            for start, end in templates[name].padding:     # rclpy leaves stale memory in the padding
                theirs[start:end] = bytes(end - start)
            assert data == bytes(theirs), (tick, name)
        assert messages.clock(st.time_s)[4:12] == serialize_message(cv.clock_msg(st.time_s))[4:12]
