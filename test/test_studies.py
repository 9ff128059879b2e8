"""Studies on dask (wing_sim.studies, `wing-sim sweep`, `wing-sim flutter-map`): specs, failures, identical
records serial / LocalCluster / remote scheduler, a worker killed mid-study, Ctrl-C. Short runs, small models."""
import json
import math
import os
import pty
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from wing_sim.cli.main import main
from wing_sim.studies.runner import run_study
from wing_sim.studies.runs import simulate_run
from wing_sim.studies.specs import expand_grid, parse_values, simulate_base
from wing_sim.studies.table import table_rows, write_table

BIN = Path(sys.executable).parent
TIMING_COLUMNS = ("run_wall_s", "worker")  # the only columns that may differ between two executions


def short_specs(speeds, **options):
    base = simulate_base("hale", bending_modes=2, torsion_modes=2, duration_s=3.0, **options)
    return expand_grid(base, [("airspeed_mps", list(speeds))])


def deterministic(path) -> list[dict]:
    rows = pq.read_table(path).to_pylist()
    return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in rows]


def test_vary_values_grid_order_and_bad_keys(capsys):
    assert parse_values("1e5:4e6:8", "--vary x") == pytest.approx(np.linspace(1e5, 4e6, 8).tolist())
    assert parse_values("1,2.5", "--vary x") == [1.0, 2.5]
    specs = expand_grid(simulate_base("hale"), [("gj_n_m2", [1e4, 2e4]), ("airspeed_mps", [30.0, 31.0, 32.0])])
    assert [(s["wing"]["gj_n_m2"], s["airspeed_mps"]) for s in specs] == [
        (1e4, 30.0), (1e4, 31.0), (1e4, 32.0), (2e4, 30.0), (2e4, 31.0), (2e4, 32.0)]  # first axis slowest
    for argv, message in [
        (["sweep", "--vary", "ei_chord=1:2:3"], "--vary: unknown key 'ei_chord' (wing-file keys: semi_span_m"),
        (["sweep", "--vary", "gj_n_m2=1:2"], "--vary gj_n_m2: expected START:STOP:N"),
        (["sweep", "--vary", "bending_modes=1.5,2"], "--vary bending_modes: expected integers"),
        (["sweep", "--vary", "states=2:4:2"], "--vary states: an option of --aero peters2d, not of wagner"),
        (["flutter-map", "--vary", "kick_tip_velocity_mps=0:1:2"], "--vary: unknown key 'kick_tip_velocity_mps'"),
        (["flutter-map", "--vary", "gj_n_m2=1e4:2e4:2", "--vary", "gj_n_m2=1,2"], "--vary gj_n_m2: given twice"),
        (["sweep", "--scheduler", "localhost:8786"], "--scheduler: expected tcp://HOST:PORT or 'serial'"),
    ]:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err


def test_failed_runs_are_recorded_and_the_study_goes_on(tmp_path):
    specs = short_specs([30.0, 45.0, 30.0])
    specs[2]["wing"]["gj_n_m2"] = -1.0  # invalid parameter: that run fails, the others go on
    result = run_study(simulate_run, specs, scheduler="serial")
    ok, diverged, invalid = result.records
    assert [r["index"] for r in result.records] == [0, 1, 2]
    assert ok["status"] == "ok" and ok["decayed"] and ok["reason"] == ""
    assert diverged["status"] == "failed" and "validity limit" in diverged["reason"] and diverged["final_time_s"] < 3.0
    assert invalid["status"] == "failed" and invalid["reason"].startswith("WingFileError: gj_n_m2")
    csv_path, parquet_path = write_table(table_rows(specs, result.records, result.timings), tmp_path / "t")
    rows = pq.read_table(parquet_path).to_pylist()
    assert [r["status"] for r in rows] == ["ok", "failed", "failed"]
    assert [r["airspeed_mps"] for r in rows] == [30.0, 45.0, 30.0] and rows[2]["gj_n_m2"] == -1.0
    assert json.loads(rows[1]["spec_json"]) == json.loads(json.dumps(specs[1]))  # the whole spec, re-runnable
    assert csv_path.read_text().splitlines()[0].startswith("index,status,reason,wing,")


