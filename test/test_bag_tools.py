"""`wing-sim bag` on a run recorded over real DDS: a second process publishes a known limit cycle
(tip deflection A sin(2 pi f t), twist B sin(2 pi f t + 0.7)) at 200 Hz for 6 s; the recorder (a
third process) writes the bag. The summary, CSV, .rrd (checked by `rerun rrd verify` and read back
with rerun's own RrdReader) and LCO analysis are compared with those known values; a truncated
copy of the bag is recovered.

Run as a script (`python test/test_bag_tools.py publish DONE_FILE`) this file is the publisher.
"""
from __future__ import annotations

import csv
import json
import math
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

RATE_HZ, N_TICKS = 200.0, 1200
AMP_M, AMP_RAD, FREQ_HZ, PHASE = 0.3, 0.04, 2.5, 0.7
N_BENDING, N_TORSION = 2, 2
SPAN_M = 16.0


def tip(i: int) -> tuple[float, float, float, float]:
    """Published tip deflection (m), twist (rad) and their rates at tick i (t = i / RATE_HZ)."""
    w, t = 2 * math.pi * FREQ_HZ, i / RATE_HZ
    return (AMP_M * math.sin(w * t), AMP_RAD * math.sin(w * t + PHASE),
            AMP_M * w * math.cos(w * t), AMP_RAD * w * math.cos(w * t + PHASE))


def eta(i: int) -> np.ndarray:
    """Modal amplitudes consistent with tip(): tip = Phi_1(L) q_1 = 2 q_1 (classical clamped-free
    normalisation), twist = Theta_1(L) p_1 = p_1."""
    d, tw, _, _ = tip(i)
    return np.array([d / 2.0, 0.0, tw, 0.0])


def publish(done_file: str) -> None:
    import rclpy
    from ros_helpers import wait_for_recorder_progress, wait_until_matched

    from wing_sim_msgs_py import conversions as cv
    from wing_sim_msgs_py import qos, topics

    rclpy.init()
    node = rclpy.create_node(topics.NODE_NAME)
    pubs = {e: node.create_publisher(cv.message_class(e.type), e.name, qos.profile(e)) for e in topics.PUBLICATIONS}
    wait_until_matched(pubs.values())
    t0 = time.perf_counter()
    for i in range(N_TICKS):
        t = i / RATE_HZ
        d, tw, dr, twr = tip(i)
        e = eta(i)
        pubs[topics.TIP_STATE].publish(cv.tip_state_msg(t, d, tw, dr, twr))
        pubs[topics.MODAL_STATE].publish(cv.modal_state_msg(t, e, np.zeros(4), N_BENDING))
        pubs[topics.TIP_POSE].publish(cv.tip_pose_msg(t, SPAN_M, d, tw))
        pubs[topics.ROOT_LOADS].publish(cv.root_loads_msg(t, 100.0 * d, 1000.0 * d, 10.0 * tw))
        pubs[topics.APPLIED_INPUTS].publish(cv.applied_inputs_msg(t, 30.0, 0.0, [0.0], [0.0], [0.0]))
        pubs[topics.CLOCK].publish(cv.clock_msg(t))
        if i % 10 == 0:
            s = np.linspace(0.0, SPAN_M, 5)
            pubs[topics.WING_SHAPE].publish(cv.wing_shape_msg(t, s, d * (s / SPAN_M) ** 2))
        if i % 100 == 0:
            pubs[topics.DIAGNOSTICS].publish(cv.diagnostics_msg(
                t, 0, "running", {"ticks": i, "real_time_factor": 1.0, "model_valid": True}))
        target = t0 + (i + 1) / RATE_HZ
        while time.perf_counter() < target:
            time.sleep(min(1e-3, max(0.0, target - time.perf_counter())))
    written_s = wait_for_recorder_progress(node, (N_TICKS - 1) / RATE_HZ)    # nothing left in flight
    Path(done_file).write_text(f"done {written_s}")
    time.sleep(3.0)
    node.destroy_node()
    rclpy.shutdown()


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """Record the publisher's run with wing_sim_recorder (both in their own processes)."""
    import conftest

    root = tmp_path_factory.mktemp("bag")
    path = root / "lco_run"
    logs = [open(root / f"{name}.log", "w+") for name in ("recorder", "publisher")]
    env = conftest.clean_child_env()
    python = str(conftest.VENV_PYTHON)
    recorder = subprocess.Popen([python, "-m", "wing_sim.ros.recorder", "-o", str(path)], env=env,
                                cwd=str(conftest.REPO_ROOT), stdout=logs[0], stderr=logs[0])
    publisher = None
    try:
        deadline = time.monotonic() + 30
        while "recording" not in Path(logs[0].name).read_text():
            assert recorder.poll() is None and time.monotonic() < deadline, Path(logs[0].name).read_text()
            time.sleep(0.05)
        publisher = subprocess.Popen([python, str(Path(__file__).resolve()), "publish", str(root / "done")],
                                     env=env, cwd=str(conftest.REPO_ROOT), stdout=logs[1], stderr=logs[1])
        deadline = time.monotonic() + 180
        while not ((root / "done").exists() and (root / "done").stat().st_size):
            assert publisher.poll() is None and time.monotonic() < deadline, Path(logs[1].name).read_text()
            time.sleep(0.05)
        written_s = (root / "done").read_text().split()[1]
        assert written_s != "None" and float(written_s) == pytest.approx((N_TICKS - 1) / RATE_HZ), written_s
        recorder.send_signal(signal.SIGINT)
        assert recorder.wait(20) == 0, Path(logs[0].name).read_text()
    finally:
        for proc in (recorder, publisher):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait()
        for log in logs:
            log.close()
    return path


