"""wing_sim_recorder over real DDS: a second process publishes the wing topics (values known from the
tick index), the recorder (a third process) writes the bag; readers this project did not write
(rosbags, mcap + mcap-ros2-support) must see every message, in order, with equal values.
SIGINT/SIGTERM must leave a complete bag; after SIGKILL the readable chunks must be recoverable.

Run as a script (`python test/test_recorder.py publish N RATE_HZ TIMES_FILE`) this file is the publisher.
"""
from __future__ import annotations

import json
import math
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest

N_BENDING, N_TORSION = 3, 2
SHAPE_EVERY, DIAG_EVERY = 10, 50      # ticks between ~/wing_shape and /diagnostics messages


def expected_tip(i: int) -> tuple[float, float, float, float]:
    """Tip deflection (m), twist (rad), their rates at tick i (the publisher sends exactly these)."""
    return 0.5 * math.sin(0.01 * i), 0.05 * math.cos(0.01 * i), 1e-3 * i, -1e-3 * i


def expected_eta(i: int) -> np.ndarray:
    return np.array([1e-3 * i * (k + 1) for k in range(N_BENDING + N_TORSION)])


def publish(n_ticks: int, rate_hz: float, times_file: str, wait_for_recorder: bool = False) -> None:
    """Publish n_ticks ticks of every wing publication at rate_hz; write each tick's publish time.
    With wait_for_recorder, first wait (up to 120 s) until a recorder's ~/recorder_progress says
    the last tick is written, so that nothing is still in flight when the test stops it."""
    import rclpy
    from ros_helpers import wait_for_recorder_progress, wait_until_matched

    from wing_sim_msgs_py import conversions as cv
    from wing_sim_msgs_py import qos, topics

    rclpy.init()
    node = rclpy.create_node(topics.NODE_NAME)
    pubs = {e: node.create_publisher(cv.message_class(e.type), e.name, qos.profile(e)) for e in topics.PUBLICATIONS}
    pubs.update({e: node.create_publisher(cv.message_class(e.type), topics.fully_qualified(e.name), qos.profile(e))
                 for e in topics.SUBSCRIPTIONS})   # the commands, as a commander would send them
    wait_until_matched(pubs.values())
    counts = {e.name: 0 for e in pubs}
    sent_ns = []
    t0 = time.perf_counter()
    for i in range(n_ticks):
        t = i / rate_hz
        d, tw, dr, twr = expected_tip(i)
        eta = expected_eta(i)
        msgs = {topics.TIP_STATE: cv.tip_state_msg(t, d, tw, dr, twr),
                topics.MODAL_STATE: cv.modal_state_msg(t, eta, -eta, N_BENDING),
                topics.TIP_POSE: cv.tip_pose_msg(t, 16.0, d, tw),
                topics.ROOT_LOADS: cv.root_loads_msg(t, 10.0 + i, -2.0 * i, 0.5 * i),
                topics.TIP_IMU: cv.tip_imu_msg(t, [0.0, 0.0, 0.5 * i], [0.01 * i, -twr, 0.0], tw),
                topics.APPLIED_INPUTS: cv.applied_inputs_msg(t, 20.0 + 1e-3 * i, 0.0, [0.01 * i], [0.01 * i], [0.0]),
                topics.CLOCK: cv.clock_msg(t)}
        if i % SHAPE_EVERY == 0:
            s = np.linspace(0.0, 16.0, 9)
            msgs[topics.WING_SHAPE] = cv.wing_shape_msg(t, s, d * (s / 16.0) ** 2)
        if i % DIAG_EVERY == 0:
            msgs[topics.DIAGNOSTICS] = cv.diagnostics_msg(t, 0, "running", {"ticks": i, "real_time_factor": 1.0})
            msgs[topics.AIRSPEED] = cv.airspeed_msg(20.0 + i)
            msgs[topics.CONTROL_SURFACES] = cv.control_surfaces_msg([0.001 * i])
            msgs[topics.CONTROL_SURFACES_STAMPED] = cv.control_surfaces_stamped_msg(t, [0.001 * i])
            msgs[topics.GUST] = cv.gust_msg(0.01 * i)
        sent_ns.append(time.time_ns())
        for endpoint, msg in msgs.items():
            pubs[endpoint].publish(msg)
            counts[endpoint.name] += 1
        # pace at rate_hz without catch-up bursts: a burst longer than a topic's KEEP_LAST depth
        # (state 50, clock 1) overruns the writer's history before DDS sends it (not the recorder's doing)
        target = t0 + (i + 1) / rate_hz
        if time.perf_counter() > target + 2.0 / rate_hz:
            t0 = time.perf_counter() - (i + 1) / rate_hz
            target = t0 + (i + 1) / rate_hz
        time.sleep(1e-4)
        while time.perf_counter() < target:
            time.sleep(min(2e-4, max(0.0, target - time.perf_counter())))
    written_s = wait_for_recorder_progress(node, (n_ticks - 1) / rate_hz) if wait_for_recorder else None
    Path(times_file).write_text(json.dumps({"sent_ns": sent_ns, "counts": counts, "recorder_written_s": written_s}))
    time.sleep(3.0)  # stay matched while the test stops the recorder
    node.destroy_node()
    rclpy.shutdown()


