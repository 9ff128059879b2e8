"""Memory of a process that saves a rerun recording, against the number of chunks written (issue 7).

Offline (no ROS): wing_sim.viz.rerun_stream.WingStream with the `save` sink logs what wing_sim_node
logs, as fast as the CPU allows: log_sim_state-equivalent rows at 1 kHz of simulated time for hale
(5+5 modes; the 3D wing as Mesh3D + LineStrips3D at 30 frames per simulated second), 25
diagnostics at 1 Hz. The node's batcher flushes every SAVE_FLUSH_S of wall time, which at real
time is SAVE_FLUSH_S of simulated time; here `recording.flush()` is called every SAVE_FLUSH_S of
simulated time, so the file gets the node's chunks while --duration simulated seconds take a
fraction of that in wall time.

Two ways of writing the file:
- `footer-in-stream`: rerun 0.41's file sink with write_footer=True (what wing_sim did until the
  footer moved to close): the sink keeps a manifest entry per chunk until the file is closed;
- `footer-at-close` (wing_sim's way now): write_footer=False while logging, then
  rerun_stream.finish_rrd adds the footer in a child `rerun rrd filter` process.

Reported per mode: VmRSS of this process (MB = 10^6 bytes) every --duration/--samples simulated
seconds; growth after the warm-up sample (--warmup simulated s) and after half the run; a
least-squares slope per 1000 chunks; chunks in the file (`rerun rrd stats`); for footer-at-close the
finishing child's time and peak RSS; `rerun rrd verify` of the finished file.

    .venv/bin/python bench/rerun_sink_memory.py                   # 3600 simulated s per mode
    .venv/bin/python bench/rerun_sink_memory.py --duration 600 --modes footer-at-close
Results: bench/results/rerun_sink_memory.json and .md.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
sys.path[:0] = [str(ROOT), str(BENCH)]
os.environ.setdefault("CI", "1")   # no rerun analytics

from machine import machine_info  # noqa: E402

MB = 1e6
MODES = ("footer-in-stream", "footer-at-close")


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024 / MB
    return float("nan")


def chunk_count(path: Path) -> int:
    """num_chunks of `rerun rrd stats` (digit groups separated by thin spaces)."""
    from wing_sim.viz.rerun_stream import rerun_executable

    out = subprocess.run([rerun_executable(), "rrd", "stats", str(path)], capture_output=True, text=True,
                         timeout=600).stdout
    line = next(l for l in out.splitlines() if l.startswith("num_chunks ="))
    return int(re.sub(r"\D", "", line))


def run_mode(mode: str, duration_s: float, n_samples: int, folder: Path) -> dict:
    """Log duration_s simulated seconds the node's way; RSS samples against simulated time."""
    import rerun as rr

    from wing_sim.viz import rerun_stream as rs
    from wing_sim.wing import load_wing

    path = folder / f"{mode}.rrd"
    save = rr.RecordingStream.save
    if mode == "footer-in-stream":   # the file sink as it was: rerun's footer built while logging
        rr.RecordingStream.save = lambda self, p, default_blueprint=None, **kw: save(self, p, default_blueprint)
    try:
        stream = rs.open_sink(f"save:{path}", wing=load_wing("hale"), n_bending=5, n_torsion=5,
                              footer=mode == "footer-at-close")
    finally:
        rr.RecordingStream.save = save
    rate_hz, flush_every = 1000, int(round(rs.SAVE_FLUSH_S * 1000))
    n = int(round(duration_s * rate_hz))
    sample_every = max(1, n // n_samples)
    eta = np.zeros(10)
    diagnostics = {f"value_{k}": float(k) for k in range(25)}
    samples = [{"t_s": 0.0, "rss_mb": round(rss_mb(), 3)}]
    t_wall = time.monotonic()
    for k in range(1, n + 1):
        t = k / rate_hz
        s = np.sin(22.0 * t)
        eta[0], eta[5] = 0.05 * s, 0.12 * np.cos(22.0 * t)
        stream.log_state(t, 0.1 * s, 0.12 * s, eta, airspeed_mps=36.0, flap_rad=(0.0,), root_shear_n=1e3 * s,
                         root_bending_moment_nm=5e3 * s, root_torsion_nm=50.0 * s)
        if k % rate_hz == 0:
            stream.log_diagnostics(t, diagnostics)
        if k % flush_every == 0:
            stream.recording.flush()
        if k % sample_every == 0:
            samples.append({"t_s": round(t, 3), "rss_mb": round(rss_mb(), 3)})
    log_wall = time.monotonic() - t_wall
    rss_before_close = rss_mb()
    stream.close()
    out = {"mode": mode, "simulated_s": duration_s, "log_wall_s": round(log_wall, 1), "samples": samples,
           "rss_before_close_mb": round(rss_before_close, 2), "rss_after_close_mb": round(rss_mb(), 2),
           "finished": stream.finished, "bytes": path.stat().st_size, "chunks": chunk_count(path)}
    verify = subprocess.run([rs.rerun_executable(), "rrd", "verify", str(path)], capture_output=True, text=True,
                            timeout=600)
    out["rrd_verify"] = (verify.stdout + verify.stderr).strip().splitlines()[-1]
    out["rrd_verify_ok"] = verify.returncode == 0
    path.unlink()
    return out


def summarize(run: dict, warmup_s: float) -> dict:
    """Growth after the warm-up and after half the run (MB); slope per 1000 chunks (MB)."""
    t = np.array([s["t_s"] for s in run["samples"]])
    rss = np.array([s["rss_mb"] for s in run["samples"]])
    w = int(np.argmin(np.abs(t - warmup_s)))
    h = int(np.argmin(np.abs(t - t[-1] / 2)))
    chunks_per_s = run["chunks"] / run["simulated_s"]
    after = t >= t[w]
    slope = float(np.polyfit(t[after] * chunks_per_s / 1000.0, rss[after], 1)[0])
    at = lambda s: float(np.interp(s, t, rss))
    return {"rss_start_mb": round(float(rss[0]), 2), "rss_warmup_mb": round(float(rss[w]), 2),
            "warmup_t_s": round(float(t[w]), 1), "rss_end_mb": round(float(rss[-1]), 2),
            "growth_after_warmup_mb": round(float(rss[-1] - rss[w]), 2),
            "growth_second_half_mb": round(float(rss[-1] - rss[h]), 2),
            "growth_first_10min_after_warmup_mb": round(at(min(t[w] + 600.0, t[-1])) - float(rss[w]), 2),
            "chunks_per_simulated_s": round(chunks_per_s, 2),
            "slope_mb_per_1000_chunks": round(slope, 3), "bytes_per_chunk": round(slope * MB / 1000.0)}


def markdown(doc: dict) -> str:
    m = doc["meta"]
    lines = [f"# Memory of a process saving a rerun recording, offline ({m['date_utc']}, {m['cpu_count']} CPU, "
             f"Python {m['python']}, rerun-sdk {m['rerun_sdk']}, commit {m.get('git_commit', '?')})", "",
             f"Command: `{m['command']}`. WingStream `save`, hale 5+5 modes, 1 kHz rows, 3D wing at 30 frames per "
             f"simulated s, 25 diagnostics at 1 Hz, `recording.flush()` every {m['flush_s']} simulated s (the node's "
             f"batcher tick at real time); {m['duration_s']:.0f} simulated s per mode as fast as the CPU allows. "
             f"VmRSS of this process, MB = 10^6 bytes; warm-up {m['warmup_s']:.0f} simulated s.", "",
             "| mode | chunks (per simulated s) | RSS start / after warm-up / end MB | growth after warm-up MB | "
             "growth in the 10 min after warm-up MB | growth in the second half MB | slope MB per 1000 chunks | "
             "finishing: s, child peak RSS MB | file MB | rrd verify |", "|" + "---|" * 10]
    for r in doc["runs"]:
        s, f = r["summary"], r.get("finished") or {}
        fin = "-" if r["mode"] != "footer-at-close" else (
            f"{f['seconds']} s, {f['peak_rss_mb']} MB" if "seconds" in f else f"failed: {f.get('error')}")
        lines.append(f"| {r['mode']} | {r['chunks']} ({s['chunks_per_simulated_s']}) | {s['rss_start_mb']:.1f} / "
                     f"{s['rss_warmup_mb']:.1f} / {s['rss_end_mb']:.1f} | {s['growth_after_warmup_mb']:+.2f} | "
                     f"{s['growth_first_10min_after_warmup_mb']:+.2f} | {s['growth_second_half_mb']:+.2f} | "
                     f"{s['slope_mb_per_1000_chunks']:+.3f} ({s['bytes_per_chunk']} B/chunk) | {fin} | "
                     f"{r['bytes'] / MB:.1f} | {r['rrd_verify'].rstrip('.')} |")
    lines += ["", "RSS (MB) against simulated time (s):", "",
              "| t s | " + " | ".join(r["mode"] for r in doc["runs"]) + " |", "|" + "---|" * (1 + len(doc["runs"]))]
    for i, x in enumerate(doc["runs"][0]["samples"]):
        lines.append(f"| {x['t_s']:.0f} | " + " | ".join(f"{r['samples'][i]['rss_mb']:.2f}" if i < len(r["samples"]) else "-"
                                                      for r in doc["runs"]) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=3600.0, help="simulated seconds per mode (default 3600)")
    parser.add_argument("--samples", type=int, default=36, help="RSS samples per mode (default 36)")
    parser.add_argument("--warmup", type=float, default=60.0, help="warm-up, simulated s (default 60)")
    parser.add_argument("--modes", nargs="+", choices=MODES, default=list(MODES))
    parser.add_argument("--output", default=str(BENCH / "results" / "rerun_sink_memory.json"))
    args = parser.parse_args(argv)
    if not args.duration > args.warmup >= 0:
        parser.error(f"need --duration > --warmup >= 0, got {args.duration} and {args.warmup}")
    import rerun as rr

    from wing_sim.viz.rerun_stream import SAVE_FLUSH_S

    meta = {**machine_info(), "rerun_sdk": rr.__version__, "duration_s": args.duration, "warmup_s": args.warmup,
            "flush_s": SAVE_FLUSH_S, "command": "bench/rerun_sink_memory.py " + " ".join(argv if argv is not None else sys.argv[1:])}
    folder = Path(tempfile.mkdtemp(prefix="rerun_sink_memory_"))
    runs = []
    try:
        for mode in args.modes:
            # each mode in a fresh process, so that one mode's heap does not carry into the next
            res = subprocess.run([sys.executable, __file__, "--child", mode, str(args.duration), str(args.samples),
                                  str(folder)], capture_output=True, text=True, cwd=ROOT)
            if res.returncode != 0:
                raise RuntimeError(f"{mode} failed: {res.stderr[-2000:]}")
            run = json.loads(res.stdout.strip().splitlines()[-1])
            run["summary"] = summarize(run, args.warmup)
            runs.append(run)
            print(f"{mode}: {run['summary']}", flush=True)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    doc = {"meta": meta, "runs": runs}
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=2) + "\n")
    text = markdown(doc)
    out.with_suffix(".md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 6 and sys.argv[1] == "--child":
        print(json.dumps(run_mode(sys.argv[2], float(sys.argv[3]), int(sys.argv[4]), Path(sys.argv[5]))))
        sys.exit(0)
    sys.exit(main())
