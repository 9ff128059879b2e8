"""wing_sim node in a ROS graph (in this process, over real DDS): determinism against the library's
offline simulation, bad-input refusal, parameter refusal, divergence -> ERROR held until reset.

A probe node (its own executor thread) publishes the commands, calls the services and records the
published topics; the wing_sim node runs its own loop (`WingSimNode.run`) on the test thread.
"""
from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import SetBool, Trigger

from wing_sim.dynamics.runs import simulate
from wing_sim.dynamics.simulator import Simulator
from wing_sim.ros.node import WingSimNode
from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import qos, topics

DT = 1e-3
# A node name of this test run only: with concurrent runs on one machine two runs may draw the same
# ROS_DOMAIN_ID; distinct names keep their topics (and diagnostics statuses) apart.
NODE_UNDER_TEST = f"wing_sim_t{os.getpid()}"


class Probe:
    """Commands, service clients and recorders for one wing_sim node, spun in a background thread."""

    def __init__(self, context, target: str = NODE_UNDER_TEST):
        self.node = Node("probe", context=context)
        fq = lambda e: topics.fully_qualified(e, target)
        self.airspeed = self.node.create_publisher(Float64, fq(topics.AIRSPEED), qos.profile(topics.AIRSPEED))
        self.flaps = self.node.create_publisher(Float64MultiArray, fq(topics.CONTROL_SURFACES),
                                                qos.profile(topics.CONTROL_SURFACES))
        self.kick = self.node.create_client(Trigger, fq(topics.KICK))
        self.reset = self.node.create_client(Trigger, fq(topics.RESET))
        self.pause = self.node.create_client(SetBool, fq(topics.PAUSE))
        self.target = target
        self.received = {"tip": [], "inputs": [], "modal": [], "diag": [], "clock": []}
        self._lock = threading.Lock()
        self.subscriptions = {}
        for key, endpoint, cls in (("tip", topics.TIP_STATE, JointState), ("inputs", topics.APPLIED_INPUTS, JointState),
                                   ("modal", topics.MODAL_STATE, JointState), ("diag", topics.DIAGNOSTICS, DiagnosticArray),
                                   ("clock", topics.CLOCK, Clock)):
            self.subscriptions[key] = self.node.create_subscription(cls, fq(endpoint), lambda m, k=key: self._store(k, m),
                                                                    qos.profile("recording"))
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._running = True
        self._thread.start()

    def _spin(self):
        while self._running and self.executor.context.ok():
            self.executor.spin_once(timeout_sec=0.01)

    def _store(self, key, msg):
        if key == "diag" and not any(s.name == f"{self.target}: {topics.DIAGNOSTIC_NAME}" for s in msg.status):
            return   # another node's status
        with self._lock:
            self.received[key].append(msg)

    def count(self, key) -> int:
        with self._lock:
            return len(self.received[key])

    def wait_for(self, predicate, timeout_s=10.0) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if predicate():
                return True
            time.sleep(0.01)
        return False

    def matched(self, *keys: str) -> bool:
        """Whether the subscriptions `keys` (e.g. "tip", "inputs") have matched the node's publishers."""
        return all(self.subscriptions[k].get_publisher_count() > 0 for k in keys)

    def close(self):
        self._running = False
        self._thread.join(2.0)
        self.executor.shutdown(0.5)
        self.node.destroy_node()


@pytest.fixture(scope="module")
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def make_node(context, **params) -> WingSimNode:
    base = dict(real_time_factor=0.0, max_catchup_ticks=1, diagnostics_rate_hz=50.0)
    base.update(params)
    return WingSimNode(NODE_UNDER_TEST, context=context, parameter_overrides=[Parameter(k, value=v) for k, v in base.items()])


