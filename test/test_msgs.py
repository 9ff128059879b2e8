"""wing_sim_msgs_py: names, QoS keys and message conversions (round trips through rclpy's CDR
serializer and through rosbags' independent CDR reader)."""
import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore

from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import qos, topics

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def cdr_round_trip(msg, type_name):
    """Serialize with rclpy; read back with rclpy and with rosbags; return both."""
    data = serialize_message(msg)
    back = deserialize_message(data, cv.message_class(type_name))
    other = TYPESTORE.deserialize_cdr(data, type_name)
    return back, other


def test_stamp_round_trip_to_the_nanosecond():
    s = cv.stamp(1.25)
    assert (s.sec, s.nanosec) == (1, 250_000_000)
    s = cv.stamp(12345.000000001)
    assert (s.sec, s.nanosec) == (12345, 1)
    assert cv.seconds(cv.stamp(7.123456789)) == pytest.approx(7.123456789, abs=1e-9)
    for bad in (float("nan"), float("inf"), -1.0):
        with pytest.raises(ValueError, match="time_s"):
            cv.stamp(bad)


def test_fully_qualified_names():
    assert topics.fully_qualified("~/tip_state") == "/wing_sim/tip_state"
    assert topics.fully_qualified(topics.TIP_STATE, "wing2", "/lab/") == "/lab/wing2/tip_state"
    assert topics.fully_qualified("/diagnostics", "wing2", "/lab") == "/diagnostics"
    names = topics.resolved_names("w", "/a")
    assert names["~/reset"] == "/a/w/reset" and names["/clock"] == "/clock"
    assert len(names) == len(topics.RECORDED_TOPICS) + len(topics.SERVICES)


def test_every_endpoint_has_a_qos_profile_and_a_message_class():
    for e in topics.SUBSCRIPTIONS + topics.PUBLICATIONS:
        assert qos.profile(e) is qos.PROFILES[e.qos]
        assert cv.message_class(e.type).__name__ == e.type.split("/")[-1]
    for e in topics.SERVICES:
        assert cv.message_class(e.type).__name__ == e.type.split("/")[-1]
    assert qos.profile(topics.AIRSPEED).depth == 1000 and qos.profile("service").depth == 1000
    with pytest.raises(ValueError, match="unknown profile"):
        qos.profile("nope")


def test_joint_names():
    assert topics.modal_joint_names(2, 3) == ["bending_1", "bending_2", "torsion_1", "torsion_2", "torsion_3"]
    assert topics.input_joint_names(2) == ["airspeed", "flap_1_command", "flap_2_command", "flap_1", "flap_2", "kick",
                                          "gust_velocity"]


def test_tip_state_round_trip():
    msg = cv.tip_state_msg(3.5, 0.25, -0.05, 1.5, -2.0)
    back, other = cdr_round_trip(msg, topics.TIP_STATE.type)
    for m in (msg, back):
        assert cv.tip_state_from_msg(m) == cv.TipState(3.5, 0.25, -0.05, 1.5, -2.0)
    assert list(other.name) == ["tip_deflection", "tip_twist"]
    np.testing.assert_array_equal(other.position, [0.25, -0.05])
    np.testing.assert_array_equal(other.effort, [0.0, 0.0])   # filled: rosbags can read it
    assert other.header.frame_id == topics.FRAME_ROOT


def test_modal_state_round_trip():
    eta, eta_d = np.array([0.1, -0.2, 0.01, 0.002]), np.array([1.0, 2.0, 3.0, 4.0])
    msg = cv.modal_state_msg(0.001, eta, eta_d, n_bending=3)
    back, other = cdr_round_trip(msg, topics.MODAL_STATE.type)
    m = cv.modal_state_from_msg(back)
    assert (m.time_s, m.n_bending) == (0.001, 3)
    np.testing.assert_array_equal(m.eta, eta)
    np.testing.assert_array_equal(m.eta_d, eta_d)
    assert list(other.name) == ["bending_1", "bending_2", "bending_3", "torsion_1"]
    np.testing.assert_array_equal(other.velocity, eta_d)
    with pytest.raises(ValueError, match="n_bending"):
        cv.modal_state_msg(0.0, eta, eta_d, n_bending=5)


def test_tip_pose_round_trip_and_nose_up_sign():
    twist = 0.2
    msg = cv.tip_pose_msg(1.0, 16.0, 0.4, twist)
    back, other = cdr_round_trip(msg, topics.TIP_POSE.type)
    p = cv.tip_pose_from_msg(back)
    assert (p.span_m, p.tip_deflection_m) == (16.0, 0.4)
    assert p.tip_twist_rad == pytest.approx(twist, abs=1e-15)
    # Rotate the nose direction +x by the quaternion: a nose-up twist lifts it (+z) by sin(twist).
    q = other.pose.orientation
    x, y, z, w = q.x, q.y, q.z, q.w
    nose = np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])
    np.testing.assert_allclose(nose, [math.cos(twist), 0.0, math.sin(twist)], atol=1e-15)


