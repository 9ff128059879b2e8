"""wing_sim_node under faults (issue 12), each over real DDS, most with the node as its own process:
commands while the node is behind (none lost without a counter), pacing diagnostics, service bursts,
a duplicate node name, hostile wing files set at runtime, non-finite states never published, rerun
sinks that cannot open."""
from __future__ import annotations

import socket
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from std_srvs.srv import SetBool, Trigger
from test_node import NODE_UNDER_TEST, Probe, make_node, wait_matched

from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import qos, topics


def node_command(tmp_path) -> list:
    """Command line of the node under this run's own name with the shipped parameter file (as
    test_node_process's fixture: rcl matches parameter files by node name)."""
    repo = Path(__file__).resolve().parent.parent
    params = yaml.safe_load((repo / "config" / "wing_sim.yaml").read_text())
    path = tmp_path / "wing_sim.yaml"
    path.write_text(yaml.safe_dump({NODE_UNDER_TEST: params["wing_sim"]}))
    return ["-m", "wing_sim.ros.node", "--ros-args", "--params-file", str(path), "-r", f"__node:={NODE_UNDER_TEST}"]


@pytest.fixture
def node_cmd(tmp_path):
    return node_command(tmp_path)


def last_status(probe: Probe):
    return cv.diagnostics_from_msg(probe.received["diag"][-1])[0]


def counted(values: dict, what: str) -> int:
    """accepted + rejected + dropped commands of one topic, from a diagnostics values dict."""
    if what == "airspeed":
        rejected = sum(int(values[f"rejected_airspeed_{k}"]) for k in ("nan", "inf", "negative", "out_of_range"))
        return int(values["accepted_airspeed_commands"]) + rejected + int(values["dropped_airspeed_commands"])
    rejected = sum(int(values[f"rejected_flaps_{k}"]) for k in ("wrong_length", "not_finite"))
    return int(values["accepted_flap_commands"]) + rejected + int(values["dropped_flap_commands"])


def test_commands_while_far_behind_are_all_counted_and_pacing_is_error(context, spawn_python, node_cmd):
    """rate_hz 10000 at real time on this machine: the node is permanently behind (catch-up bursts of
    max_catchup_ticks). 200 airspeed and 200 flap commands at 100 Hz each, a quarter of them invalid:
    every one is accepted, rejected or counted as dropped; /diagnostics is ERROR 'behind real time'
    with no NaN anywhere."""
    node = spawn_python(node_cmd + ["-p", "rate_hz:=10000", "-p", "real_time_factor:=1.0",
                                    "-p", "diagnostics_rate_hz:=2.0"])
    probe = Probe(context)
    try:
        assert probe.wait_for(lambda: probe.count("diag") > 0 or node.poll() is not None, 120.0), node.read_output()
        assert probe.wait_for(lambda: probe.airspeed.get_subscription_count() > 0, 10.0)
        sent = {"airspeed": 0, "flaps": 0}
        for i in range(200):
            probe.airspeed.publish(cv.airspeed_msg(float("nan") if i % 4 == 0 else 20.0 + 0.01 * i))
            probe.flaps.publish(cv.control_surfaces_msg([0.1, 0.2] if i % 4 == 1 else [0.01 * (i % 10)]))
            sent["airspeed"] += 1
            sent["flaps"] += 1
            time.sleep(0.01)

        def all_counted():
            if not probe.received["diag"]:
                return False
            values = last_status(probe).values
            return all(counted(values, k) == sent[k] for k in sent)

        assert probe.wait_for(all_counted, 15.0), {k: counted(last_status(probe).values, k) for k in sent}
        status = last_status(probe)
        assert status.level == cv.ERROR and "behind real time" in status.message, status.message
        assert float(status.values["real_time_factor"]) < 0.5
        assert status.values["model_valid"] == "true"          # behind is reported, not a halt
        assert int(status.values["rejected_airspeed_nan"]) == 50 and int(status.values["rejected_flaps_wrong_length"]) == 50
        for record in (cv.diagnostics_from_msg(m)[0] for m in probe.received["diag"]):
            assert not any(v.lower() in ("nan", "inf", "-inf") for v in record.values.values()), record.values
        print(f"behind: rtf {status.values['real_time_factor']}, dropped airspeed "
              f"{status.values['dropped_airspeed_commands']}, flaps {status.values['dropped_flap_commands']}")
    finally:
        probe.close()


