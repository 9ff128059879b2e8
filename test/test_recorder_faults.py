"""wing_sim_recorder on a disk that fills up (a real 20 MB tmpfs when this process may mount one, else
the equivalent fault: a 20 MB file-size limit, RLIMIT_FSIZE, on the recorder) and on output paths
that cannot be created: it stops by itself, closes what it can, exits non-zero with one line, the
node it records keeps running."""
from __future__ import annotations

import os
import resource
import signal
import subprocess
import time

import pytest
from test_node import NODE_UNDER_TEST, Probe
from test_node_faults import node_command

from wing_sim.bags.tools import recover_bag

LIMIT_BYTES = 20 * 1024 * 1024


def _mount_tmpfs(path, options: str) -> bool:
    if os.geteuid() != 0:
        return False
    path.mkdir(exist_ok=True)
    return subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)],
                          capture_output=True).returncode == 0


def _umount(path) -> None:
    subprocess.run(["umount", "-l", str(path)], capture_output=True)


@pytest.fixture
def small_disk(tmp_path):
    """(directory, preexec_fn): a 20 MB tmpfs, or (fallback) a plain directory plus a 20 MB file-size
    limit applied to the child (writes past it fail with EFBIG, SIGXFSZ ignored)."""
    disk = tmp_path / "disk"
    if _mount_tmpfs(disk, "size=20m"):
        yield disk, None, "tmpfs"
        _umount(disk)
        return
    disk.mkdir(exist_ok=True)

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT_BYTES, LIMIT_BYTES))

    yield disk, limit, "RLIMIT_FSIZE (mounting a tmpfs needs root)"


def test_full_disk_stops_the_recorder_cleanly_and_the_node_goes_on(context, spawn_python, tmp_path, small_disk):
    disk, preexec, kind = small_disk
    node = spawn_python(node_command(tmp_path) + ["-p", "real_time_factor:=0.0", "-p", "shape_rate_hz:=1000.0",
                                    "-p", "shape_points:=1000"])
    probe = Probe(context)
    try:
        assert probe.wait_for(lambda: probe.count("tip") > 0 or node.poll() is not None, 60.0), node.read_output()
        bag = disk / "bag"
        recorder = spawn_python(["-m", "wing_sim.ros.recorder", "-o", str(bag), "--node-name", NODE_UNDER_TEST],
                                preexec_fn=preexec)
        t0 = time.monotonic()
        code = recorder.wait(120)                # stops by itself: no signal sent
        _, err = recorder.read_output()
        lines = [ln for ln in err.splitlines() if ln.startswith("wing_sim_recorder: error:")]
        assert code == 1 and len(lines) == 1, err
        assert "Traceback" not in err and ("No space left on device" in lines[0] or "File too large" in lines[0]), err
        before = probe.count("tip")
        assert probe.wait_for(lambda: probe.count("tip") > before + 100, 20.0)   # the node is unaffected
        assert node.poll() is None
        files = list(bag.glob("*.mcap"))
        assert files and files[0].stat().st_size > 1e6
        if not (bag / "metadata.yaml").exists():                  # left unclosed: recover what was flushed
            report = recover_bag(bag, disk.parent / "recovered")
            recovered = sum(report.messages.values())
        else:
            recovered = -1
        print(f"{kind}: recorder stopped after {time.monotonic() - t0:.1f} s with {lines[0]!r}; "
              f"file {files[0].stat().st_size / 1e6:.1f} MB; recovered messages {recovered}")
        assert recovered != 0
    finally:
        probe.close()


@pytest.mark.parametrize("case", ["file_as_parent", "read_only"])
def test_output_that_cannot_be_created_is_one_line_exit_2(spawn_python, tmp_path, case):
    if case == "file_as_parent":
        (tmp_path / "afile").write_text("x")
        output = tmp_path / "afile" / "bag"
    else:
        ro = tmp_path / "ro"
        if not _mount_tmpfs(ro, "size=1m,ro"):
            pytest.skip("a read-only tmpfs needs root and mount; the file-as-parent case covers the refusal")
        output = ro / "bag"
    try:
        proc = spawn_python(["-m", "wing_sim.ros.recorder", "-o", str(output)])
        code = proc.wait(60)
        _, err = proc.read_output()
        lines = [ln for ln in err.splitlines() if ln.startswith("wing_sim_recorder: error:")]
        assert code == 2 and len(lines) == 1 and "cannot create the bag" in lines[0] and "Traceback" not in err, err
    finally:
        if case == "read_only":
            _umount(tmp_path / "ro")
