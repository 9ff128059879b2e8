"""Bags straight from the model (wing_sim.bags.writer, `simulate --bag`) against what the node and
the recorder write for the same inputs; the layouts built as rclpy and as rosbags messages agree."""
from __future__ import annotations

import signal
import time

import numpy as np
import pytest

from wing_sim_msgs_py import layouts, topics

STATE = (topics.TIP_STATE, topics.MODAL_STATE, topics.TIP_POSE, topics.ROOT_LOADS, topics.APPLIED_INPUTS)


def _same(a, b, path="msg"):
    """Field-by-field equality of two rosbags-decoded messages (floats to 1e-12)."""
    if hasattr(a, "__dataclass_fields__"):
        for name in a.__dataclass_fields__:
            _same(getattr(a, name), getattr(b, name), f"{path}.{name}")
    elif isinstance(a, np.ndarray):
        assert a.shape == b.shape, path
        assert np.allclose(a, b, rtol=0, atol=1e-12), path
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for k, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{k}]")
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=0, abs=1e-12), path
    else:
        assert a == b, path


@pytest.mark.parametrize("build", [
    lambda m: layouts.tip_state(m, 1.25, 0.1, -0.02, 0.3, 0.04),
    lambda m: layouts.modal_state(m, 2.5, np.arange(4.0), -np.arange(4.0), 2),
    lambda m: layouts.tip_pose(m, 3.0, 16.0, 0.5, 0.1),
    lambda m: layouts.root_loads(m, 3.0, 10.0, -20.0, 5.0),
    lambda m: layouts.wing_shape(m, 0.05, np.linspace(0, 16, 5), np.linspace(0, 1, 5)),
    lambda m: layouts.applied_inputs(m, 0.001, 30.0, 0.5, [0.01], [0.009], [0.1], 0.5),
    lambda m: layouts.diagnostics(m, 1.0, 1, "running", {"a": 1.5, "b": True, "c": 3}),
    lambda m: layouts.clock(m, 7.5),
    lambda m: layouts.airspeed(m, 31.0),
    lambda m: layouts.control_surfaces(m, [0.1, -0.2]),
    lambda m: layouts.recorder_progress(m, "/r", 4.0),
])
def test_one_layout_two_libraries_same_message(build):
    """Each layout built as an rclpy message (serialized by rclpy) and as a rosbags message
    (serialized by rosbags) decodes to the same message."""
    from rclpy.serialization import serialize_message

    from wing_sim.bags.writer import rosbags_messages
    from wing_sim_msgs_py import conversions as cv

    m = rosbags_messages()
    ours = build(m)
    theirs = build(cv._RCLPY)
    type_name = next(t for name, t in layouts.TYPES.items() if type(theirs).__name__ == name)
    store = m.store
    a = store.deserialize_cdr(bytes(store.serialize_cdr(ours, type_name)), type_name)
    b = store.deserialize_cdr(serialize_message(theirs), type_name)
    _same(a, b)


_DRIVER = """
import sys, time, rclpy
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger
from wing_sim_msgs_py import topics
rclpy.init()
n = rclpy.create_node('bag_writer_test_driver')
latest = [0.0]
n.create_subscription(JointState, topics.fully_qualified(topics.TIP_STATE),
                      lambda m: latest.__setitem__(0, m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec), 10)
pause = n.create_client(SetBool, topics.fully_qualified(topics.PAUSE))
kick = n.create_client(Trigger, topics.fully_qualified(topics.KICK))
end = time.monotonic() + 180   # node and recorder start (numba warm-up) slowly at load 25+
while not (pause.service_is_ready() and kick.service_is_ready()
           and n.count_subscribers(topics.fully_qualified(topics.TIP_STATE)) >= 2
           and n.count_publishers(topics.fully_qualified(topics.RECORDER_PROGRESS)) >= 1):
    rclpy.spin_once(n, timeout_sec=0.05)
    assert time.monotonic() < end, 'node/recorder not up'
time.sleep(0.5)
def call(client, request):      # wait for each answer: the kick must be taken before the resume
    future = client.call_async(request)
    rclpy.spin_until_future_complete(n, future, timeout_sec=60)
    assert future.done() and future.result().success, future.result()
call(kick, Trigger.Request())
call(pause, SetBool.Request(data=False))
end = time.monotonic() + 240
while latest[0] < float(sys.argv[1]) and time.monotonic() < end:   # simulated seconds
    rclpy.spin_once(n, timeout_sec=0.05)
assert latest[0] >= float(sys.argv[1]), f'the node reached only {latest[0]} s in 240 s'
call(pause, SetBool.Request(data=True))
from wing_sim.ros.demo import _TailWatch      # wait until the recorder has written the node's last tick
from rclpy.executors import SingleThreadedExecutor
ex = SingleThreadedExecutor()
ex.add_node(n)
assert _TailWatch(n, topics.fully_qualified).wait(ex, 60.0), 'recorder did not catch up'
print('paused', flush=True)
"""


