"""Gusts and turbulence in wing_sim_node, as its own process over real DDS: a seeded turbulent run equals
the offline run to 1e-9, ~/gust adds a held vertical velocity, ~/trigger_gust fires a 1-cos gust,
bad gust values are refused and the state kept."""
from __future__ import annotations

import math
import signal

import numpy as np
import pytest
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger
from test_node import NODE_UNDER_TEST, Probe, make_node
from test_node_process import node_cmd  # noqa: F401  (fixture)

from wing_sim.disturbances.turbulence import TurbulenceSpec
from wing_sim.dynamics.simulator import Simulator, simulate
from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import qos, topics

U = 25.0
SEEDED = ["-p", "real_time_factor:=0.0", "-p", "airspeed_slew_rate:=0.0", "-p", f"initial_airspeed:={U}",
          "-p", "turbulence_model:=dryden", "-p", "turbulence_sigma_mps:=1.0", "-p", "turbulence_length_scale_m:=533.4",
          "-p", "turbulence_seed:=7"]


def received(probe: Probe, key: str, convert):
    return sorted((convert(m) for m in list(probe.received[key])), key=lambda s: s.time_s)


def test_seeded_turbulence_over_dds_equals_the_offline_run(context, spawn_python, node_cmd):  # noqa: F811
    node = spawn_python(node_cmd + SEEDED + ["-p", "start_paused:=true"])
    probe = Probe(context)
    try:       # resumed only once the probe's subscriptions have matched: it sees the run from its first tick
        assert probe.pause.wait_for_service(60.0), node.read_output()
        assert probe.wait_for(lambda: probe.matched("tip", "inputs"), 30.0)
        future = probe.pause.call_async(SetBool.Request(data=False))
        assert probe.wait_for(future.done, 30.0) and future.result().success
        assert probe.wait_for(lambda: probe.received["tip"] and cv.seconds(probe.received["tip"][-1]) > 3.0, 120.0), \
            node.read_output()
        tips = received(probe, "tip", cv.tip_state_from_msg)
        inputs = received(probe, "inputs", cv.applied_inputs_from_msg)
    finally:
        probe.close()
        node.send_signal(signal.SIGINT)
        node.wait(5)
    offline = simulate(Simulator.from_params().model, 3.0, U, kick_tip_velocity_mps=0.0, sample_dt_s=0.001,
                       turbulence=TurbulenceSpec("dryden", 1.0, 533.4, 7))
    ticks = np.rint(offline.time_s / 0.001).astype(int)
    index = {int(k): i for i, k in enumerate(ticks)}
    matched = 0
    worst = 0.0
    for s in tips:
        i = index.get(int(round(s.time_s / 0.001)))
        if i is None:
            continue
        worst = max(worst, abs(s.tip_deflection_m - offline.tip_deflection_m[i]),
                    abs(s.tip_twist_rad - offline.tip_twist_rad[i]))
        matched += 1
    assert matched > 500, (matched, len(tips), node.read_output())
    gust_worst = max(abs(a.gust_mps - offline.gust_mps[index[int(round(a.time_s / 0.001))]])
                     for a in inputs if int(round(a.time_s / 0.001)) in index)
    print(f"node vs offline: {matched} ticks matched, worst tip difference {worst:.3g} (m, rad)")
    assert matched > 500 and worst < 1e-9, (matched, worst)
    assert gust_worst < 1e-12 and np.std(offline.gust_mps) > 0.05
    assert np.abs(offline.tip_deflection_m).max() > 1e-3  # the turbulence does move the wing


