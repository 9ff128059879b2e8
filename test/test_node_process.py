"""wing_sim_node as its own process, driven over real DDS from this (second) process: flutter LCO
amplitude against the offline simulation, decay below flutter, SIGINT/SIGTERM exit time, refusal of
bad start-up parameters."""
from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from std_srvs.srv import Trigger
from test_node import NODE_UNDER_TEST, Probe

from wing_sim.dynamics.runs import simulate
from wing_sim.dynamics.simulator import Simulator
from wing_sim_msgs_py import conversions as cv

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def node_cmd(tmp_path):
    """Command line of the node under this run's own name with the shipped parameter file (its
    `wing_sim:` section renamed to that name, as rcl matches parameter files by node name)."""
    params = yaml.safe_load((REPO / "config" / "wing_sim.yaml").read_text())
    path = tmp_path / "wing_sim.yaml"
    path.write_text(yaml.safe_dump({NODE_UNDER_TEST: params["wing_sim"]}))
    return ["-m", "wing_sim.ros.node", "--ros-args", "--params-file", str(path), "-r", f"__node:={NODE_UNDER_TEST}"]
LCO_AIRSPEED_MPS = 36.0          # above the hale linear flutter speed (~33 m/s)
DECAY_AIRSPEED_MPS = 25.0


def tip_series(probe: Probe, t_from: float = 0.0):
    """(time_s, twist_rad, deflection_m) arrays of the received tip states from t_from on, sorted."""
    tips = sorted((cv.tip_state_from_msg(m) for m in list(probe.received["tip"])), key=lambda s: s.time_s)
    arr = np.array([(s.time_s, s.tip_twist_rad, s.tip_deflection_m) for s in tips if s.time_s >= t_from])
    return arr.reshape(-1, 3).T


def latest_time(probe: Probe) -> float:
    msgs = probe.received["tip"]
    return cv.seconds(msgs[-1]) if msgs else -1.0


def half_ptp(x) -> float:
    return 0.5 * float(np.ptp(x))


def test_lco_over_dds_matches_offline_and_decays_below_flutter(context, spawn_python, node_cmd):
    node = spawn_python(node_cmd + ["-p", "real_time_factor:=0.0", "-p", "airspeed_slew_rate:=0.0",
                                "-p", f"initial_airspeed:={DECAY_AIRSPEED_MPS}"])
    probe = Probe(context)
    try:
        assert probe.wait_for(lambda: probe.count("tip") > 0 or node.poll() is not None, 120.0)
        assert node.poll() is None, node.read_output()
        assert probe.kick.wait_for_service(10.0)
        # below flutter: a kick decays
        t_kick = latest_time(probe)
        future = probe.kick.call_async(Trigger.Request())
        assert probe.wait_for(future.done, 10.0) and future.result().success
        assert probe.wait_for(lambda: latest_time(probe) > t_kick + 6.0, 120.0)
        t, twist, _ = tip_series(probe, t_kick)
        early, late = twist[t < t_kick + 1.0], twist[(t > t_kick + 5.0) & (t < t_kick + 6.0)]
        assert half_ptp(early) > 1e-3
        assert half_ptp(late) < 0.05 * half_ptp(early)

        # above flutter: airspeed command + kick -> limit cycle
        while probe.airspeed.get_subscription_count() == 0:
            time.sleep(0.01)
        probe.airspeed.publish(cv.airspeed_msg(LCO_AIRSPEED_MPS))
        assert probe.wait_for(lambda: any(cv.applied_inputs_from_msg(m).airspeed_mps == LCO_AIRSPEED_MPS
                                          for m in list(probe.received["inputs"])[-50:]), 10.0)
        future = probe.kick.call_async(Trigger.Request())
        assert probe.wait_for(future.done, 10.0) and future.result().success
        t_lco = latest_time(probe)
        assert probe.wait_for(lambda: latest_time(probe) > t_lco + 8.0, 40.0)
        t, twist, deflection = tip_series(probe, t_lco + 6.0)
        window = t < t_lco + 8.0
        assert np.mean(np.diff(t[window])) < 0.005            # enough samples arrived to see the peaks
        got_twist, got_deflection = half_ptp(twist[window]), half_ptp(deflection[window])
    finally:
        probe.close()
        node.send_signal(signal.SIGINT)
        node.wait(5)

    offline = simulate(Simulator.from_params().model, 8.0, LCO_AIRSPEED_MPS, kick_tip_velocity_mps=0.5, sample_dt_s=0.001)
    w = offline.time_s >= 6.0
    want_twist, want_deflection = half_ptp(offline.tip_twist_rad[w]), half_ptp(offline.tip_deflection_m[w])
    assert want_twist > 0.05                                    # a real LCO (~8 deg), not a decay
    assert got_twist == pytest.approx(want_twist, rel=0.02)
    assert got_deflection == pytest.approx(want_deflection, rel=0.02)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_signal_ends_the_node_within_one_second(context, spawn_python, node_cmd, signum):
    node = spawn_python(node_cmd)                    # the shipped defaults: real time, 1 kHz
    probe = Probe(context)
    try:
        assert probe.wait_for(lambda: probe.count("tip") > 50 or node.poll() is not None, 120.0)
        assert node.poll() is None, node.read_output()
        start = time.monotonic()
        node.send_signal(signum)
        code = node.wait(5)
        elapsed = time.monotonic() - start
    finally:
        probe.close()
    assert code == 0, node.read_output()
    assert elapsed < 1.0, elapsed


@pytest.mark.parametrize("args,words", [
    (["-p", "bending_modes:=0"], "bending_modes"),
    (["-p", "wing:=no_such_wing_anywhere"], "no_such_wing_anywhere"),
    (["-p", "airspeed_limits:=[30.0, 10.0]"], "airspeed_limits"),
])
def test_bad_start_up_parameters_exit_non_zero_naming_the_parameter(spawn_python, node_cmd, args, words):
    node = spawn_python(node_cmd + args)
    try:
        code = node.wait(30)
    except subprocess.TimeoutExpired:
        pytest.fail("node did not refuse its parameters")
    out, err = node.read_output()
    assert code != 0 and words in err, (code, err)
