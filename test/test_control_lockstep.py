"""Closed loop across two processes over DDS: wing_sim_node in lockstep with wing_sim_controller
equals the offline closed loop (`control.closed_loop.run_closed_loop`, what `simulate --controller`
runs) to 1e-9 over 10 s at 36 m/s, where the open loop grows into the 7.9 deg LCO; the controller
process makes no automatic garbage collection in its loop (its /diagnostics status) and, with
realtime_priority 5, keeps time under SCHED_FIFO 5 with its DDS threads at 4."""
from __future__ import annotations

import os
import signal
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from std_srvs.srv import SetBool, Trigger
from test_node import NODE_UNDER_TEST, Probe
from test_node_process import node_cmd  # noqa: F401  (fixture)

from wing_sim.control.closed_loop import run_closed_loop
from wing_sim.control.controller import load_controller
from wing_sim.dynamics.simulator import Simulator
from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import qos, topics

REPO = Path(__file__).resolve().parent.parent
CONTROLLER = REPO / "config" / "controllers" / "flutter_lqg_36.npz"
DURATION_S = 10.0
PRIORITY = 5


def _fifo_allowed() -> bool:
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except OSError:
        return False
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return True


def _thread_scheduling(pid: int) -> dict[int, tuple[str, int, int]]:
    """Thread id -> (name, policy, real-time priority) of a process (/proc/PID/task/TID/stat fields
    2, 41 and 40)."""
    out = {}
    for tid in os.listdir(f"/proc/{pid}/task"):
        stat = Path(f"/proc/{pid}/task/{tid}/stat").read_text()
        name, fields = stat[stat.index("(") + 1:stat.rindex(")")], stat[stat.rindex(")") + 2:].split()
        out[int(tid)] = (name, int(fields[41 - 3]), int(fields[40 - 3]))
    return out


def test_lockstep_over_dds_equals_offline_closed_loop(context, spawn_python, node_cmd):  # noqa: F811
    node = spawn_python(node_cmd + ["-p", "real_time_factor:=0.0", "-p", "lockstep:=true", "-p", "start_paused:=true",
                                    "-p", "initial_airspeed:=36.0", "-p", "airspeed_slew_rate:=0.0",
                                    "-p", "lockstep_timeout_s:=5.0"])
    ctrl = spawn_python(["-m", "wing_sim.ros.controller", "--ros-args", "-p", f"controller_file:={CONTROLLER}",
                         "-p", f"wing_node:={NODE_UNDER_TEST}", "-r", f"__node:=ctrl_{NODE_UNDER_TEST}",
                         "-p", f"realtime_priority:={PRIORITY}"])
    probe = Probe(context)
    fq = lambda e: topics.fully_qualified(e, NODE_UNDER_TEST)
    controller_status = []
    probe.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, lambda m: controller_status.extend(
        r for r in cv.diagnostics_from_msg(m) if r.name == f"ctrl_{NODE_UNDER_TEST}: controller"),
        qos.profile(topics.DIAGNOSTICS))
    try:
        assert probe.kick.wait_for_service(120.0) and probe.pause.wait_for_service(120.0), node.read_output()
        assert probe.wait_for(lambda: probe.node.count_subscribers(fq(topics.TIP_IMU)) >= 1
                              and probe.node.count_publishers(fq(topics.CONTROL_SURFACES_STAMPED)) >= 1, 120.0), \
            ctrl.read_output()
        for client, request in ((probe.kick, Trigger.Request()), (probe.pause, SetBool.Request(data=False))):
            future = client.call_async(request)
            assert probe.wait_for(future.done, 60.0) and future.result().success
        ticks = int(round(DURATION_S * 1000))
        assert probe.wait_for(lambda: probe.count("tip") >= ticks, 500.0), (probe.count("tip"), node.read_output())
        assert probe.wait_for(lambda: probe.count("diag") > 0, 10.0)
        assert probe.wait_for(lambda: len(controller_status) >= 2, 30.0), ctrl.read_output()
        scheduling = _thread_scheduling(ctrl.pid)
        diag = cv.diagnostics_from_msg(probe.received["diag"][-1])[0]
    finally:
        probe.close()
        for proc in (ctrl, node):
            proc.send_signal(signal.SIGINT)
            proc.wait(5)
    tips = sorted((cv.tip_state_from_msg(m) for m in probe.received["tip"]), key=lambda s: s.time_s)[:ticks]
    got = np.array([(s.time_s, s.tip_twist_rad, s.tip_deflection_m) for s in tips])
    offline = run_closed_loop(Simulator.from_params(), load_controller(str(CONTROLLER)), DURATION_S, 36.0,
                              kicks=((0.0, 0.5),))
    assert diag.number("lockstep_timeouts") == 0, (node.read_output(), ctrl.read_output())
    assert diag.number("match_wait_gave_up") == 0     # the node waited for the controller to match, not for luck
    assert np.allclose(got[:, 0], offline.time_s[:ticks], rtol=0, atol=1e-9)
    assert np.max(np.abs(got[:, 1] - offline.tip_twist_rad[:ticks])) < 1e-9
    assert np.max(np.abs(got[:, 2] - offline.tip_deflection_m[:ticks])) < 1e-9
    assert np.degrees(np.abs(offline.tip_twist_rad[-1000:])).max() < 0.079    # and it is a decay: < 1 % of the LCO
    # the controller's loop (wing_sim.realtime.collector): no automatic collection (generations 0 and
    # 1 would run hundreds of times a second), only its own between ticks, counted as generation 2
    assert all(r.number("gc_collections_gen0") == 0 and r.number("gc_collections_gen1") == 0
               for r in controller_status), controller_status[-1].values
    assert sum(r.number("gc_collections_gen2") for r in controller_status) >= 1
    if not _fifo_allowed():      # no CAP_SYS_NICE here: the controller said so and kept normal scheduling
        assert f"realtime_priority {PRIORITY} not applied" in "".join(ctrl.read_output())
        return
    assert scheduling[ctrl.pid][1:] == (os.SCHED_FIFO, PRIORITY)                 # the loop's thread
    dds = {v for v in scheduling.values() if v[0].startswith("dds.")}
    assert dds and {v[1:] for v in dds} == {(os.SCHED_FIFO, PRIORITY - 1)}, scheduling