def test_gust_topic_and_trigger_and_refusal(context, spawn_python, node_cmd):  # noqa: F811
    node = spawn_python(node_cmd + ["-p", "real_time_factor:=2.0", "-p", "airspeed_slew_rate:=0.0",
                                    "-p", f"initial_airspeed:={U}", "-p", "gust_amplitude_mps:=1.5",
                                    "-p", "gust_gradient_m:=10.0"])
    probe = Probe(context)
    fq = lambda e: topics.fully_qualified(e, NODE_UNDER_TEST)
    gust_pub = probe.node.create_publisher(Float64, fq(topics.GUST), qos.profile(topics.GUST))
    trigger = probe.node.create_client(Trigger, fq(topics.TRIGGER_GUST))
    last_gust = lambda: cv.applied_inputs_from_msg(probe.received["inputs"][-1]).gust_mps
    try:
        assert probe.wait_for(lambda: probe.count("inputs") > 0 or node.poll() is not None, 60.0)
        assert node.poll() is None, node.read_output()
        assert probe.wait_for(lambda: gust_pub.get_subscription_count() > 0, 10.0)
        gust_pub.publish(cv.gust_msg(2.0))
        assert probe.wait_for(lambda: last_gust() == 2.0, 10.0)
        for bad in (math.nan, math.inf, 80.0):       # refused: the held value stays
            gust_pub.publish(cv.gust_msg(bad))
        gust_pub.publish(cv.gust_msg(0.5))
        assert probe.wait_for(lambda: last_gust() == 0.5, 10.0)
        assert trigger.wait_for_service(10.0)
        future = trigger.call_async(Trigger.Request())
        assert probe.wait_for(future.done, 10.0) and future.result().success, future.result()
        t_fired = float(future.result().message.rsplit("t = ", 1)[1].split(" ")[0])
        assert probe.wait_for(lambda: probe.received["inputs"]
                              and cv.seconds(probe.received["inputs"][-1]) > t_fired + 1.5, 20.0)
        inputs = received(probe, "inputs", cv.applied_inputs_from_msg)
        # /diagnostics comes at 1 Hz wall: wait for a status from after the trigger (and so after the
        # refusals) instead of taking whatever came during the ~2 s run
        assert probe.wait_for(lambda: probe.received["diag"] and cv.seconds(probe.received["diag"][-1]) > t_fired, 20.0)
        diag = [cv.diagnostics_from_msg(m) for m in list(probe.received["diag"])]
    finally:
        probe.close()
        node.send_signal(signal.SIGINT)
        node.wait(5)
    after = [a for a in inputs if t_fired <= a.time_s <= t_fired + 1.5]
    w = np.array([a.gust_mps for a in after])
    t = np.array([a.time_s for a in after])
    assert w.max() == pytest.approx(0.5 + 1.5, abs=1e-3)            # held 0.5 m/s + the 1-cos peak
    assert t[np.argmax(w)] == pytest.approx(t_fired + 10.0 / U, abs=0.01)
    assert w[t > t_fired + 2 * 10.0 / U + 0.01].max() == pytest.approx(0.5, abs=1e-12)
    values = [r.values for records in diag for r in records if "rejected_gust_not_finite" in r.values]
    assert values and int(values[-1]["rejected_gust_not_finite"]) == 2 and int(values[-1]["rejected_gust_out_of_range"]) == 1


def test_node_rerun_recording_carries_the_gust_of_the_offline_run(context, tmp_path):
    """The node's saved rerun recording (in process, free running, seeded Dryden turbulence): at every
    tick /gust/velocity_mps and /gust/turbulence_mps equal the offline run's w_g (no 1-cos gust: all of
    it is turbulence), and /gust/kussner_mps its Kuessner states, read back with rerun's reader."""
    from test_rerun_stream import _scalars

    from wing_sim.viz import rerun_stream as rs

    path = tmp_path / "node.rrd"
    node = make_node(context, rerun=f"save:{path}", bending_modes=2, torsion_modes=2, initial_airspeed=U,
                     airspeed_slew_rate=0.0, turbulence_model="dryden", turbulence_sigma_mps=1.0,
                     turbulence_length_scale_m=533.4, turbulence_seed=7)
    try:
        model = node.simulator.model
        node.run(until=lambda n: n.ticks >= 400)
    finally:
        node.destroy_node()
    offline = simulate(model, 0.4, U, kick_tip_velocity_mps=0.0, sample_dt_s=0.001,
                       turbulence=TurbulenceSpec("dryden", 1.0, 533.4, 7))

    def series(entity):      # by tick, read with rerun's reader
        t, values = _scalars(path, entity)
        assert np.allclose(t, np.arange(1, 401) * 1e-3, rtol=0, atol=1e-9)
        return values

    w, turb, z = series(rs.GUST_VELOCITY), series(rs.GUST_TURBULENCE), series(rs.GUST_KUSSNER)
    assert np.array_equal(w[:, 0], offline.gust_mps[1:]) and np.array_equal(turb, w)
    assert np.allclose(z, offline.x_a[1:, model.gust_states], rtol=0, atol=1e-12)
    assert z.shape == (400, 2) and np.abs(z).max() > 0.1

