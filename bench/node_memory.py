"""Resident memory of wing_sim_node and wing_sim_recorder over a long run at 1 kHz (issue 7).

The node runs as its own process, as in use (`python -m wing_sim.ros.node --ros-args --params-file
config/wing_sim.yaml`, rate_hz 1000, real_time_factor 1, initial_airspeed 36 m/s, above the linear
flutter speed of hale, kicked once through ~/kick so it settles into its limit cycle), with rerun
streaming every tick to an .rrd (`rerun save:FILE`) and `python -m wing_sim.ros.recorder` recording
every wing topic to a bag; both files go to a temporary folder. This process only watches: a
/diagnostics subscriber and the ~/kick client.

From the kick on, every --interval wall seconds: VmRSS (and VmHWM, RssAnon, threads) of both
processes from /proc/PID/status, their CPU time, the .rrd and bag sizes, and the node's last
diagnostics (ticks, achieved real-time factor, lag, resyncs). Reported: RSS at the kick, after
--warmup s, at the end; growth after warm-up (end minus warm-up sample; issue 7 asks < 5 MB) and a
least-squares slope of RSS over the samples from the warm-up on, MB/min (MB = 10^6 bytes). At the
end the node and then the recorder get SIGINT; their exit codes, the recorder's final message
count and drops, whether the bag closed (metadata.yaml written, MCAP summary present), tip_state
messages missing from the bag, and the LCO amplitude of the last 10 s of the bag are reported.
The node's child processes (a `serve` sink's rerun server; none for `save`) are sampled too (their
VmRSS summed, row "node children"). A saved .rrd gets its footer when the node closes it
(wing_sim.viz.rerun_stream.finish_rrd, a `rerun rrd filter` child): its time and peak RSS are read from
the node's log. The temporary folder is removed unless --keep. --rerun off and --no-recorder leave
one part out (to tell which one holds memory).

    .venv/bin/python bench/node_memory.py                  # 600 s (10 minutes)
    .venv/bin/python bench/node_memory.py --duration 60 --warmup 20
Results: bench/results/node_memory.json and .md.
"""
from __future__ import annotations

import argparse
import ast
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
sys.path[:0] = [str(ROOT), str(BENCH)]

from machine import machine_info  # noqa: E402
from node_timing import child_env  # noqa: E402
from rerun_overhead import _child_cpu_s  # noqa: E402

MB = 1e6
STATUS_FIELDS = ("VmRSS", "VmHWM", "RssAnon", "RssFile", "Threads")


def proc_status(pid: int) -> dict:
    """VmRSS, VmHWM, RssAnon, RssFile (MB) and Threads of a live process, from /proc/PID/status."""
    out = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in STATUS_FIELDS:
            parts = value.split()
            out[key] = int(parts[0]) if key == "Threads" else int(parts[0]) * 1024 / MB   # kB = KiB
    return out


def children_status(pid: int) -> dict:
    """Child processes of pid: count, names, summed VmRSS/VmHWM/RssAnon (MB)."""
    try:
        kids = [int(c) for t in Path(f"/proc/{pid}/task").iterdir()
                for c in (t / "children").read_text().split()]
    except OSError:
        kids = []
    out = {"count": 0, "names": [], "VmRSS": 0.0, "VmHWM": 0.0, "RssAnon": 0.0}
    for kid in kids:
        try:
            st = proc_status(kid)
            name = Path(f"/proc/{kid}/comm").read_text().strip()
        except OSError:
            continue
        out["count"] += 1
        out["names"].append(name)
        for key in ("VmRSS", "VmHWM", "RssAnon"):
            out[key] += st.get(key, 0.0)
    return out


def tree_bytes(path: Path) -> int:
    """Bytes of a file, or of every file under a folder (0 if absent)."""
    if path.is_file():
        return path.stat().st_size
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) if path.exists() else 0