# ----------------------------------------------------------------------------- helpers

def _start_recorder(spawn_python, bag: Path, *extra: str, **popen_kwargs):
    proc = spawn_python(["-m", "wing_sim.ros.recorder", "-o", str(bag), *extra], **popen_kwargs)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        _, err = proc.read_output()
        if "recording" in err:
            return proc
        assert proc.poll() is None, f"recorder exited early: {proc.read_output()}"
        time.sleep(0.05)
    raise AssertionError(f"recorder did not start: {proc.read_output()}")


def _start_publisher(spawn_python, n_ticks: int, rate_hz: float, times_file: Path, wait_for_recorder: bool = False,
                     **popen_kwargs):
    args = [str(Path(__file__).resolve()), "publish", str(n_ticks), str(rate_hz), str(times_file)]
    return spawn_python(args + (["wait"] if wait_for_recorder else []), **popen_kwargs)


def _wait_file(path: Path, proc, timeout_s: float = 40.0) -> dict:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and path.stat().st_size:
            return json.loads(path.read_text())
        assert proc.poll() is None, f"publisher died: {proc.read_output()}"
        time.sleep(0.05)
    raise AssertionError("publisher did not finish")


def _rosbags_messages(bag: Path) -> dict[str, list]:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    out: dict[str, list] = {}
    with Reader(bag) as reader:
        for conn, t_ns, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t_ns, store.deserialize_cdr(raw, conn.msgtype)))
    return out


def _tick_of(msg) -> int:
    """Tick index from a header stamp (stamps are i / 1000 s)."""
    return round((msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec) * 1000.0)


# ----------------------------------------------------------------------------- tests

def test_resolve_topics_names_and_errors():
    from wing_sim.ros.recorder import resolve_topics

    specs = resolve_topics(["tip_state", "~/modal_state", "/wing_sim/tip_pose", "/diagnostics", "clock"])
    assert [s.name for s in specs] == ["/wing_sim/tip_state", "/wing_sim/modal_state", "/wing_sim/tip_pose",
                                       "/diagnostics", "/clock"]
    assert [s.type for s in specs][:2] == ["sensor_msgs/msg/JointState"] * 2
    everything = resolve_topics(None, node_name="left_wing", namespace="/plane")
    assert len(everything) == 13 and "/plane/left_wing/tip_state" in [s.name for s in everything]   # 4 commands + 9 outputs
    assert "/plane/left_wing/gust" in [s.name for s in everything]
    assert "/clock" in [s.name for s in everything] and "/diagnostics" in [s.name for s in everything]
    with pytest.raises(ValueError, match="topics: 'tip_stat' is not a wing_sim topic"):
        resolve_topics(["tip_stat"])