def test_simulate_bag_equals_node_and_recorder(tmp_path, spawn_python):
    """The node at real_time_factor 0 (30 m/s, kicked before its first tick, recorded by
    wing_sim_recorder) and run_to_bag with the same inputs: same state and shape topics, types and
    counts, every decoded value equal to 1e-12, and the node's bag holds every tick."""
    from wing_sim.bags.losses import bag_stamp_gaps
    from wing_sim.bags.tools import read_messages, summarize
    from wing_sim.bags.writer import RunInputs, run_to_bag
    from wing_sim.realtime.parameters import PARAMETER_DEFAULTS, build_simulator

    node_bag, model_bag = tmp_path / "node", tmp_path / "model"
    recorder = spawn_python(["-m", "wing_sim.ros.recorder", "-o", str(node_bag)])
    node = spawn_python(["-m", "wing_sim.ros.node", "--ros-args", "-p", "initial_airspeed:=30.0",
                         "-p", "real_time_factor:=0.0", "-p", "start_paused:=true"])
    driver = spawn_python(["-c", _DRIVER, "2.0"])
    assert driver.wait(240) == 0, driver.read_output()
    time.sleep(1.0)
    recorder.send_signal(signal.SIGINT)
    assert recorder.wait(30) == 0, recorder.read_output()
    node.send_signal(signal.SIGINT)
    node.wait(20)

    node_summary = {t.name: t for t in summarize(node_bag).topics}
    tip = topics.fully_qualified(topics.TIP_STATE)
    n_ticks = node_summary[tip].count
    assert n_ticks >= 2000
    assert bag_stamp_gaps(node_bag, [tip])[tip].missing == 0
    sim = build_simulator({**PARAMETER_DEFAULTS, "initial_airspeed": 30.0})
    run_to_bag(model_bag, sim, n_ticks * sim.dt_s, RunInputs(lambda t: 30.0, kicks=((0.0, 0.5),)),
               parameters={"wing": "hale"})
    model_summary = {t.name: t for t in summarize(model_bag).topics}
    compared = [topics.fully_qualified(e) for e in STATE + (topics.WING_SHAPE,)]
    for name in compared:
        node_side = node_summary[name]
        assert (model_summary[name].type, model_summary[name].count) == (node_side.type, node_side.count), \
            (name, bag_stamp_gaps(node_bag, [name, tip]))
    for name in compared:
        ours = [msg for _, _, _, msg in read_messages(model_bag, [name])]
        theirs = [msg for _, _, _, msg in read_messages(node_bag, [name])]
        for a, b in zip(ours, theirs):
            _same(a, b, name)
    first = next(msg for _, _, _, msg in read_messages(node_bag, [topics.fully_qualified(topics.APPLIED_INPUTS)]))
    from wing_sim_msgs_py import conversions as cv

    assert cv.applied_inputs_from_msg(first).kick_mps == 0.5     # the kick went into the first tick on both sides
    print(f"simulate --bag vs node + recorder: {n_ticks} ticks, {len(compared)} topics equal to 1e-12; "
          f"node bag topics {sorted(node_summary)}; model bag topics {sorted(model_summary)}")