class Probe:
    """This process's view of the graph: the node's last /diagnostics values and its ~/kick service."""

    def __init__(self):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from std_srvs.srv import Trigger

        from wing_sim_msgs_py import conversions, qos, topics

        self._rclpy, self._cv, self._topics = rclpy, conversions, topics
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("node_memory_probe", context=self.context)
        self.diagnostics: dict = {}
        self.diagnostics_received = 0
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, self._on_diagnostics,
                                      qos.profile(topics.DIAGNOSTICS))
        self.kick_client = self.node.create_client(Trigger, topics.fully_qualified(topics.KICK.name))
        self._trigger = Trigger
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _on_diagnostics(self, msg) -> None:
        for rec in self._cv.diagnostics_from_msg(msg):
            if rec.name.endswith(self._topics.DIAGNOSTIC_NAME):
                self.diagnostics = dict(rec.values, level=rec.level, message=rec.message)
                self.diagnostics_received += 1

    def spin_until(self, condition, timeout_s: float, what: str) -> None:
        end = time.monotonic() + timeout_s
        while not condition():
            if time.monotonic() > end:
                raise RuntimeError(f"timed out after {timeout_s} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.05)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            self.executor.spin_once(timeout_sec=min(left, 0.1))

    def tip_state_subscribers(self) -> int:
        return self.node.count_subscribers(self._topics.fully_qualified(self._topics.TIP_STATE.name))

    def kick(self) -> str:
        """Call ~/kick; returns the service's message (RuntimeError if refused)."""
        self.spin_until(self.kick_client.service_is_ready, 30.0, "the ~/kick service")
        future = self.kick_client.call_async(self._trigger.Request())
        self.spin_until(future.done, 10.0, "the ~/kick response")
        if not future.result().success:
            raise RuntimeError(f"~/kick refused: {future.result().message}")
        return future.result().message

    def close(self) -> None:
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


def diagnostics_sample(d: dict) -> dict:
    """The node's diagnostics values this benchmark keeps (floats; None when absent)."""
    keys = ("ticks", "sim_time_s", "real_time_factor", "lag_ms_p99", "lag_ms_max", "step_time_us_p99",
            "schedule_resyncs", "overruns", "airspeed_mps",
            *(f"gc_{what}_gen{g}" for what in ("collections", "pause_ms_max") for g in range(3)))
    out = {}
    for k in keys:
        try:
            out[k] = float(d[k])
        except (KeyError, ValueError):
            out[k] = None
    out["model_valid"] = str(d.get("model_valid", "")).lower() == "true"
    return out


def stop_process(proc: subprocess.Popen, timeout_s: float) -> dict:
    """SIGINT, wait; SIGKILL only if it does not exit in time. Exit code and seconds to exit."""
    if proc.poll() is not None:
        return {"exit_code": proc.returncode, "stop_s": 0.0, "killed": False, "already_exited": True}
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout_s)
        killed = False
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(10)
        killed = True
    return {"exit_code": proc.returncode, "stop_s": round(time.monotonic() - t0, 3), "killed": killed,
            "already_exited": False}


def check_bag(bag: Path, rate_hz: int, tip_topic: str) -> dict:
    """Whether the bag closed (metadata.yaml, MCAP summary), its counts, tip_state messages missing
    between its first and last stamp, and the tip-deflection/twist LCO half peak-to-peak of the
    last 10 s of simulated time."""
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from wing_sim_msgs_py import conversions as cv

    out = {"metadata_yaml": (bag / "metadata.yaml").is_file()}
    mcaps = sorted(bag.glob("*.mcap"))
    summaries = []
    for path in mcaps:
        with path.open("rb") as f:
            summaries.append(make_reader(f).get_summary() is not None)
    out["mcap_files"] = len(mcaps)
    out["mcap_summary_present"] = bool(summaries) and all(summaries)
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        out["messages"] = int(reader.message_count)
        per_topic: dict[str, int] = {}
        for c in reader.connections:
            per_topic[c.topic] = per_topic.get(c.topic, 0) + int(c.msgcount)
        out["messages_per_topic"] = per_topic
        conns = [c for c in reader.connections if c.topic == tip_topic]
        first = next((store.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages(connections=conns)), None)
        tail = [cv.tip_state_from_msg(store.deserialize_cdr(raw, c.msgtype))
                for c, _, raw in reader.messages(connections=conns, start=reader.end_time - int(12e9))]
    if first is None or not tail:
        out["tip_state_missing"] = None
        return out
    t_first = cv.tip_state_from_msg(first).time_s
    t = np.array([r.time_s for r in tail])
    keep = t >= t[-1] - 10.0
    defl = np.array([r.tip_deflection_m for r in tail])[keep]
    twist = np.array([r.tip_twist_rad for r in tail])[keep]
    expected = int(round((t[-1] - t_first) * rate_hz)) + 1
    out.update({"tip_state_first_s": round(t_first, 6), "tip_state_last_s": round(float(t[-1]), 6),
                "tip_state_expected": expected, "tip_state_missing": expected - per_topic.get(tip_topic, 0),
                "lco_last_10s": {"tip_deflection_half_ptp_m": round(float(np.ptp(defl)) / 2, 5),
                                 "tip_deflection_mean_m": round(float(defl.mean()), 5),
                                 "tip_twist_half_ptp_rad": round(float(np.ptp(twist)) / 2, 6)}})
    return out