def wait_matched(node: WingSimNode, probe: Probe, timeout_s=5.0):
    """Until the node's subscriptions see the probe's publishers and the probe's clients see the services."""
    ok = probe.wait_for(lambda: probe.airspeed.get_subscription_count() > 0 and probe.flaps.get_subscription_count() > 0
                        and node.count_subscribers(topics.fully_qualified(topics.TIP_STATE, NODE_UNDER_TEST)) > 0, timeout_s)
    assert ok and probe.kick.wait_for_service(timeout_s) and probe.reset.wait_for_service(timeout_s)


# ------------------------------------------------------------------ scripted run (determinism + bad inputs)
BAD_AIRSPEEDS = {"nan": float("nan"), "inf": float("inf"), "negative": -5.0, "out_of_range": 75.0}
BAD_FLAPS = {"wrong_length": [0.1, 0.2], "not_finite": [float("nan")]}
N_TICKS = 2500


@pytest.fixture(scope="module")
def scripted(context):
    """One run at real_time_factor 0: a command script keyed on the tick count, delivered over DDS."""
    node = make_node(context, initial_airspeed=20.0, airspeed_slew_rate=50.0, airspeed_limits=[0.0, 60.0])
    probe = Probe(context)
    wait_matched(node, probe)
    script = {100: ("airspeed", 34.0), 300: ("flaps", [0.1]), 400: ("kick", None), 900: ("flaps", [0.6]),
              1200: ("airspeed", 30.0)}
    for i, value in enumerate(BAD_AIRSPEEDS.values()):
        script[600 + 20 * i] = ("airspeed", value)
    for i, value in enumerate(BAD_FLAPS.values()):
        script[700 + 20 * i] = ("flaps", value)
    futures = []
    sim_before = node.simulator

    def hook(n):
        action = script.pop(n.ticks, None)
        if action is not None:
            kind, value = action
            if kind == "airspeed":
                probe.airspeed.publish(cv.airspeed_msg(value))
            elif kind == "flaps":
                probe.flaps.publish(cv.control_surfaces_msg(value))
            else:
                futures.append(probe.kick.call_async(Trigger.Request()))
        return n.ticks >= N_TICKS

    start = time.monotonic()
    node.run(until=hook)
    wall = time.monotonic() - start
    node.publish_diagnostics()
    assert probe.wait_for(lambda: probe.count("tip") >= N_TICKS and probe.count("inputs") >= N_TICKS, 10.0), \
        (probe.count("tip"), probe.count("inputs"))
    last_ticks = lambda: cv.diagnostics_from_msg(probe.received["diag"][-1])[0].values.get("ticks")
    probe.wait_for(lambda: probe.count("diag") > 0 and last_ticks() == str(N_TICKS), 5.0)
    yield dict(node=node, probe=probe, futures=futures, wall_s=wall, sim_before=sim_before)
    probe.close()
    node.destroy_node()