def test_simulate_and_sweep_write_the_same_bag_for_the_same_run(tmp_path, capsys):
    """`simulate --bag` and `sweep --bag` at one airspeed write bags with the same tip_state values;
    every tick is there (0.3 s at 1 kHz)."""
    from wing_sim.bags.tools import read_messages
    from wing_sim.cli.main import main

    assert main(["simulate", "--speed", "33", "--duration", "0.3", "--bag", str(tmp_path / "sim")]) == 0
    assert main(["sweep", "--speeds", "33", "--duration", "0.3", "--jobs", "1", "--bag", str(tmp_path / "sweep")]) == 0
    capsys.readouterr()
    tip = topics.fully_qualified(topics.TIP_STATE)
    a = [m for _, _, _, m in read_messages(tmp_path / "sim", [tip])]
    b = [m for _, _, _, m in read_messages(tmp_path / "sweep" / "run000_33.00mps", [tip])]
    assert len(a) == len(b) == 300
    for x, y in zip(a, b):
        _same(x, y)
    assert main(["sweep", "--speeds", "33", "--duration", "0.3", "--bag", str(tmp_path / "sweep")]) == 2
    assert "--bag" in capsys.readouterr().err


def test_simulate_bag_with_turbulence_and_a_gust_holds_the_offline_w_g(tmp_path, capsys):
    """`simulate --bag` with seeded Dryden turbulence and a 1-cos gust: the bag's applied_inputs
    gust_velocity is the offline run's w_g at every tick (to 1e-12), and the tip state follows the
    offline run (0.6 s at 1 kHz)."""
    from wing_sim.bags.tools import read_messages
    from wing_sim.cli.main import main
    from wing_sim_msgs_py import conversions as cv

    case = ["simulate", "--speed", "30", "--duration", "0.6", "--turbulence", "dryden:sigma=1,length=100,seed=7",
            "--gust", "1cos:amplitude=2,gradient=10,start=0.1"]
    assert main(case + ["--bag", str(tmp_path / "bag")]) == 0
    assert main(case + ["--sample-dt", "0.001", "--output", str(tmp_path / "offline.npz")]) == 0
    capsys.readouterr()
    offline = np.load(tmp_path / "offline.npz")
    inputs = [cv.applied_inputs_from_msg(m) for _, _, _, m in
              read_messages(tmp_path / "bag", [topics.fully_qualified(topics.APPLIED_INPUTS)])]
    tips = [cv.tip_state_from_msg(m) for _, _, _, m in
            read_messages(tmp_path / "bag", [topics.fully_qualified(topics.TIP_STATE)])]
    assert len(inputs) == len(tips) == 600 == len(offline["time_s"]) - 1
    w_bag = np.array([i.gust_mps for i in inputs])
    assert np.abs(w_bag).max() > 0.5                                   # turbulence and the gust are in it
    assert np.allclose([i.time_s for i in inputs], offline["time_s"][1:], rtol=0, atol=1e-12)
    assert np.allclose(w_bag, offline["gust_velocity_mps"][1:], rtol=0, atol=1e-12)
    assert np.allclose([t.tip_deflection_m for t in tips], offline["tip_deflection_m"][1:], rtol=0, atol=1e-9)