def fit(samples: list[dict], who: str, warmup_s: float) -> dict:
    """RSS at the kick, after warm-up, at the end (MB); growth after warm-up (MB) and its slope (MB/min)."""
    t = np.array([s["t_s"] for s in samples])
    rss = np.array([s[who]["VmRSS"] for s in samples])
    hwm = max(s[who]["VmHWM"] for s in samples)
    w = int(np.argmin(np.abs(t - warmup_s)))
    after = t >= t[w]
    slope = float(np.polyfit(t[after] / 60.0, rss[after], 1)[0]) if after.sum() >= 2 else float("nan")
    return {"rss_start_mb": round(float(rss[0]), 2), "rss_warmup_mb": round(float(rss[w]), 2),
            "warmup_sample_t_s": round(float(t[w]), 1), "rss_end_mb": round(float(rss[-1]), 2),
            "rss_max_mb": round(float(rss.max()), 2), "hwm_end_mb": round(float(hwm), 2),
            "growth_after_warmup_mb": round(float(rss[-1] - rss[w]), 3),
            "slope_after_warmup_mb_per_min": round(slope, 4)}


def markdown(doc: dict) -> str:
    m, s, b = doc["meta"], doc["summary"], doc["bag"]
    who_all = [w for w in ("node", "recorder", "node children") if w in s]
    lines = [f"# wing_sim_node memory at 1 kHz, rerun `{m['rerun']}`, recorder {'on' if b is not None else 'off'} ({m['date_utc']}, "
             f"{m['cpu_count']} CPU, Python {m['python']}, commit {m.get('git_commit', '?')})", "",
             f"Command: `{m['command']}`. Node: `{' '.join(m['node_command'])}`; recorder: "
             f"`{' '.join(m['recorder_command'] or ['(none)'])}`; kicked once via ~/kick, then sampled every {m['interval_s']} s for "
             f"{m['duration_s']} s. Load average at start {m['load_average_start']}, at end {m['load_average_end']}. "
             "MB = 10^6 bytes; RSS = VmRSS of /proc/PID/status.", "",
             "| process | RSS at kick MB | RSS after warm-up MB (t s) | RSS at end MB | max MB | growth after warm-up MB | "
             f"slope after warm-up MB/min | growth < {m['limit_mb']} MB |", "|" + "---|" * 8]
    for who in who_all:
        f = s[who]
        lines.append(f"| {who} | {f['rss_start_mb']:.2f} | {f['rss_warmup_mb']:.2f} ({f['warmup_sample_t_s']:.0f}) | "
                     f"{f['rss_end_mb']:.2f} | {f['rss_max_mb']:.2f} | {f['growth_after_warmup_mb']:+.3f} | "
                     f"{f['slope_after_warmup_mb_per_min']:+.4f} | {'yes' if f['growth_after_warmup_mb'] < m['limit_mb'] else '**no**'} |")
    d0, d1 = doc["samples"][0]["diagnostics"], doc["samples"][-1]["diagnostics"]
    per_min = lambda v: v / MB / (m['duration_s'] / 60)
    lines += ["",
              f"Files: .rrd {s['rrd_bytes'] / MB:.1f} MB, bag {s['bag_bytes'] / MB:.1f} MB "
              f"({per_min(s['rrd_bytes']):.1f} and {per_min(s['bag_bytes']):.1f} MB per minute). "
              f"rerun rrd verify: {s['rrd_verify'].rstrip('.')}.",
              f"Node over the run: ticks {d0['ticks']:.0f} -> {d1['ticks']:.0f} "
              f"({(d1['ticks'] - d0['ticks']) / (doc['samples'][-1]['t_s'] - doc['samples'][0]['t_s']):.1f} per wall s), "
              f"schedule resyncs {d0['schedule_resyncs']:.0f} -> {d1['schedule_resyncs']:.0f}, model valid at the end "
              f"{d1['model_valid']}; CPU s per wall s: " + ", ".join(f"{w} {s[w + '_cpu_per_wall_s']:.3f}" for w in who_all) + ".",
              "Stop (SIGINT): " + ", ".join(f"{w} exit {doc['stop'][w]['exit_code']} in {doc['stop'][w]['stop_s']} s"
                                            for w in who_all if w in doc["stop"])
              + (f"; recorder: {doc['stop']['recorder_log']}" if b is not None else "."),
              ] + ([] if b is None else [
              f"Bag closed: metadata.yaml {b['metadata_yaml']}, MCAP summary {b['mcap_summary_present']}; {b['messages']} messages; "
              f"tip_state {b['messages_per_topic'].get(doc['meta']['tip_topic'], 0)} of {b.get('tip_state_expected')} expected "
              f"between its first and last stamp ({b.get('tip_state_missing')} missing).",
              f"LCO in the last 10 s of the bag: tip deflection half peak-to-peak {b['lco_last_10s']['tip_deflection_half_ptp_m']} m "
              f"(mean {b['lco_last_10s']['tip_deflection_mean_m']} m), tip twist {b['lco_last_10s']['tip_twist_half_ptp_rad']} rad."
              if b.get("lco_last_10s") else "LCO: no tip_state in the bag."]) + [
              "Node children during the run: " + (", ".join(sorted(set(doc["children_names"]))) or "none") + ". "
              + ("The .rrd was written without footer and got it when the node closed it (a `rerun rrd filter` child of "
                 f"the node): {fin.get('seconds')} s, child peak RSS {fin.get('peak_rss_mb')} MB, {fin.get('bytes', 0) / MB:.1f} MB file."
                 if (fin := doc.get("rrd_finish")) and "seconds" in fin else
                 f"Adding the footer at close: {fin}." if fin else "No footer pass reported by the node.")] + [
              "", "| t s | node RSS MB | node RssAnon MB | node threads | node children RSS MB | recorder RSS MB | .rrd MB | bag MB | "
              "ticks | real-time factor | lag p99 ms (last diag.) | resyncs |", "|" + "---|" * 12]
    for x in doc["samples"]:
        d = x["diagnostics"]
        num = lambda v, fmt: "-" if v is None else format(v, fmt)
        lines.append(f"| {x['t_s']:.0f} | {x['node']['VmRSS']:.2f} | {x['node']['RssAnon']:.2f} | {x['node']['Threads']} | "
                     f"{x['node children']['VmRSS']:.2f} ({x['node children']['count']}) | "
                     f"{x['recorder']['VmRSS'] if 'recorder' in x else float('nan'):.2f} | "
                     f"{x['rrd_bytes'] / MB:.1f} | {x['bag_bytes'] / MB:.1f} | {num(d['ticks'], '.0f')} | "
                     f"{num(d['real_time_factor'], '.4f')} | {num(d['lag_ms_p99'], '.2f')} | {num(d['schedule_resyncs'], '.0f')} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=600.0, help="wall seconds sampled after the kick (default 600)")
    parser.add_argument("--interval", type=float, default=10.0, help="seconds between samples (default 10)")
    parser.add_argument("--warmup", type=float, default=60.0, help="warm-up, s after the kick (default 60)")
    parser.add_argument("--airspeed", type=float, default=36.0, help="initial_airspeed, m/s (default 36, above flutter)")
    parser.add_argument("--realtime-priority", type=int, default=0, metavar="N", help="the node's realtime_priority (default 0)")
    parser.add_argument("--limit", type=float, default=5.0, help="allowed RSS growth after warm-up, MB (default 5)")
    parser.add_argument("--rerun", default="save", metavar="SINK",
                        help="the node's rerun parameter: save (default: an .rrd in the temp folder), off, or any sink")
    parser.add_argument("--no-recorder", action="store_true", help="run without the recorder")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folder (.rrd, bag, logs)")
    parser.add_argument("--output", default=str(BENCH / "results" / "node_memory.json"))
    args = parser.parse_args(argv)
    for name, value in (("duration", args.duration), ("interval", args.interval)):
        if not value > 0:
            parser.error(f"--{name} must be > 0 s, got {value}")
    if not 0 <= args.warmup < args.duration:
        parser.error(f"--warmup must be in [0, duration), got {args.warmup}")
    os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 101 + 1))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("CI", "1")   # no rerun analytics
    from wing_sim.viz.rerun_stream import rerun_executable
    from wing_sim_msgs_py import topics

    tmp = Path(tempfile.mkdtemp(prefix="node_memory_"))
    rrd, bag = tmp / "node.rrd", tmp / "bag"
    rate_hz = 1000
    rrd_sink = f"save:{rrd}" if args.rerun == "save" else args.rerun
    node_cmd = [sys.executable, "-m", "wing_sim.ros.node", "--ros-args", "--params-file", "config/wing_sim.yaml",
                "-p", f"rate_hz:={rate_hz}", "-p", "real_time_factor:=1.0", "-p", f"initial_airspeed:={args.airspeed}",
                "-p", f"realtime_priority:={args.realtime_priority}",
                "-p", f'rerun:="{rrd_sink}"']   # quoted: a bare off would be YAML false
    rec_cmd = None if args.no_recorder else [sys.executable, "-m", "wing_sim.ros.recorder", "-o", str(bag)]
    meta = {**machine_info(), "command": "bench/node_memory.py " + " ".join(argv if argv is not None else sys.argv[1:]),
            "node_command": node_cmd[1:], "recorder_command": rec_cmd[1:] if rec_cmd else None, "duration_s": args.duration,
            "interval_s": args.interval, "warmup_s": args.warmup, "limit_mb": args.limit, "rate_hz": rate_hz,
            "airspeed_mps": args.airspeed, "realtime_priority": args.realtime_priority, "rerun": args.rerun,
            "tip_topic": topics.fully_qualified(topics.TIP_STATE.name),
            "load_average_start": [round(x, 2) for x in os.getloadavg()]}
    env = child_env()
    logs = {name: (tmp / f"{name}.out").open("w") for name in ("node", "recorder")}
    procs: dict[str, subprocess.Popen] = {}
    probe = None
    samples: list[dict] = []
    stop: dict = {}
    try:
        probe = Probe()
        procs["node"] = subprocess.Popen(node_cmd, cwd=ROOT, env=env, stdout=logs["node"], stderr=subprocess.STDOUT)
        probe.spin_until(lambda: probe.diagnostics_received > 0 or procs["node"].poll() is not None, 60.0,
                         "the node's first /diagnostics")
        if procs["node"].poll() is not None:
            raise RuntimeError(f"the node exited with {procs['node'].returncode}: {(tmp / 'node.out').read_text()[-2000:]}")
        meta["node_rss_at_first_diagnostics_mb"] = round(proc_status(procs["node"].pid)["VmRSS"], 2)
        if rec_cmd is not None:
            procs["recorder"] = subprocess.Popen(rec_cmd, cwd=ROOT, env=env, stdout=logs["recorder"], stderr=subprocess.STDOUT)
            probe.spin_until(lambda: probe.tip_state_subscribers() >= 1 or procs["recorder"].poll() is not None, 60.0,
                             "the recorder's ~/tip_state subscription")
        probe.spin_for(2.0)   # matched and the recorder's parameter probe answered
        meta["kick"] = probe.kick()
        t0 = time.monotonic()
        cpu0 = {k: _child_cpu_s(p.pid) for k, p in procs.items()}
        n = int(args.duration // args.interval)
        for k in range(n + 1):
            probe.spin_for(t0 + k * args.interval - time.monotonic())
            for name, p in procs.items():
                if p.poll() is not None:
                    raise RuntimeError(f"the {name} exited with {p.returncode} at t = {time.monotonic() - t0:.0f} s: "
                                       f"{(tmp / f'{name}.out').read_text()[-2000:]}")
            x = {"t_s": round(time.monotonic() - t0, 3),
                 **{name: {**proc_status(p.pid), "cpu_s": _child_cpu_s(p.pid) - cpu0[name]} for name, p in procs.items()},
                 "node children": children_status(procs["node"].pid),
                 "rrd_bytes": tree_bytes(rrd), "bag_bytes": tree_bytes(bag),
                 "diagnostics": diagnostics_sample(probe.diagnostics)}
            samples.append(x)
            print(f"t {x['t_s']:6.0f} s  node RSS {x['node']['VmRSS']:7.2f} MB  recorder RSS {x['recorder']['VmRSS']:7.2f} MB  "
                  f"rrd {x['rrd_bytes'] / MB:6.1f} MB  bag {x['bag_bytes'] / MB:6.1f} MB  ticks {x['diagnostics']['ticks']}  "
                  f"rtf {x['diagnostics']['real_time_factor']}", flush=True)
    except BaseException:
        print(f"bench/node_memory.py: failed; logs kept in {tmp}", file=sys.stderr)
        raise
    finally:
        # the node first, so that the recorder has every message it published
        if "node" in procs:
            stop["node"] = stop_process(procs["node"], 15.0)
        if "recorder" in procs:
            if probe is not None:
                probe.spin_for(1.0)
            stop["recorder"] = stop_process(procs["recorder"], 60.0)
        if probe is not None:
            probe.close()
        for f in logs.values():
            f.close()
    rec_log = (tmp / "recorder.out").read_text()
    wrote = re.findall(r"wing_sim_recorder: wrote .*", rec_log)
    stop["recorder_log"] = None if rec_cmd is None else wrote[-1] if wrote else f"(no final line) {rec_log[-500:]}"
    node_log = (tmp / "node.out").read_text()
    stop["node_log_tail"] = node_log[-1000:]
    finished = re.findall(r"rerun: .* closed: (\{.*\})", node_log)
    rrd_finish = ast.literal_eval(finished[-1]) if finished else None
    try:
        if not rrd.exists():
            raise OSError("no .rrd (rerun not saving)")
        verify = subprocess.run([rerun_executable(), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=600)
        rrd_verify = (verify.stdout + verify.stderr).strip().splitlines()[-1] if verify.returncode == 0 else \
            f"failed ({verify.returncode}): {(verify.stdout + verify.stderr).strip()[-300:]}"
    except (OSError, subprocess.TimeoutExpired) as exc:
        rrd_verify = f"not run: {exc}"
    bag_check = check_bag(bag, rate_hz, meta["tip_topic"]) if rec_cmd is not None else None
    wall = samples[-1]["t_s"] - samples[0]["t_s"]
    summary = {who: fit(samples, who, args.warmup) for who in procs}
    children_names = [n for x in samples for n in x["node children"]["names"]]
    if all(x["node children"]["count"] for x in samples):
        summary["node children"] = fit(samples, "node children", args.warmup)
    summary.update({
               "rrd_bytes": tree_bytes(rrd), "bag_bytes": tree_bytes(bag), "rrd_verify": rrd_verify,
               **{f"{who}_cpu_per_wall_s": round(samples[-1][who]["cpu_s"] / wall, 3) for who in procs}})
    summary["node_growth_ok"] = summary["node"]["growth_after_warmup_mb"] < args.limit
    summary["all_growth_ok"] = all(summary[w]["growth_after_warmup_mb"] < args.limit
                                   for w in ("node", "recorder", "node children") if w in summary)
    meta["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
    doc = {"meta": meta, "summary": summary, "stop": stop, "bag": bag_check, "rrd_finish": rrd_finish,
           "children_names": children_names, "samples": samples}
    if args.keep:
        meta["kept"] = str(tmp)
    else:
        shutil.rmtree(tmp)
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=2, default=float) + "\n")
    text = markdown(doc)
    out.with_suffix(".md").write_text(text)
    print(text)
    return 0 if summary["all_growth_ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