def test_bag_writer_refuses_existing_path_and_bad_sizes(tmp_path):
    from wing_sim.ros.recorder import BagWriter

    with pytest.raises(ValueError, match="exists already"):
        BagWriter(tmp_path)
    with pytest.raises(ValueError, match="queue_size"):
        BagWriter(tmp_path / "b", queue_size=0)


def test_bag_writer_counts_drops_when_the_queue_is_full(tmp_path):
    """A full queue drops (and counts) instead of growing; everything queued is written."""
    import threading

    from rclpy.serialization import serialize_message
    from rosbags.rosbag2 import Reader
    from std_msgs.msg import Float64

    from wing_sim.ros.recorder import BagWriter

    entered, release = threading.Event(), threading.Event()

    class StalledWriter(BagWriter):
        """The real writer, whose thread stalls on its first message (a slow disk)."""

        def _handle(self, item, typestore):
            if item[0] == "msg" and not release.is_set():
                entered.set()
                release.wait(10)
            super()._handle(item, typestore)

    writer = StalledWriter(tmp_path / "bag", queue_size=5, chunk_interval_s=0.05)
    writer.add_topic("/x", "std_msgs/msg/Float64")
    data = [serialize_message(Float64(data=float(k))) for k in range(11)]
    assert writer.put("/x", 0, data[0])
    assert entered.wait(10)                      # the thread holds message 0; the queue is empty
    accepted = [writer.put("/x", k, data[k]) for k in range(1, 11)]
    assert accepted == [True] * 5 + [False] * 5  # 5 fit in the queue, 5 are dropped
    release.set()
    stats = writer.close()
    assert stats.dropped == 5 and stats.written == {"/x": 6}
    with Reader(tmp_path / "bag") as reader:
        assert reader.message_count == 6
        assert [t for _, t, _ in reader.messages()] == [0, 1, 2, 3, 4, 5]