def test_pacing_ok_when_on_time_warn_levels_documented(context):
    """At 1 kHz as fast as possible there is no pacing verdict (real_time_factor 0); at real time the
    verdict needs a window of 0.5 s and then reads OK when on time."""
    node = make_node(context, real_time_factor=1.0, max_catchup_ticks=50, diagnostics_rate_hz=1.0)
    probe = Probe(context)
    try:
        wait_matched(node, probe)
        end = time.monotonic() + 20.0
        node.run(until=lambda n: probe.count("diag") >= 3 or time.monotonic() >= end)
        assert probe.count("diag") >= 3
        status = last_status(probe)
        achieved = float(status.values["real_time_factor"])
        if achieved >= 0.9:                                   # a loaded machine may be behind
            assert status.level == cv.OK and status.message == "running", status.message
        else:
            assert "behind real time" in status.message
    finally:
        probe.close()
        node.destroy_node()


def test_service_bursts_are_all_answered(context, spawn_python, node_cmd):
    """20 bursts of 30 calls (reset, pause true/false, kick), 600 in all, from clients with the
    contract's service QoS (KEEP_LAST 1000: rclpy's default of 10 overwrites queued requests in the
    client's own writer): every call is answered."""
    node = spawn_python(node_cmd + ["-p", "real_time_factor:=1.0"])
    probe = Probe(context)
    try:
        assert probe.wait_for(lambda: probe.count("tip") > 10 or node.poll() is not None, 120.0), node.read_output()
        fq = lambda e: topics.fully_qualified(e, NODE_UNDER_TEST)
        profile = qos.profile("service")
        probe.reset = probe.node.create_client(Trigger, fq(topics.RESET), qos_profile=profile)
        probe.pause = probe.node.create_client(SetBool, fq(topics.PAUSE), qos_profile=profile)
        probe.kick = probe.node.create_client(Trigger, fq(topics.KICK), qos_profile=profile)
        for client in (probe.reset, probe.pause, probe.kick):
            assert client.wait_for_service(10.0)
        futures = []
        for burst in range(20):
            for i in range(30):
                kind = i % 4
                if kind == 0:
                    futures.append(probe.reset.call_async(Trigger.Request()))
                elif kind in (1, 2):
                    futures.append(probe.pause.call_async(SetBool.Request(data=kind == 1)))
                else:
                    futures.append(probe.kick.call_async(Trigger.Request()))
            time.sleep(0.05)
        assert probe.wait_for(lambda: all(f.done() for f in futures), 60.0), sum(f.done() for f in futures)
        assert len(futures) == 600 and all(f.result() is not None for f in futures)
        assert node.poll() is None
    finally:
        probe.close()


def test_duplicate_node_name_is_refused_and_the_first_keeps_running(context, spawn_python, node_cmd):
    first = spawn_python(node_cmd)
    probe = Probe(context)
    try:
        assert probe.wait_for(lambda: probe.count("diag") > 0 or first.poll() is not None, 60.0), first.read_output()
        second = spawn_python(node_cmd)
        t0 = time.monotonic()
        code = second.wait(60)
        _, err = second.read_output()
        lines = [ln for ln in err.splitlines() if ln.startswith("wing_sim_node:")]
        assert code == 2 and len(lines) == 1 and f"another node named /{NODE_UNDER_TEST}" in lines[0], err
        assert "Traceback" not in err
        before = probe.count("tip")
        assert probe.wait_for(lambda: probe.count("tip") > before + 200, 10.0)   # the first goes on
        assert first.poll() is None
        print(f"duplicate refused {time.monotonic() - t0:.1f} s after its start: {lines[0]}")
    finally:
        probe.close()


def _set_wing(probe: Probe, value: str, timeout_s: float = 10.0):
    client = probe.node.create_client(SetParameters, f"/{NODE_UNDER_TEST}/set_parameters")
    assert client.wait_for_service(10.0)
    t0 = time.monotonic()
    future = client.call_async(SetParameters.Request(parameters=[Parameter("wing", value=value).to_parameter_msg()]))
    assert probe.wait_for(future.done, timeout_s)
    return future.result().results[0], time.monotonic() - t0