@pytest.mark.parametrize("gust", [False, True])
def test_steady_run_in_compiled_stretches_writes_the_tick_by_tick_bag(tmp_path, gust):
    """RunInputs(steady=True) (compiled stretches between kicks, shape and diagnostics ticks) and the
    tick-by-tick run that test_simulate_bag_equals_node_and_recorder holds against the node: the same
    topics and counts, every decoded value equal to 1e-12, above flutter (33 m/s, kicks at 0 and
    0.7 s, 2.5 s: over two serialization blocks), with and without seeded turbulence and a 1-cos gust."""
    from wing_sim.bags.tools import read_messages, summarize
    from wing_sim.bags.writer import RunInputs, run_to_bag
    from wing_sim.disturbances.discrete import parse_gust
    from wing_sim.disturbances.gust_input import GustInput
    from wing_sim.disturbances.turbulence import parse_turbulence
    from wing_sim.realtime.parameters import PARAMETER_DEFAULTS, build_simulator

    bags = {}
    for steady in (False, True):
        sim = build_simulator({**PARAMETER_DEFAULTS, "initial_airspeed": 33.0})
        g = GustInput(sim.dt_s, parse_turbulence("dryden:sigma=1,length=100,seed=3"),
                      (parse_gust("1cos:amplitude=2,gradient=10,start=0.2"),)) if gust else None
        bags[steady] = tmp_path / f"steady_{steady}"
        run_to_bag(bags[steady], sim, 2.5, RunInputs(lambda t: 33.0, kicks=((0.0, 0.5), (0.7, -0.3)), gust=g,
                                                     steady=steady))
    a, b = ({t.name: (t.type, t.count) for t in summarize(bags[s]).topics} for s in (False, True))
    assert a == b and a[topics.fully_qualified(topics.TIP_STATE)][1] == 2500
    assert (a[topics.fully_qualified(topics.WING_SHAPE)][1], a[topics.fully_qualified(topics.DIAGNOSTICS)][1]) == (50, 2)
    for name in a:
        for x, y in zip(*([msg for _, _, _, msg in read_messages(bags[s], [name])] for s in (False, True))):
            _same(x, y, name)


def _mcap_file(bag):
    return next(bag.glob("*.mcap"))


def _mcap_messages(bag, log_time_order: bool) -> list:
    """(topic, log time, publish time, sequence, data) of every message, read by the mcap package."""
    from mcap.reader import make_reader

    with _mcap_file(bag).open("rb") as fh:
        return [(c.topic, m.log_time, m.publish_time, m.sequence, bytes(m.data))
                for _, c, m in make_reader(fh).iter_messages(log_time_order=log_time_order)]