def test_root_loads_round_trip_and_axes():
    msg = cv.root_loads_msg(2.0, 120.0, 900.0, -15.0)
    back, other = cdr_round_trip(msg, topics.ROOT_LOADS.type)
    assert cv.root_loads_from_msg(back) == cv.RootLoads(2.0, 120.0, 900.0, -15.0)
    # An upward tip load F at y = L gives r x F = (L F, 0, 0): tip-up bending is +x.
    assert (other.wrench.force.z, other.wrench.torque.x, other.wrench.torque.y) == (120.0, 900.0, 15.0)


def test_wing_shape_round_trip():
    s = np.linspace(0.0, 16.0, 21)
    v = 0.01 * s ** 2
    msg = cv.wing_shape_msg(0.5, s, v)
    back, other = cdr_round_trip(msg, topics.WING_SHAPE.type)
    shape = cv.wing_shape_from_msg(back)
    np.testing.assert_array_equal(shape.s_m, s)
    np.testing.assert_array_equal(shape.v_m, v)
    assert other.type == 4 and len(other.points) == 21   # LINE_STRIP
    assert other.header.frame_id == topics.FRAME_ROOT and other.ns == topics.SHAPE_NAMESPACE
    with pytest.raises(ValueError, match="v_m"):
        cv.wing_shape_msg(0.0, s, v[:-1])


def test_applied_inputs_round_trip():
    msg = cv.applied_inputs_msg(4.0, 33.0, 0.5, [0.1, -0.1], [0.05, -0.04], [1.0, -0.9], 0.3, -1.25)
    back, other = cdr_round_trip(msg, topics.APPLIED_INPUTS.type)
    a = cv.applied_inputs_from_msg(back)
    assert (a.time_s, a.airspeed_mps, a.airspeed_rate_mps2, a.kick_mps, a.gust_mps) == (4.0, 33.0, 0.5, 0.3, -1.25)
    np.testing.assert_array_equal(a.flap_command_rad, [0.1, -0.1])
    np.testing.assert_array_equal(a.flap_rad, [0.05, -0.04])
    np.testing.assert_array_equal(a.flap_rate_rad_s, [1.0, -0.9])
    assert list(other.name) == topics.input_joint_names(2)
    # no flaps at all still gives full arrays
    empty = cv.applied_inputs_msg(0.0, 20.0, 0.0, [], [], [])
    a0 = cv.applied_inputs_from_msg(cdr_round_trip(empty, topics.APPLIED_INPUTS.type)[0])
    assert a0.flap_rad.size == 0 and a0.airspeed_mps == 20.0
    with pytest.raises(ValueError, match="flap_rad"):
        cv.applied_inputs_msg(0.0, 20.0, 0.0, [0.1], [], [])
    # a recording made before the gust joint: read with gust 0
    old = cv.applied_inputs_msg(1.0, 20.0, 0.0, [0.1], [0.1], [0.0], 0.2)
    old.name, old.position, old.velocity = list(old.name)[:-1], list(old.position)[:-1], list(old.velocity)[:-1]
    a1 = cv.applied_inputs_from_msg(old)
    assert (a1.kick_mps, a1.gust_mps, a1.flap_rad.tolist()) == (0.2, 0.0, [0.1])
    assert cv.gust_from_msg(cdr_round_trip(cv.gust_msg(-2.5), topics.GUST.type)[0]) == -2.5


def test_commands_round_trip():
    back, other = cdr_round_trip(cv.airspeed_msg(31.5), topics.AIRSPEED.type)
    assert cv.airspeed_from_msg(back) == 31.5 and other.data == 31.5
    back, other = cdr_round_trip(cv.control_surfaces_msg([0.1, float("nan")]), topics.CONTROL_SURFACES.type)
    flaps = cv.control_surfaces_from_msg(back)
    assert flaps[0] == 0.1 and math.isnan(flaps[1])
    assert other.layout.dim[0].label == "flaps" and other.layout.dim[0].size == 2


def test_diagnostics_round_trip():
    values = {"real_time_factor": 0.999, "overruns": 3, "valid": False, "reason": "tip twist 1.2 rad"}
    msg = cv.diagnostics_msg(10.0, cv.ERROR, "diverged", values, node_name="w")
    back, other = cdr_round_trip(msg, topics.DIAGNOSTICS.type)
    (rec,) = cv.diagnostics_from_msg(back)
    assert (rec.name, rec.level, rec.message, rec.hardware_id) == ("w: simulation", 2, "diverged", "wing_sim")
    assert rec.number("real_time_factor") == 0.999 and rec.number("overruns") == 3.0
    assert rec.values["valid"] == "false" and rec.values["reason"] == "tip twist 1.2 rad"
    assert other.status[0].level == 2
    with pytest.raises(ValueError, match="reason"):
        rec.number("reason")
    with pytest.raises(ValueError, match="level"):
        cv.diagnostics_msg(0.0, 7, "", {})


def test_clock_round_trip():
    back, other = cdr_round_trip(cv.clock_msg(12.5), topics.CLOCK.type)
    assert cv.clock_from_msg(back) == 12.5 and (other.clock.sec, other.clock.nanosec) == (12, 500_000_000)