def test_hostile_wing_set_at_runtime_is_refused_at_once(context, spawn_python, node_cmd, tmp_path):
    base = (Path(__file__).resolve().parent.parent / "config" / "wings" / "hale.yaml").read_text()
    bomb = "".join(f"l{i}: &l{i} [{','.join([f'*l{i - 1}'] * 9) if i else ','.join(['lol'] * 9)}]\n"
                   for i in range(9)) + base.replace("semi_span_m: 16.0", "semi_span_m: *l8")
    files = {"bomb.yaml": bomb, "big.yaml": base + "description: [" + ",".join(["1"] * 25_000_000) + "]\n",
             "intkey.yaml": base + "5: 3\n",
             "cg.yaml": base.replace("cg_aft_of_ea_semichords: 0.0 ", "cg_aft_of_ea_semichords: 1.0e+6 ")}
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    node = spawn_python(node_cmd + ["-p", "real_time_factor:=1.0"])
    probe = Probe(context)
    try:
        assert probe.wait_for(lambda: probe.count("tip") > 10 or node.poll() is not None, 120.0), node.read_output()
        for name, part in (("bomb.yaml", "YAML anchors"), ("big.yaml", "larger than 65536 bytes"),
                           ("intkey.yaml", "5 (line 18): keys must be names"),
                           ("cg.yaml", "cg_aft_of_ea_semichords: 1e+06 puts the centre of gravity")):
            before = probe.count("tip")
            result, seconds = _set_wing(probe, str(tmp_path / name))
            assert not result.successful and part in result.reason and "\n" not in result.reason, result.reason
            assert "endswith" not in result.reason and seconds < 5.0
            assert probe.wait_for(lambda: probe.count("tip") > before + 100, 5.0)   # still ticking
        client = probe.node.create_client(SetParameters, f"/{NODE_UNDER_TEST}/set_parameters")
        future = client.call_async(SetParameters.Request(parameters=[Parameter("no_such", value=1).to_parameter_msg()]))
        assert probe.wait_for(future.done, 10.0)
        reason = future.result().results[0].reason
        assert "unknown parameter(s) no_such" in reason and "[]" not in reason, reason
    finally:
        probe.close()


def test_non_finite_state_is_never_published(context):
    """A state made non-finite through the Simulator's API: the node holds in ERROR, publishes no
    state message of that tick, and its diagnostics carry no NaN."""
    node = make_node(context, real_time_factor=0.0, max_catchup_ticks=1)
    probe = Probe(context)
    try:
        wait_matched(node, probe)
        node.run(until=lambda n: n.ticks >= 50)
        eta = node.simulator.state().eta.copy()
        eta[0] = float("nan")
        node.simulator.set_state(eta=eta)
        node.run(until=lambda n: n.error is not None or n.ticks >= 60)
        assert node.error is not None and node.withheld_ticks == 1
        node.run(until=lambda n: probe.count("diag") > 0 and last_status(probe).level == cv.ERROR)
        time.sleep(0.3)
        for key in ("tip", "modal", "inputs"):
            for msg in probe.received[key]:
                assert np.all(np.isfinite(msg.position)) and np.all(np.isfinite(msg.velocity)), key
        status = last_status(probe)
        assert status.values["withheld_ticks"] == "1"
        assert not any(v == "nan" for v in status.values.values()), status.values
        assert probe.count("tip") == 50
    finally:
        probe.close()
        node.destroy_node()


def test_rerun_serve_with_taken_ports_and_save_into_a_missing_directory(spawn_python, node_cmd, tmp_path):
    holder = socket.socket()
    holder.bind(("127.0.0.1", 0))
    holder.listen()
    port = holder.getsockname()[1]
    try:
        for sink, part in ((f"serve:{port}:{port + 1 if port < 65535 else port - 1}", f"web viewer port {port}"),
                           (f"save:{tmp_path}/missing/dir/x.rrd", "does not exist (it is not created")):
            node = spawn_python(node_cmd + ["-p", f"rerun:={sink}"])
            code = node.wait(60)
            _, err = node.read_output()
            lines = [ln for ln in err.splitlines() if ln.startswith("wing_sim_node:")]
            assert code == 2 and len(lines) == 1 and part in lines[0] and "Traceback" not in err, err
        assert not (tmp_path / "missing").exists()
    finally:
        holder.close()