def test_published_tip_states_equal_the_offline_simulation(scripted):
    """Determinism: the tip states published at real_time_factor 0 equal `simulate` of the inputs
    the node reports it applied (~/applied_inputs), to 1e-9."""
    probe = scripted["probe"]
    tips = sorted((cv.tip_state_from_msg(m) for m in probe.received["tip"]), key=lambda s: s.time_s)
    inputs = sorted((cv.applied_inputs_from_msg(m) for m in probe.received["inputs"]), key=lambda s: s.time_s)
    ticks = np.array([round(s.time_s / DT) for s in tips])
    np.testing.assert_array_equal(ticks, np.arange(1, N_TICKS + 1))          # none lost, none repeated
    np.testing.assert_array_equal([round(a.time_s / DT) for a in inputs], ticks)
    airspeed = np.array([a.airspeed_mps for a in inputs])
    flaps = np.array([a.flap_command_rad for a in inputs])
    kicks = tuple(((k - 1) * DT, a.kick_mps) for k, a in zip(ticks, inputs) if a.kick_mps)
    assert len(kicks) == 1 and kicks[0][1] == 0.5
    assert airspeed[0] == 20.0 and airspeed[-1] == 30.0 and np.max(airspeed) == 34.0
    # slew limit 50 m/s^2: 20 -> 34 m/s in 0.28 s, never faster
    assert np.max(np.abs(np.diff(airspeed))) == pytest.approx(50.0 * DT, rel=1e-9)
    ramp = np.flatnonzero((airspeed > 20.0) & (airspeed < 34.0) & (ticks < 1200))
    assert ramp.size == 279
    assert np.max(flaps) == pytest.approx(0.35)                              # the 0.6 rad command saturated

    offline = simulate(Simulator.from_params().model, N_TICKS * DT, lambda t: airspeed[int(t / DT)],
                       lambda t: flaps[int(t / DT)], kick_tip_velocity_mps=0.0, kicks=kicks, sample_dt_s=DT)
    assert offline.valid and offline.time_s.size == N_TICKS + 1
    got = np.array([[s.tip_deflection_m, s.tip_twist_rad, s.tip_deflection_rate_mps, s.tip_twist_rate_rad_s] for s in tips])
    want = np.column_stack([offline.tip_deflection_m, offline.tip_twist_rad, offline.tip_deflection_rate_mps,
                            offline.tip_twist_rate_rad_s])[1:]
    assert np.max(np.abs(want[:, 1])) > 1e-3                                 # the run is not trivially at rest
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    modal = sorted(probe.received["modal"], key=cv.seconds)
    np.testing.assert_allclose(cv.modal_state_from_msg(modal[-1]).eta, offline.eta[-1], rtol=0, atol=1e-9)


def test_each_bad_input_is_refused_counted_and_leaves_the_commands_unchanged(scripted):
    node, probe = scripted["node"], scripted["probe"]
    assert node.counters.airspeed == {k: 1 for k in BAD_AIRSPEEDS}
    assert node.counters.flaps == {k: 1 for k in BAD_FLAPS}
    assert node.counters.flaps_saturated == 1
    assert node.error is None and node.ticks == N_TICKS and node.simulator is scripted["sim_before"]
    inputs = {round(cv.seconds(m) / DT): cv.applied_inputs_from_msg(m) for m in probe.received["inputs"]}
    # between the last good commands (ticks 100/300) and the next ones (900), nothing changed
    for k in range(590, 900):
        assert inputs[k].airspeed_mps == 34.0 and inputs[k].flap_command_rad.tolist() == [0.1], k
    (diag,) = cv.diagnostics_from_msg(probe.received["diag"][-1])
    assert diag.level == cv.WARN and diag.number("rejected_inputs") == 6
    for k in BAD_AIRSPEEDS:
        assert diag.number(f"rejected_airspeed_{k}") == 1
    for k in BAD_FLAPS:
        assert diag.number(f"rejected_flaps_{k}") == 1
    assert diag.values["model_valid"] == "true"
    flutter = diag.number("linear_flutter_speed_mps")
    assert 31.0 < flutter < 34.0                                             # hale, ~33 m/s (issue 2)
    assert diag.number("flutter_margin") == pytest.approx((flutter - 30.0) / flutter)
    assert all(f.done() and f.result().success for f in scripted["futures"])


# ------------------------------------------------------------------ parameters
@pytest.fixture(scope="module")
def param_node(context):
    node = make_node(context)
    yield node
    node.destroy_node()


@pytest.mark.parametrize("name,value,words", [
    ("bending_modes", 0, "bending_modes"),
    ("airspeed_limits", [50.0, 10.0], "airspeed_limits"),
    ("wing", "no_such_wing_file", "no_such_wing_file"),
    ("rerun", "spawn", "start-up"),
    ("aero_model", "vortex_lattice", "aero_model"),
    ("structural_damping", 0.5 - 0.7, "structural_damping"),
    ("rate_hz", 1000.5, "INTEGER"),      # rclpy's own type check
])
def test_invalid_parameter_is_refused_with_a_reason_and_the_model_kept(param_node, name, value, words):
    sim = param_node.simulator
    before = param_node.get_parameter(name).value
    (result,) = param_node.set_parameters([Parameter(name, value=value)])
    assert not result.successful and words in result.reason, result.reason
    assert param_node.simulator is sim
    assert param_node.get_parameter(name).value == before