def _cli(capsys, *argv) -> tuple[int, str, str]:
    from wing_sim.cli.main import main

    code = main(["bag", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_info_counts_types_and_rates(bag, capsys):
    code, out, _ = _cli(capsys, "info", str(bag), "--json")
    assert code == 0
    info = json.loads(out)
    topics = {t["name"]: t for t in info["topics"]}
    assert topics["/wing_sim/tip_state"]["count"] == N_TICKS
    assert topics["/wing_sim/tip_state"]["type"] == "sensor_msgs/msg/JointState"
    assert topics["/wing_sim/wing_shape"]["count"] == N_TICKS // 10
    assert topics["/diagnostics"]["count"] == N_TICKS // 100
    assert topics["/clock"]["count"] == N_TICKS
    assert info["message_count"] == 6 * N_TICKS + N_TICKS // 10 + N_TICKS // 100
    # rate and duration from the bag's (reception) times, read independently with rosbags: they
    # depend on the machine's load (a loaded recorder receives late), the arithmetic must not
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        tip_ns = [t for c, t, _ in reader.messages() if c.topic == "/wing_sim/tip_state"]
        all_ns = [t for _, t, _ in reader.messages()]
    assert topics["/wing_sim/tip_state"]["rate_hz"] == pytest.approx((N_TICKS - 1) / ((tip_ns[-1] - tip_ns[0]) * 1e-9))
    assert info["duration_s"] == pytest.approx((max(all_ns) - min(all_ns)) * 1e-9, abs=1e-6)   # end_time is last + 1 ns
    code, out, _ = _cli(capsys, "info", str(bag))
    assert code == 0 and "/wing_sim/tip_state" in out and str(N_TICKS) in out


def test_csv_rows_equal_the_published_values(bag, tmp_path, capsys):
    code, out, _ = _cli(capsys, "csv", str(bag), "-o", str(tmp_path), "--topics", "/wing_sim/tip_state",
                        "/wing_sim/modal_state", "/diagnostics")
    assert code == 0
    with open(tmp_path / "wing_sim__tip_state.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == N_TICKS
    assert list(rows[0]) == ["bag_time_ns", "time_s", "tip_deflection_m", "tip_twist_rad",
                             "tip_deflection_rate_mps", "tip_twist_rate_rad_s"]
    for i, row in enumerate(rows):
        assert (float(row["tip_deflection_m"]), float(row["tip_twist_rad"]),
                float(row["tip_deflection_rate_mps"]), float(row["tip_twist_rate_rad_s"])) == tip(i)
        assert float(row["time_s"]) == pytest.approx(i / RATE_HZ, abs=1e-9)
    with open(tmp_path / "wing_sim__modal_state.csv") as fh:
        modal = list(csv.DictReader(fh))
    assert [k for k in modal[0] if k.endswith(("_m", "_rad"))] == ["bending_1_m", "bending_2_m", "torsion_1_rad",
                                                                  "torsion_2_rad"]
    assert [float(r["torsion_1_rad"]) for r in modal] == [eta(i)[2] for i in range(N_TICKS)]
    with open(tmp_path / "diagnostics.csv") as fh:
        diag = list(csv.DictReader(fh))
    assert [int(r["ticks"]) for r in diag] == list(range(0, N_TICKS, 100))
    assert {r["model_valid"] for r in diag} == {"true"}


def _rrd_scalars(path: Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(sim_time s, values) of one Scalars entity, read with rerun's RrdReader (all its chunks)."""
    import rerun.chunk as rc

    times, values = [], []
    for chunk in rc.RrdReader(str(path)).stream().to_chunks():
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        if "Scalars:scalars" not in batch.schema.names:
            continue
        times.append(batch.column("sim_time").to_numpy().astype("int64") * 1e-9)
        values.extend(batch.column("Scalars:scalars").to_pylist())
    order = np.argsort(np.concatenate(times), kind="stable")
    return np.concatenate(times)[order], np.array(values, dtype=float)[order]


def test_rrd_is_verified_by_rerun_and_holds_the_published_tip_states(bag, tmp_path, capsys):
    out = tmp_path / "run.rrd"
    code, _, err = _cli(capsys, "rrd", str(bag), "-o", str(out), "--wing", "hale")
    assert code == 0, err
    from wing_sim.viz.rerun_stream import rerun_executable

    verify = subprocess.run([rerun_executable(), "rrd", "verify", str(out)], capture_output=True, text=True,
                            timeout=60, env={**__import__("os").environ, "CI": "1"})
    assert verify.returncode == 0, verify.stderr
    t, deflection = _rrd_scalars(out, "/tip/deflection_m")
    _, twist = _rrd_scalars(out, "/tip/twist_rad")
    assert t.size == N_TICKS
    assert np.allclose(t, np.arange(N_TICKS) / RATE_HZ, atol=1e-9)
    expected = np.array([tip(i)[:2] for i in range(N_TICKS)])
    assert np.array_equal(deflection[:, 0], expected[:, 0]) and np.array_equal(twist[:, 0], expected[:, 1])
    _, bending = _rrd_scalars(out, "/modes/bending_m")
    assert bending.shape == (N_TICKS, N_BENDING)
    # the 3D wing: decimated to 30 frames per simulated second
    import rerun.chunk as rc

    frames = sum(c.num_rows for c in rc.RrdReader(str(out)).stream().to_chunks() if c.entity_path == "/wing/surface")
    duration = (N_TICKS - 1) / RATE_HZ
    assert abs(frames - duration * 30.0) <= 2


def test_analyze_finds_the_published_limit_cycle(bag, tmp_path, capsys):
    spec_file = tmp_path / "spec.csv"
    code, out, _ = _cli(capsys, "analyze", str(bag), "--json", "--spectrum", str(spec_file))
    assert code == 0
    result = json.loads(out)
    lco = result["lco"]
    assert lco is not None and lco["periodic"] is True and result["decayed"] is False
    # sampled sine at 200 Hz: the sampled peak-to-peak falls short of 2A by at most 1 - cos(pi f dt) = 3.1e-4
    assert lco["tip_deflection_amplitude_m"] == pytest.approx(AMP_M, rel=4e-4)
    assert lco["tip_twist_amplitude_deg"] == pytest.approx(math.degrees(AMP_RAD), rel=4e-4)
    assert lco["frequency_hz"] == pytest.approx(FREQ_HZ, abs=0.01)
    assert result["samples"] == N_TICKS and result["missing_samples"] == 0 and result["valid"] is True
    assert result["final_time_s"] == pytest.approx((N_TICKS - 1) / RATE_HZ)
    # gust-response figures over the record: peaks and RMS of the published series (root moment 1000 d N m)
    gust = result["gust_response"]
    assert gust["peaks"]["tip_deflection_m"]["max"] == pytest.approx(AMP_M, rel=4e-4)
    assert gust["rms"]["tip_deflection_m"] == pytest.approx(AMP_M / math.sqrt(2), rel=0.02)
    assert gust["peaks"]["root_bending_moment_nm"]["min"] == pytest.approx(-1000.0 * AMP_M, rel=4e-4)
    assert gust["peaks"]["gust_velocity_mps"]["max"] == 0.0 and gust["rms"]["gust_velocity_mps"] == 0.0
    spectrum = np.loadtxt(spec_file, delimiter=",", skiprows=1)
    peak = spectrum[np.argmax(spectrum[:, 1])]
    assert peak[0] == pytest.approx(FREQ_HZ, abs=0.05)
    assert peak[1] == pytest.approx(AMP_M, rel=0.1)   # Hann-window amplitude correction, leakage


def _message_index_cut(path: Path) -> float:
    """Fraction of the file's size that falls 5 bytes into its second MessageIndex record (a cut
    there once raised struct.error out of the mcap reader instead of ending the recovery)."""
    from mcap.records import MessageIndex
    from mcap.stream_reader import StreamReader

    class Counting:
        def __init__(self, fh):
            self.fh, self.pos = fh, 0

        def read(self, n=-1):
            data = self.fh.read(n)
            self.pos += len(data)
            return data

    with path.open("rb") as fh:
        counted = Counting(fh)
        starts = []
        previous = counted.pos
        for record in StreamReader(counted, skip_magic=False).records:
            if isinstance(record, MessageIndex):
                starts.append(previous)
            previous = counted.pos
    return (starts[1] + 5) / path.stat().st_size


@pytest.mark.parametrize("cut", [0.6, "message_index", 0.35, 0.85])
def test_recover_a_truncated_copy_keeps_an_unbroken_prefix(bag, tmp_path, capsys, cut):
    """Cut the .mcap at a fraction of its size, or inside a message index record (what a killed
    writer leaves): the recovered bag is complete and holds the first ticks unchanged."""
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    data = (bag / "lco_run.mcap").read_bytes()
    if cut == "message_index":
        cut = _message_index_cut(bag / "lco_run.mcap")
    (damaged / "damaged.mcap").write_bytes(data[: int(round(cut * len(data)))])
    code, out, _ = _cli(capsys, "recover", str(damaged), "--json")
    assert code == 0
    report = json.loads(out)
    assert report["stopped_by"] is not None and report["bytes_recovered"] <= report["file_size"]
    from wing_sim.bags.tools import read_messages

    tips = [m for topic, _, _, m in read_messages(report["output"]) if topic == "/wing_sim/tip_state"]
    assert 0 < len(tips) < N_TICKS and report["messages"]["/wing_sim/tip_state"] == len(tips)
    assert [tuple(m.position) for m in tips] == [tip(i)[:2] for i in range(len(tips))]
    if cut != 0.6:
        return
    # a complete bag recovers to the same messages
    whole = tmp_path / "whole"
    shutil.copytree(bag, whole)
    code, out, _ = _cli(capsys, "recover", str(whole), "-o", str(tmp_path / "whole_again"), "--json")
    again = json.loads(out)
    assert code == 0 and again["total"] == 6 * N_TICKS + N_TICKS // 10 + N_TICKS // 100


def test_errors_name_the_problem(tmp_path, capsys):
    code, _, err = _cli(capsys, "info", str(tmp_path / "nope"))
    assert code == 2 and "does not exist" in err
    (tmp_path / "half").mkdir()
    (tmp_path / "half" / "half.mcap").write_bytes(b"\x89MCAP0\r\n")
    code, _, err = _cli(capsys, "info", str(tmp_path / "half"))
    assert code == 2 and "no metadata.yaml" in err and "recover" in err


def test_recover_refuses_a_file_that_is_no_mcap_and_leaves_nothing(tmp_path, capsys):
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(bytes(range(256)) * 2)
    code, out, err = _cli(capsys, "recover", str(garbage), "-o", str(tmp_path / "out"))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "is not an MCAP file" in err and not (tmp_path / "out").exists()
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"\x89MCAP0\r\n")                        # magic, then nothing complete
    code, _, err = _cli(capsys, "recover", str(empty), "-o", str(tmp_path / "out"))
    assert code == 2 and "no complete message" in err and not (tmp_path / "out").exists()


def test_a_damaged_mcap_with_its_metadata_points_to_recover(bag, tmp_path, capsys):
    damaged = tmp_path / "cut"
    shutil.copytree(bag, damaged)
    data = (damaged / "lco_run.mcap").read_bytes()
    (damaged / "lco_run.mcap").write_bytes(data[: len(data) // 2])
    for action in ("info", "analyze", "csv"):
        code, _, err = _cli(capsys, action, str(damaged))
        assert code == 2 and len(err.strip().splitlines()) == 1, err
        assert "cannot be read" in err and f"`wing-sim bag recover {damaged}`" in err


def test_errors_on_a_recorded_bag(bag, tmp_path, capsys):
    code, _, err = _cli(capsys, "csv", str(bag), "-o", str(tmp_path), "--topics", "/nope")
    assert code == 2 and "'/nope' is not in the bag" in err
    code, _, err = _cli(capsys, "rrd", str(bag), "-o", str(tmp_path / "x.rrd"), "--exaggeration", "0")
    assert code == 2 and "--exaggeration" in err
    code, _, err = _cli(capsys, "analyze", str(bag), "--window", "1.5")
    assert code == 2 and "--window" in err
    code, _, err = _cli(capsys, "recover", str(bag), "-o", str(bag))
    assert code == 2 and "exists already" in err



def test_a_node_run_records_its_set_up_and_converts_with_it(tmp_path, spawn_python):
    """wing_sim_node (1 kHz ticks, 36 m/s, free running) recorded by wing_sim_recorder: the bag names the wing
    and mode counts (custom_data), holds an unbroken run of 1 ms stamps, and `bag rrd` without
    --wing draws the 3D wing from the recorded parameters, with the recorded tip values."""
    from wing_sim.bags.tools import bag_custom_data, read_messages, to_rrd

    bag_path = tmp_path / "node_run"
    recorder = spawn_python(["-m", "wing_sim.ros.recorder", "-o", str(bag_path)])
    deadline = time.monotonic() + 30
    while "recording" not in recorder.read_output()[1]:
        assert recorder.poll() is None and time.monotonic() < deadline, recorder.read_output()
        time.sleep(0.05)
    # free running (real_time_factor 0): the node keeps within the recorder's window, so no tick is
    # lost however loaded the machine (at real time a starved recorder loses ticks, counted)
    node = spawn_python(["-m", "wing_sim.ros.node", "--ros-args", "-p", "initial_airspeed:=36.0",
                         "-p", "real_time_factor:=0.0"])
    deadline = time.monotonic() + 180
    while not (bag_path / "node_run.mcap").exists() or (bag_path / "node_run.mcap").stat().st_size < 1_500_000:
        assert node.poll() is None and time.monotonic() < deadline, node.read_output()
        time.sleep(0.05)
    recorder.send_signal(signal.SIGINT)
    assert recorder.wait(20) == 0, recorder.read_output()
    node.send_signal(signal.SIGINT)
    node.wait(20)

    custom = bag_custom_data(bag_path)
    assert custom["wing_sim.param.wing"] == "hale"
    assert (custom["wing_sim.param.bending_modes"], custom["wing_sim.param.torsion_modes"]) == ("5", "5")
    assert custom["wing_sim.param.rate_hz"] == "1000"
    tips = [m for _, _, _, m in read_messages(bag_path, ["/wing_sim/tip_state"])]
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in tips])
    assert stamps.size > 500 and np.all(np.diff(stamps) == 1_000_000)   # every tick, 1 ms apart
    out = to_rrd(bag_path, tmp_path / "node_run.rrd")
    _, deflection = _rrd_scalars(out, "/tip/deflection_m")
    assert np.array_equal(deflection[:, 0], [m.position[0] for m in tips])
    import rerun.chunk as rc

    frames = sum(c.num_rows for c in rc.RrdReader(str(out)).stream().to_chunks() if c.entity_path == "/wing/surface")
    assert abs(frames - 30.0 * (stamps[-1] - stamps[0]) * 1e-9) <= 2


if __name__ == "__main__" and len(sys.argv) > 1 and sys.argv[1] == "publish":
    publish(sys.argv[2])