def test_sweep_cli_goes_on_past_a_run_that_raised(capsys, tmp_path):
    out = json.loads(_run(capsys, "sweep", "--speeds", "30", "--modes", "1", "1", "--duration", "2", "--vary",
                          "gj_n_m2=-1,1e4", "--scheduler", "serial", "--json", "--plot", str(tmp_path / "s.png")))
    assert out["speeds_mps"] == [30.0, 30.0] and out["gj_n_m2"] == [-1.0, 1e4] and out["runs"] == 2
    assert out["status"] == ["failed", "ok"] and out["reason"][0] == "WingFileError: gj_n_m2: must be positive, got -1.0"
    assert out["rms_tip_twist_deg"][0] is None and out["decayed"][1] is True


def test_serial_and_local_cluster_give_identical_records(tmp_path):
    specs = short_specs([30.0, 34.0, 36.0, 38.0])
    serial = run_study(simulate_run, specs, scheduler="serial")
    local = run_study(simulate_run, specs, workers=2)
    assert local.where == "local" and local.workers == 2 and local.duplicates == 0
    assert local.records == serial.records  # bit for bit: floats, peak lists, reasons
    assert len({t["worker"] for t in local.timings}) >= 1 and all(t["wall_s"] > 0 for t in local.timings)


def test_flutter_map_matches_the_flutter_command(capsys, tmp_path):
    out = json.loads(_run(capsys, "flutter-map", "--modes", "3", "3", "--speeds", "10:70:2", "--vary",
                          "gj_n_m2=5e3,1e4,2e4", "--vary", "ei_chord_n_m2=1e5,4e6", "--scheduler", "serial",
                          "--json", "--plot", str(tmp_path / "map.png"), "--table", str(tmp_path / "map")))
    speed = np.array(out["flutter_speed_mps"])
    assert speed.shape == (3, 2) and out["runs"] == 6 and not out["failed"]
    assert np.all(np.diff(speed[:, 0]) > 3.0)  # a stiffer wing in torsion flutters faster
    assert speed[:, 0] == pytest.approx(speed[:, 1], abs=2e-3)  # EI chord enters only the nonlinear terms
    wing = tmp_path / "stiff.yaml"  # the independent path: `wing-sim flutter` on a wing file with that GJ
    text = (Path(__file__).parent.parent / "config" / "wings" / "hale.yaml").read_text()
    wing.write_text(re.sub(r"gj_n_m2:\s*\S+", "gj_n_m2: 2.0e4", text))
    single = json.loads(_run(capsys, "flutter", "--wing", str(wing), "--modes", "3", "3", "--speeds", "10:70:2",
                             "--tol", "1e-3", "--json"))
    assert speed[2, 0] == pytest.approx(single["flutter_speed_mps"], abs=2e-3)
    assert (tmp_path / "map.png").read_bytes()[:4] == b"\x89PNG"
    assert pq.read_table(tmp_path / "map.parquet").num_rows == 6


def _run(capsys, *argv) -> str:
    assert main(list(argv)) == 0
    return capsys.readouterr().out