def test_parameter_refusal_over_the_parameter_service(context, param_node):
    from rclpy.parameter_client import AsyncParameterClient

    client_node = Node("param_client", context=context)
    client = AsyncParameterClient(client_node, param_node.get_name())
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(client_node)
    executor.add_node(param_node)
    try:
        assert client.wait_for_services(5.0)
        future = client.set_parameters([Parameter("airspeed_limits", value=[0.0, -1.0]),
                                        Parameter("real_time_factor", value=2.0)])
        executor.spin_until_future_complete(future, 5.0)
        results = future.result().results
        assert [r.successful for r in results] == [False, True]
        assert "airspeed_limits" in results[0].reason
        assert param_node.get_parameter("real_time_factor").value == 2.0
    finally:
        param_node.set_parameters([Parameter("real_time_factor", value=0.0)])
        executor.remove_node(param_node)
        executor.shutdown(0.5)
        client_node.destroy_node()


def test_model_parameter_change_rebuilds_and_resets(context, param_node):
    param_node.run(until=lambda n: n.ticks >= 20)
    sim = param_node.simulator
    result = param_node.set_parameters_atomically([Parameter("bending_modes", value=3), Parameter("torsion_modes", value=2)])
    assert result.successful, result.reason
    assert param_node.simulator is not sim and param_node.ticks == 0
    assert param_node.simulator.mode_names == Simulator.from_params(bending_modes=3, torsion_modes=2).mode_names
    param_node.run(until=lambda n: n.ticks >= 5)
    assert param_node.simulator.state().eta.size == 5


def test_rebuild_with_a_saved_recording_keeps_it_and_continues_in_the_next_file(context, tmp_path):
    """A model rebuild restarts time at 0 with other modes: the recording so far is closed (its footer
    written in the background, the loop not held up) and the run continues in name.1.rrd."""
    import subprocess

    import rerun.chunk as rc

    from wing_sim.viz import rerun_stream as rs

    path = tmp_path / "run.rrd"
    node = make_node(context, rerun=f"save:{path}", bending_modes=2, torsion_modes=2)
    try:
        node.run(until=lambda n: n.ticks >= 300)
        before = node.ticks
        result = node.set_parameters_atomically([Parameter("bending_modes", value=3)])
        assert result.successful, result.reason
        node.run(until=lambda n: n.ticks >= 200)
        after = node.ticks
    finally:
        node.destroy_node()
    second = tmp_path / "run.1.rrd"
    assert path.is_file() and second.is_file()
    for f in (path, second):
        check = subprocess.run([rs.rerun_executable(), "rrd", "verify", str(f)], capture_output=True, text=True,
                               timeout=60, env={**os.environ, "CI": "1"})
        assert check.returncode == 0, check.stderr[-500:]
    rows = lambda f: sum(c.num_rows for c in rc.RrdReader(str(f)).stream().to_chunks()
                         if c.entity_path == rs.TIP_TWIST)
    assert rows(path) == before and rows(second) == after