def test_sigint_after_a_run_every_message_in_order_with_equal_values(tmp_path, spawn_python):
    """2000 ticks at 1 kHz (12 000+ messages on 10 topics), SIGINT after the publisher is done:
    rosbags and mcap see each message once, in order, with the published values."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    n = 2000
    bag = tmp_path / "run"
    recorder = _start_recorder(spawn_python, bag)
    publisher = _start_publisher(spawn_python, n, 1000.0, tmp_path / "times.json", wait_for_recorder=True)
    sent = _wait_file(tmp_path / "times.json", publisher, 180.0)
    assert sent["recorder_written_s"] == pytest.approx((n - 1) / 1000.0), sent["recorder_written_s"]
    recorder.send_signal(signal.SIGINT)
    assert recorder.wait(20) == 0, recorder.read_output()

    # rosbags: counts per topic equal what was published, and values equal. /clock (KEEP_LAST 1)
    # and ~/wing_shape (KEEP_LAST 5) are published with so shallow a writer history that a loaded
    # machine can lose a sample before DDS delivers it (measured: up to 9 of 2000 /clock, 1 of 200
    # shapes); for those the bag must hold an in-order subset of >= 95 %.
    msgs = _rosbags_messages(bag)
    counts = {topic: len(v) for topic, v in msgs.items()}
    expected_counts = {("/wing_sim/" + k[2:] if k.startswith("~/") else k): v for k, v in sent["counts"].items()}
    shallow = {"/clock", "/wing_sim/wing_shape"}
    missing = sorted(set(range(n)) - {_tick_of(m) for _, m in msgs["/wing_sim/tip_state"]})
    assert not missing, f"tip_state ticks missing: {missing[:5]}..{missing[-5:]} ({len(missing)})"
    assert {k: v for k, v in counts.items() if k not in shallow} == \
        {k: v for k, v in expected_counts.items() if k not in shallow}
    assert counts["/wing_sim/tip_state"] == n
    clock_ticks = [round((m.clock.sec + 1e-9 * m.clock.nanosec) * 1000.0) for _, m in msgs["/clock"]]
    shape_ticks = [_tick_of(m) for _, m in msgs["/wing_sim/wing_shape"]]
    assert clock_ticks == sorted(set(clock_ticks)) and set(clock_ticks) <= set(range(n))
    assert shape_ticks == sorted(set(shape_ticks)) and set(shape_ticks) <= set(range(0, n, SHAPE_EVERY))
    assert len(clock_ticks) >= 0.95 * n and len(shape_ticks) >= 0.95 * n // SHAPE_EVERY
    if len(clock_ticks) < n or len(shape_ticks) < n // SHAPE_EVERY:
        print(f"shallow-history losses: /clock {n - len(clock_ticks)} of {n}, "
              f"wing_shape {n // SHAPE_EVERY - len(shape_ticks)} of {n // SHAPE_EVERY}")
    tips = msgs["/wing_sim/tip_state"]
    assert [_tick_of(m) for _, m in tips] == list(range(n))          # every tick, in order
    assert all(t1 > t0 for (t0, _), (t1, _) in zip(tips, tips[1:]))  # bag times increase
    for i, (_, m) in enumerate(tips):
        d, tw, dr, twr = expected_tip(i)
        assert list(m.name) == ["tip_deflection", "tip_twist"]
        assert m.position.tolist() == [d, tw] and m.velocity.tolist() == [dr, twr]
    for i, (_, m) in enumerate(msgs["/wing_sim/modal_state"]):
        assert np.array_equal(m.position, expected_eta(i)) and np.array_equal(m.velocity, -expected_eta(i))
    loads = msgs["/wing_sim/root_loads"]
    assert [m.wrench.force.z for _, m in loads] == [10.0 + i for i in range(n)]
    assert [m.data for _, m in msgs["/wing_sim/airspeed"]] == [20.0 + i for i in range(0, n, DIAG_EVERY)]

    # mcap + mcap-ros2-support, straight from the .mcap file
    with open(bag / "run.mcap", "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        stats = reader.get_summary().statistics
        assert stats.message_count == sum(counts.values())
        decoded = [(m.log_time, d) for _, _, m, d in reader.iter_decoded_messages(topics=["/wing_sim/tip_state"])]
    assert len(decoded) == n
    for i, (_, d) in enumerate(decoded):
        assert list(d.position) == list(expected_tip(i)[:2]) and list(d.velocity) == list(expected_tip(i)[2:])
    assert [t for t, _ in decoded] == [t for t, _ in tips]

    # metadata.yaml as ros2 bag writes it
    import yaml

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["run.mcap"]
    assert meta["message_count"] == sum(counts.values())
    by_name = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    tip_meta = by_name["/wing_sim/tip_state"]
    assert tip_meta["message_count"] == n
    assert tip_meta["topic_metadata"]["type"] == "sensor_msgs/msg/JointState"
    assert tip_meta["topic_metadata"]["serialization_format"] == "cdr"
    assert tip_meta["topic_metadata"]["type_description_hash"].startswith("RIHS01_")
    assert tip_meta["topic_metadata"]["offered_qos_profiles"][0]["reliability"] == "reliable"
    assert meta["custom_data"]["wing_sim.dropped_messages"] == "0"


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_mid_stream_leaves_a_complete_bag_with_every_received_message(tmp_path, spawn_python, sig):
    """The signal arrives while 1 kHz publishing goes on: the bag is complete (footer, summary,
    metadata), holds an unbroken prefix of ticks 0..K-1, at least every tick published 100 ms
    before the signal, and at least as many messages as the recorder had received at the signal."""
    from mcap.reader import make_reader

    bag = tmp_path / "sig"
    recorder = _start_recorder(spawn_python, bag)
    publisher = _start_publisher(spawn_python, 3000, 1000.0, tmp_path / "times.json")
    # wait until the recorder has data on disk, then signal mid-stream
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and (bag / "sig.mcap").stat().st_size < 200_000:
        time.sleep(0.02)
    signal_ns = time.time_ns()
    recorder.send_signal(sig)
    assert recorder.wait(20) == 0, recorder.read_output()
    sent = _wait_file(tmp_path / "times.json", publisher)
    assert sent["sent_ns"][-1] > signal_ns, "the publisher finished before the signal: not mid-stream"

    msgs = _rosbags_messages(bag)
    ticks = [_tick_of(m) for _, m in msgs["/wing_sim/tip_state"]]
    assert ticks == list(range(len(ticks)))
    before = sum(1 for t in sent["sent_ns"] if t < signal_ns - 100_000_000)
    assert len(ticks) >= before > 0
    _, err = recorder.read_output()
    line = [x for x in err.splitlines() if "wrote" in x][-1]
    written = int(line.split("wrote ")[1].split()[0])
    received_at_signal = int(line.split("(")[1].split()[0])
    assert written >= received_at_signal > 0
    assert written == sum(len(v) for v in msgs.values())
    with open(bag / "sig.mcap", "rb") as fh:
        summary = make_reader(fh).get_summary()
    assert summary is not None and summary.statistics.message_count == written


def test_sigkill_loses_at_most_the_open_chunk_and_recovery_restores_the_rest(tmp_path, spawn_python):
    """SIGKILL mid-stream: no footer/metadata (rosbags cannot open it); `recover_bag` rebuilds a
    complete bag holding an unbroken prefix of ticks that reaches within chunk_interval + 0.4 s of
    the kill (the flushed chunks)."""
    from rosbags.rosbag2 import Reader

    from wing_sim.bags.tools import recover_bag

    chunk_interval = 0.2
    bag = tmp_path / "killed"
    recorder = _start_recorder(spawn_python, bag, "--chunk-interval", str(chunk_interval))
    publisher = _start_publisher(spawn_python, 3000, 1000.0, tmp_path / "times.json")
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and (bag / "killed.mcap").stat().st_size < 300_000:
        time.sleep(0.02)
    time.sleep(0.13)   # not in step with the chunk flushes
    kill_ns = time.time_ns()
    recorder.send_signal(signal.SIGKILL)
    recorder.wait(10)
    sent = _wait_file(tmp_path / "times.json", publisher)
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(FileNotFoundError):
        with Reader(bag):
            pass
    assert (bag / "killed.mcap").read_bytes()[-8:] != b"\x89MCAP0\r\n"   # no footer magic

    report = recover_bag(bag)
    assert report.stopped_by is not None and report.total > 0
    msgs = _rosbags_messages(Path(report.output))
    ticks = [_tick_of(m) for _, m in msgs["/wing_sim/tip_state"]]
    assert ticks == list(range(len(ticks)))
    for i, (_, m) in enumerate(msgs["/wing_sim/tip_state"]):
        assert m.position.tolist() == list(expected_tip(i)[:2])
    published_before_kill = sum(1 for t in sent["sent_ns"] if t < kill_ns)
    last_recovered_ns = sent["sent_ns"][len(ticks) - 1]
    lost_s = (kill_ns - last_recovered_ns) * 1e-9
    print(f"SIGKILL: published before kill {published_before_kill} ticks, recovered {len(ticks)}, "
          f"lost {published_before_kill - len(ticks)} ticks = {lost_s:.3f} s; {report.total} messages recovered, "
          f"{report.bytes_recovered}/{report.file_size} bytes")
    assert 0.0 <= lost_s <= chunk_interval + 0.4


if __name__ == "__main__" and len(sys.argv) > 1 and sys.argv[1] == "publish":
    publish(int(sys.argv[2]), float(sys.argv[3]), sys.argv[4], wait_for_recorder=sys.argv[5:] == ["wait"])


def _pinned(cpu: int, nice: int = 0):
    """A Popen preexec_fn: the child (and every thread it starts) runs on CPU `cpu` at niceness `nice`."""
    def apply():
        os.sched_setaffinity(0, {cpu})
        os.nice(nice)
    return apply


def _starve_cpu(spawn_python, cpu: int, seconds: float) -> None:
    """Two busy loops at niceness 0 on CPU `cpu` for `seconds`: a nice-19 process pinned there gets
    about 15 / (2 * 1024 + 15) of it (CFS weights), i.e. under 1 %."""
    hogs = [spawn_python(["-c", "while True: pass"], preexec_fn=_pinned(cpu)) for _ in range(2)]
    time.sleep(seconds)
    for hog in hogs:
        hog.kill()
        hog.wait()


def test_a_recorder_starved_of_cpu_counts_exactly_what_it_lost(tmp_path, spawn_python):
    """The recorder falls behind on purpose at real time: pinned to one CPU at niceness 19, it is
    starved three times for 4 s by two busy loops on that CPU while 20 000 ticks go out at 1 kHz
    from a publisher on the other CPU that never waits. What the DDS histories cannot hold is lost
    (measured: tip_state lost about 2 600 of 20 000, /clock about 9 000). Per topic, the losses the
    recorder counts (publication sequence gaps, custom_data and exit line) equal what the publisher
    counted as published minus what the bag holds. The publisher then waits until the recorder
    reports (~/recorder_progress) that the last tick is written, so that no message is still in
    flight when SIGINT ends the recording: a loss after the last message that arrives cannot be seen
    by a sequence-gap counter. (SIGSTOP is not used: Fast DDS may drop a stopped reader's
    shared-memory port for good, after which nothing arrives at all.)"""
    from wing_sim.bags.losses import bag_stamp_gaps, before_first_from_custom_data, losses_from_custom_data
    from wing_sim.bags.tools import bag_custom_data

    n = 20_000
    bag = tmp_path / "run"
    two_cpus = len(os.sched_getaffinity(0)) >= 2
    recorder = _start_recorder(spawn_python, bag, preexec_fn=_pinned(0, nice=19))
    publisher = _start_publisher(spawn_python, n, 1000.0, tmp_path / "times.json", wait_for_recorder=True,
                                 preexec_fn=_pinned(1) if two_cpus else None)
    time.sleep(2.0)
    for _ in range(3):
        _starve_cpu(spawn_python, 0, 4.0)
        time.sleep(1.0)
    sent = _wait_file(tmp_path / "times.json", publisher, 180.0)
    caught_up_s = sent["recorder_written_s"]
    assert caught_up_s == pytest.approx((n - 1) / 1000.0), f"the recorder did not catch up: written to {caught_up_s} s"
    recorder.send_signal(signal.SIGINT)
    assert recorder.wait(20) == 0, recorder.read_output()

    recorded = {topic: len(v) for topic, v in _rosbags_messages(bag).items()}
    published = {("/wing_sim/" + k[2:] if k.startswith("~/") else k): v for k, v in sent["counts"].items()}
    lost = losses_from_custom_data(bag_custom_data(bag))
    assert lost is not None
    report = {t: (published[t], recorded.get(t, 0), lost.get(t, 0)) for t in published}
    print("published, recorded, counted lost per topic:", report)
    custom = bag_custom_data(bag)
    dropped = int(custom["wing_sim.dropped_messages"])
    before = before_first_from_custom_data(custom)    # published before the recorder's first message
    print("published before the first message received, per topic:", before)
    for topic, (pub, rec, counted) in report.items():
        assert pub - rec >= counted + before[topic], f"{topic}: published {pub}, recorded {rec}, counted lost {counted}"
    # what is missing and neither counted lost upstream nor published before the recorder's first
    # message was dropped by the recorder's own full queue (a starved writer thread), counted there in
    # all: every missing message is accounted for
    assert sum(pub - rec - counted - before[t] for t, (pub, rec, counted) in report.items()) == dropped, \
        (report, before, dropped)
    assert lost["/wing_sim/tip_state"] > 0             # the starvation did make it lose state messages
    assert int(custom["wing_sim.lost_messages"]) == sum(lost.values())
    gaps = bag_stamp_gaps(bag, ["/clock", "/wing_sim/tip_state"])
    for topic in ("/clock", "/wing_sim/tip_state"):     # the stamps tell the same story
        assert gaps[topic].missing == published[topic] - recorded[topic] - before[topic], (topic, gaps[topic], report[topic])
    _, err = recorder.read_output()
    assert f"{dropped} dropped by its full queue" in err, err
    assert f"{sum(lost.values())} lost before the recorder" in err