# --- real processes: a dask scheduler, dask workers, the CLI on a terminal ------------------------------
def _default_sigint():
    """In the child: SIGINT back to its default (a suite run can leave it ignored in pytest, and an
    ignored SIGINT is inherited: the Ctrl-C under test would then never arrive)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


class Terminal:
    """A child process with stderr on a pseudo-terminal (so the progress bar shows); reads it in a thread."""

    def __init__(self, argv, **kwargs):
        import fcntl
        import struct
        import termios

        master, slave = pty.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
        self.proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=slave,
                                     preexec_fn=_default_sigint,
                                     start_new_session=True, **kwargs)
        os.close(slave)
        self.text = ""
        self._master = master
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self):
        while True:
            try:
                chunk = os.read(self._master, 4096)
            except OSError:
                break
            if not chunk:
                break
            self.text += chunk.decode(errors="replace")

    def runs_done(self) -> int:
        counts = re.findall(r"(\d+)/\d+ \[", self.text)
        return int(counts[-1]) if counts else 0

    def wait_runs(self, n: int, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while self.runs_done() < n:
            assert self.proc.poll() is None, f"finished early: {self.text[-2000:]}"
            assert time.monotonic() < deadline, f"no progress to {n} runs: {self.text[-2000:]}"
            time.sleep(0.05)

    def finish(self, timeout_s: float) -> tuple[int, str]:
        out, _ = self.proc.communicate(timeout=timeout_s)
        self._thread.join(5)
        os.close(self._master)
        return self.proc.returncode, out.decode()


@pytest.fixture
def dask_cluster(tmp_path):
    """A real `dask scheduler` on 127.0.0.1 (port chosen free by the OS) and two `dask worker` processes
    without nannies (a killed worker stays dead). Yields (address, {name: Popen})."""
    from distributed import Client

    file = tmp_path / "scheduler.json"
    logs = []
    procs = {}

    def start(name, *argv):
        log = open(tmp_path / f"{name}.log", "w")
        logs.append(log)
        procs[name] = subprocess.Popen([str(BIN / "dask"), *argv], stdout=log, stderr=subprocess.STDOUT,
                                       stdin=subprocess.DEVNULL, start_new_session=True)

    try:
        start("scheduler", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
              "--scheduler-file", str(file))
        deadline = time.monotonic() + 60
        while not file.exists() or not file.read_text().strip():
            assert procs["scheduler"].poll() is None and time.monotonic() < deadline, (tmp_path / "scheduler.log").read_text()
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        for name, preload in (("wA", []), ("wB", ["--preload", "wing_sim.studies.warmup"])):  # as docs/studies.md
            start(name, "worker", address, "--name", name, "--nthreads", "1", "--no-nanny", "--host", "127.0.0.1",
                  "--no-dashboard", *preload)
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=120)
        yield address, procs
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
            proc.wait(30)
        for log in logs:
            log.close()


SWEEP_24 = ["sweep", "--speeds", "30:41.5:0.5", "--modes", "2", "2", "--duration", "6"]


def test_remote_scheduler_with_a_worker_killed_gives_the_serial_records(dask_cluster, tmp_path):
    from distributed import Client

    address, procs = dask_cluster
    assert main([*SWEEP_24, "--scheduler", "serial", "--table", str(tmp_path / "serial")]) == 0
    term = Terminal([str(BIN / "wing-sim"), *SWEEP_24, "--scheduler", address, "--table", str(tmp_path / "remote")])
    with Client(address, timeout="30s") as client:
        term.wait_runs(6, timeout_s=240)
        deadline = time.monotonic() + 60
        while True:  # kill wA while it is running a task, so that task has to be re-run on wB
            names = {a: w["name"] for a, w in client.scheduler_info()["workers"].items()}
            busy = {names[a]: keys for a, keys in client.processing().items() if keys and a in names}
            if busy.get("wA") or time.monotonic() > deadline:
                break
            time.sleep(0.02)
        assert busy.get("wA"), "wA never ran a task"
        survivor = next(a for a, n in names.items() if n == "wB")
        procs["wA"].send_signal(signal.SIGKILL)
        procs["wA"].wait(30)
        done_at_kill = term.runs_done()
        rc, _ = term.finish(timeout_s=240)
    assert rc == 0, term.text[-3000:]
    assert done_at_kill < 24
    serial, remote = deterministic(tmp_path / "serial.parquet"), deterministic(tmp_path / "remote.parquet")
    assert [r["index"] for r in remote] == list(range(24))  # none lost, none twice
    assert remote == serial
    workers = {r["index"]: r["worker"] for r in pq.read_table(tmp_path / "remote.parquet").to_pylist()}
    rerun = [int(str(k).rsplit("-", 1)[1]) for k in busy["wA"]]
    assert all(workers[i] == survivor for i in rerun)  # what wA was running when it died was re-run on wB
    assert {workers[i] for i in range(24)} == {survivor, next(a for a, n in names.items() if n == "wA")}


def test_ctrl_c_cancels_closes_the_cluster_and_writes_the_partial_table(tmp_path):
    import psutil

    # 200 s per run (~1 s of CPU each): the Ctrl-C after the second run must land mid-sweep (at 20 s a
    # run the 24 were done at 10 runs/s before the signal came, in a fresh-clone suite run)
    term = Terminal([str(BIN / "wing-sim"), "sweep", "--speeds", "30:41.5:0.5", "--modes", "2", "2", "--duration", "200",
                     "--jobs", "1", "--table", str(tmp_path / "partial")])
    term.wait_runs(2, timeout_s=240)
    children = psutil.Process(term.proc.pid).children(recursive=True)
    assert children  # the LocalCluster's nanny and worker processes
    os.killpg(term.proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole foreground group
    rc, _ = term.finish(timeout_s=120)
    assert rc == 130, term.text[-3000:]
    message = re.search(r"wing-sim sweep: interrupted, (\d+) of 24 runs finished; partial table written to (\S+)\.csv and",
                        term.text)
    assert message, term.text[-3000:]
    rows = pq.read_table(tmp_path / "partial.parquet").to_pylist()
    assert 2 <= len(rows) == int(message.group(1)) < 24
    assert "Traceback" not in term.text  # the workers ignore the SIGINT; the client shuts them down
    time.sleep(1)
    assert not [c for c in children if c.is_running() and c.status() != psutil.STATUS_ZOMBIE]


def test_intervals_cover_known_values():
    """mean_ci and quantile_ci cover the true mean / quantile at about their confidence; exceedance is the
    empirical survival function with Clopper-Pearson bounds (seeded samples of known distributions)."""
    from wing_sim.studies.statistics import exceedance, mean_ci, quantile_ci

    rng = np.random.default_rng(16)
    trials = 400
    mean_hits = 0
    quantile_hits = 0
    for _ in range(trials):
        e = mean_ci(rng.normal(3.0, 2.0, 20))
        mean_hits += e.low <= 3.0 <= e.high
        q = quantile_ci(rng.exponential(1.0, 200), 0.9)
        quantile_hits += q.low <= -math.log(0.1) <= q.high
    assert 0.92 <= mean_hits / trials <= 0.98
    assert 0.93 <= quantile_hits / trials <= 0.995  # order-statistic intervals are conservative
    x = rng.uniform(0.0, 1.0, 1000)
    e = exceedance(x)
    levels, p = np.array(e["level"]), np.array(e["probability"])
    assert p[0] == pytest.approx(0.999) and p[-1] == 0.0 and np.all(np.diff(p) < 0)
    inside = (np.array(e["low"]) <= 1 - levels) & (1 - levels <= np.array(e["high"]))
    assert inside.mean() > 0.9


def test_monte_carlo_in_light_turbulence_is_linear_and_near_the_lyapunov_rms(capsys, tmp_path):
    """Doubling sigma doubles every RMS (same seeds, light turbulence: the linear regime); the mean RMS lies
    near the linear wing's Lyapunov RMS (an independent computation; 8 short runs, a loose bound)."""
    common = ["monte-carlo", "--modes", "2", "2", "--seeds", "8", "--duration", "20", "--settle", "2",
              "--scheduler", "serial", "--json"]
    light = json.loads(_run(capsys, *common, "--turbulence", "dryden:sigma=0.01,length=25,seed=100",
                            "--table", str(tmp_path / "mc"), "--plot", str(tmp_path / "mc.png")))
    double = json.loads(_run(capsys, *common, "--turbulence", "dryden:sigma=0.02,length=25,seed=100"))
    assert light["runs"] == 8 and light["failed"] == 0
    for name, s in light["statistics"].items():
        assert double["statistics"][name]["rms"]["mean"]["value"] / s["rms"]["mean"]["value"] == pytest.approx(2.0, rel=0.01)
        assert s["rms"]["mean"]["value"] == pytest.approx(light["linear_rms"][name], rel=0.35)
        assert s["peak"]["mean"]["low"] < s["peak"]["mean"]["value"] < s["peak"]["mean"]["high"]
    rows = pq.read_table(tmp_path / "mc.parquet").to_pylist()
    assert [r["seed"] for r in rows] == list(range(100, 108))  # seed fixed per run before submission
    assert (tmp_path / "mc.png").read_bytes()[:4] == b"\x89PNG"