# ------------------------------------------------------------------ divergence
def test_divergence_holds_error_until_reset(context):
    """Linear model (no nonlinear terms) above flutter: the tip twist passes the validity limit; the
    node stops stepping, reports ERROR, refuses kicks, and ~/reset brings it back."""
    node = make_node(context, nonlinear_stiffness=False, nonlinear_inertia=False, initial_airspeed=45.0,
                     max_catchup_ticks=50)
    probe = Probe(context)
    try:
        wait_matched(node, probe)
        kick = probe.kick.call_async(Trigger.Request())
        node.run(until=lambda n: n.error is not None or n.ticks > 5000)
        assert probe.wait_for(kick.done, 5.0) and kick.result().success   # the probe thread may lag under load
        assert node.error is not None and "tip twist" in node.error
        stopped_at = node.ticks
        assert 500 < stopped_at < 1500                              # ~0.8 s of simulated time
        refused = probe.kick.call_async(Trigger.Request())
        node.run(until=lambda n: refused.done() and probe.count("diag") > 0
                 and cv.diagnostics_from_msg(probe.received["diag"][-1])[0].level == cv.ERROR)
        assert node.ticks == stopped_at                             # held: no stepping in ERROR
        assert not refused.result().success and "reset" in refused.result().message
        (diag,) = cv.diagnostics_from_msg(probe.received["diag"][-1])
        assert diag.values["model_valid"] == "false" and "tip twist" in diag.values["error"]
        reset = probe.reset.call_async(Trigger.Request())
        node.run(until=lambda n: reset.done() and n.ticks >= 10)
        assert reset.result().success and node.error is None and node.simulator.state().valid
        assert abs(node.simulator.state().tip_twist_rad) < 1e-6       # from rest again (growing from zero)
    finally:
        probe.close()
        node.destroy_node()


# ------------------------------------------------------------------ clock and pause
def test_clock_is_the_simulated_time_and_can_be_switched_off(context):
    node = make_node(context, publish_clock=True)
    probe = Probe(context)
    try:
        wait_matched(node, probe)
        assert probe.wait_for(lambda: node.count_subscribers("/clock") > 0 and probe.node.count_publishers("/clock") > 0)
        node.run(until=lambda n: n.ticks >= 200)
        assert probe.wait_for(lambda: probe.count("clock") >= 200 and probe.count("tip") >= 200)
        clock = sorted(cv.clock_from_msg(m) for m in probe.received["clock"])
        stamps = sorted(cv.seconds(m) for m in probe.received["tip"])
        np.testing.assert_allclose(clock, stamps, rtol=0, atol=1e-12)
        np.testing.assert_allclose(clock, DT * np.arange(1, 201), rtol=0, atol=1e-12)
        assert node.set_parameters([Parameter("publish_clock", value=False)])[0].successful
        node.run(until=lambda n: n.ticks >= 300)
        time.sleep(0.2)
        assert probe.count("clock") == 200 and probe.count("tip") >= 250
    finally:
        probe.close()
        node.destroy_node()


def test_pause_freezes_time_and_resume_does_not_burst(context):
    """At real_time_factor 1 and 1 kHz: paused for 0.3 s, the node runs no tick; after resuming it
    runs about one tick per ms from then on, not the 300 ticks of the pause."""
    node = make_node(context, real_time_factor=1.0, max_catchup_ticks=50)
    probe = Probe(context)
    try:
        wait_matched(node, probe)
        assert probe.pause.wait_for_service(5.0)
        future = probe.pause.call_async(SetBool.Request(data=True))
        node.run(until=lambda n: future.done())
        assert future.result().success and future.result().message == "paused"
        paused_at = node.ticks
        end = time.monotonic() + 0.3
        node.run(until=lambda n: time.monotonic() >= end)
        assert node.ticks == paused_at
        future = probe.pause.call_async(SetBool.Request(data=False))
        node.run(until=lambda n: future.done())
        resumed, start = node.ticks, time.monotonic()
        end = start + 0.2
        node.run(until=lambda n: time.monotonic() >= end)
        ran = node.ticks - resumed
        # ~200 ticks in 0.2 s (fewer on a loaded machine), plus those due between the resume (the
        # schedule's anchor) and `start` (216 once in a whole-suite run); never 200 + the 300 of the pause
        assert 20 <= ran <= 300, ran
    finally:
        probe.close()
        node.destroy_node()