def test_a_block_written_bag_reads_back_with_rosbags_and_mcap_as_the_rosbags_writers(tmp_path):
    """run_to_bag's bag (state records written in numpy blocks, wing_sim.bags.mcap_blocks) against the
    same messages written one by one by rosbags' own Writer (the recorder's): both readers (rosbags,
    mcap) find every message of both bags in the same order with the same times, sequences and bytes;
    the same schemas, channels (QoS metadata), statistics and metadata.yaml. 2.5 s at 1 kHz over kicks at
    0 and 0.7 s, with turbulence (three chunks); each state topic's stamps are the unbroken 1 ms ticks."""
    import yaml
    from mcap.reader import make_reader
    from mcap.stream_reader import StreamReader
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer

    from wing_sim.bags.writer import RunInputs, offered_qos, run_to_bag
    from wing_sim.disturbances.gust_input import GustInput
    from wing_sim.disturbances.turbulence import parse_turbulence
    from wing_sim.realtime.parameters import PARAMETER_DEFAULTS, build_simulator

    sim = build_simulator({**PARAMETER_DEFAULTS, "initial_airspeed": 30.0})
    ours, theirs = tmp_path / "ours" / "bag", tmp_path / "theirs" / "bag"
    out = run_to_bag(ours, sim, 2.5, RunInputs(lambda t: 30.0, kicks=((0.0, 0.5), (0.7, -0.3)), steady=True,
                                               gust=GustInput(sim.dt_s, parse_turbulence("dryden:sigma=1,seed=3"))),
                     parameters={"wing": "hale"})
    assert out["ticks"] == 2500

    with Reader(ours) as reader, Writer(theirs, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for key, value in yaml.safe_load((ours / "metadata.yaml").read_text())[
                "rosbag2_bagfile_information"]["custom_data"].items():
            writer.set_custom_data(key, value)
        types = {c.topic: c.msgtype for c in reader.connections}
        conns = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest,
                                             offered_qos_profiles=offered_qos()) for c in reader.connections}
        rosbags_ours = []
        for conn, t_ns, data in reader.messages():
            rosbags_ours.append((conn.topic, t_ns, bytes(data)))
            writer.write(conns[conn.id], t_ns, data)
    with Reader(theirs) as reader:
        rosbags_theirs = [(conn.topic, t_ns, bytes(data)) for conn, t_ns, data in reader.messages()]

    in_file_order = _mcap_messages(ours, log_time_order=False)
    assert in_file_order == _mcap_messages(theirs, log_time_order=False) == _mcap_messages(ours, log_time_order=True)
    assert [(t, log, data) for t, log, _, _, data in in_file_order] == rosbags_ours == rosbags_theirs
    assert all(log == pub and seq == 0 for _, log, pub, seq, _ in in_file_order)      # as rosbags writes them
    assert len(in_file_order) == 5 * 2500 + 50 + 2                                    # state, shape 20 Hz, diagnostics 1 Hz

    from wing_sim.bags.writer import rosbags_messages

    store = rosbags_messages().store
    by_topic: dict = {}
    for topic, log, _, _, data in in_file_order:
        by_topic.setdefault(topic, []).append(log)
    for topic, logs in by_topic.items():
        if topic.endswith(("tip_state", "modal_state", "tip_pose", "root_loads", "applied_inputs")):
            assert logs == [k * 1_000_000 for k in range(1, 2501)], topic
    for topic, log, _, _, data in in_file_order[:2000]:              # header stamps are the bag times
        if topic != "/diagnostics":
            stamp = store.deserialize_cdr(data, types[topic]).header.stamp
            assert stamp.sec * 1_000_000_000 + stamp.nanosec == log

    summaries = []
    for bag in (ours, theirs):
        with _mcap_file(bag).open("rb") as fh:
            s = make_reader(fh).get_summary()
        kinds = {}
        for emit_chunks in (False, True):              # every record framed per the spec, read in file order
            with _mcap_file(bag).open("rb") as fh:
                kinds[emit_chunks] = [type(r).__name__ for r in StreamReader(fh, emit_chunks=emit_chunks).records]
        summaries.append((
            {i: (x.name, x.encoding, x.data) for i, x in s.schemas.items()},
            {i: (c.topic, c.message_encoding, c.schema_id, yaml.safe_load(c.metadata["offered_qos_profiles"]))
             for i, c in s.channels.items()},
            (s.statistics.message_count, dict(s.statistics.channel_message_counts), s.statistics.message_start_time,
             s.statistics.message_end_time, s.statistics.schema_count, s.statistics.channel_count),
            yaml.safe_load((bag / "metadata.yaml").read_text()),
            kinds[False].count("Message") == s.statistics.message_count,
            kinds[True].count("Chunk") == kinds[True].count("ChunkIndex") == len(s.chunk_indexes),
            kinds[True].count("MessageIndex") == sum(len(c.message_index_offsets) for c in s.chunk_indexes),
            kinds[True][-1] == "Footer"))
    assert summaries[0][:4] == summaries[1][:4]
    assert summaries[0][4:] == summaries[1][4:] == (True, True, True, True)
    assert len(summaries[0][2]) and summaries[0][2][0] == len(in_file_order)
    with _mcap_file(ours).open("rb") as fh:
        assert len(make_reader(fh).get_summary().chunk_indexes) >= 3
    _check_message_indexes(ours, len(in_file_order))


def _check_message_indexes(bag, n_messages: int) -> None:
    """Every message index entry after a chunk points at a message record of its channel with its log
    time, and the indexes cover every message once."""
    import struct

    from mcap.records import Chunk, MessageIndex
    from mcap.stream_reader import StreamReader

    seen, chunk = 0, None
    with _mcap_file(bag).open("rb") as fh:
        for record in StreamReader(fh, emit_chunks=True).records:
            if isinstance(record, Chunk):
                chunk = record.data
            elif isinstance(record, MessageIndex):
                for t_ns, offset in record.records:
                    opcode, _, channel_id, _, log_time = struct.unpack_from("<BQHIQ", chunk, offset)
                    assert (opcode, channel_id, log_time) == (0x05, record.channel_id, t_ns)
                    seen += 1
    assert seen == n_messages
