"""Cost of rerun streaming in wing_sim_node: the node at its default rate (config/wing_sim.yaml:
1000 Hz, real_time_factor 1; hale, Wagner, 5+5 modes, nonlinear, at 36 m/s so it is in an LCO) with
the `rerun` parameter off, save:FILE and serve, interleaved over --rounds rounds so that the load of
a shared machine hits every sink alike.

Per sink (pooled over rounds): achieved tick rate vs nominal, ticks behind the wall clock, lag of a
tick behind its absolute schedule p50/p99/max, whole tick time (step + publish + rerun) p50/p99,
CPU seconds of this process per wall second (rerun encodes and writes in its own threads), and for
`serve` the CPU of the rerun server child. A second table: the cost of one
WingStream.log_sim_state call alone (no node), mean/p50/p99/max over 20 000 calls at 1 kHz of
simulated time.

    .venv/bin/python bench/rerun_overhead.py                 # 3 rounds x 20 s per sink
    .venv/bin/python bench/rerun_overhead.py --duration 5 --rounds 1
Results: bench/results/rerun_overhead.json and .md.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "bench")]
from machine import stats_ms  # noqa: E402

os.environ.setdefault("CI", "1")   # no rerun analytics


def _child_cpu_s(pid: int) -> float:
    """utime + stime of a live process, s (from /proc)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError):
        return float("nan")


def run_sink(sink: str, duration_s: float, warmup_s: float) -> dict:
    """One run of the node in this process with rerun = sink; per-tick timing of the measured part."""
    import rclpy
    from rclpy.parameter import Parameter

    from wing_sim.ros.node import WingSimNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = WingSimNode(context=ctx, record_timing=True, parameter_overrides=[
        Parameter("real_time_factor", value=1.0), Parameter("initial_airspeed", value=36.0),
        Parameter("rerun", value=sink)])
    rate_hz = node.get_parameter("rate_hz").value
    node.simulator.kick(0.5)
    server = getattr(node._rerun, "_server", None) if node._rerun is not None else None
    try:
        end = time.monotonic() + warmup_s
        node.run(until=lambda n: time.monotonic() >= end)
        log = node.timing
        log.clear()
        ticks0 = node.ticks
        cpu0 = resource.getrusage(resource.RUSAGE_SELF)
        server_cpu0 = _child_cpu_s(server.pid) if server is not None else None
        start = time.monotonic()
        end = start + duration_s
        node.run(until=lambda n: time.monotonic() >= end)
        stop = time.monotonic()
        cpu1 = resource.getrusage(resource.RUSAGE_SELF)
        server_cpu = (_child_cpu_s(server.pid) - server_cpu0) / (stop - start) if server is not None else None
        ticks = node.ticks - ticks0
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    wall = stop - start
    lag = np.asarray(log.done_s) - np.asarray(log.scheduled_s)
    return {"sink": sink.split(":")[0], "rate_hz": rate_hz, "duration_s": wall, "ticks": ticks,
            "ticks_behind_wall_clock": int(round(wall * rate_hz)) - ticks,
            "cpu_per_wall_s": (cpu1.ru_utime + cpu1.ru_stime - cpu0.ru_utime - cpu0.ru_stime) / wall,
            "server_cpu_per_wall_s": server_cpu, "lag_s": lag.tolist(), "tick_s": list(log.tick_s)}


def pooled(runs: list[dict]) -> dict:
    wall = sum(r["duration_s"] for r in runs)
    ticks = sum(r["ticks"] for r in runs)
    rate = runs[0]["rate_hz"]
    server = [r["server_cpu_per_wall_s"] for r in runs if r["server_cpu_per_wall_s"] is not None]
    return {"sink": runs[0]["sink"], "runs": len(runs), "rate_hz": rate, "wall_s": round(wall, 2), "ticks": ticks,
            "achieved_rate_hz": round(ticks / wall, 2),
            "real_time_percent": round(100.0 * ticks / (wall * rate), 2),
            "ticks_behind_wall_clock": sum(r["ticks_behind_wall_clock"] for r in runs),
            "behind_per_run": [r["ticks_behind_wall_clock"] for r in runs],
            "lag_ms": stats_ms(np.concatenate([r["lag_s"] for r in runs])),
            "tick_ms": stats_ms(np.concatenate([r["tick_s"] for r in runs])),
            "cpu_per_wall_s": round(float(np.mean([r["cpu_per_wall_s"] for r in runs])), 3),
            "server_cpu_per_wall_s": round(float(np.mean(server)), 3) if server else None}


def log_call_cost(sink: str, n: int = 20000) -> dict:
    """Microseconds of WingStream.log_sim_state alone (hale geometry, 5+5 modes, one flap)."""
    from types import SimpleNamespace

    from wing_sim.viz import rerun_stream
    from wing_sim.wing import load_wing

    stream = rerun_stream.open_sink(sink, wing=load_wing("hale"), n_bending=5, n_torsion=5)
    cost = np.empty(n)
    rng = np.random.default_rng(0)
    eta = rng.normal(size=10) * 0.01
    for i in range(n):
        st = SimpleNamespace(time_s=1e-3 * i, tip_deflection_m=0.1, tip_twist_rad=0.01, eta=eta, airspeed_mps=36.0,
                             flap_rad=np.zeros(1), root_shear_n=1.0, root_bending_moment_nm=2.0, root_torsion_nm=3.0)
        t0 = time.perf_counter()
        if stream is not None:
            stream.log_sim_state(st)
        cost[i] = time.perf_counter() - t0
    if stream is not None:
        stream.close()
    us = cost * 1e6
    return {"sink": sink.split(":")[0], "calls": n, "mean_us": round(float(us.mean()), 2),
            "p50_us": round(float(np.percentile(us, 50)), 2), "p99_us": round(float(np.percentile(us, 99)), 2),
            "max_us": round(float(us.max()), 1), "per_simulated_s_ms": round(float(us.sum()) / (n * 1e-3) / 1e3, 2)}


def markdown(results: list[dict], calls: list[dict], meta: dict) -> str:
    f = lambda s: f"{s['p50']:.3f} / {s['p99']:.3f} / {s['max']:.1f}"
    lines = [f"# rerun streaming cost in wing_sim_node ({meta['date']}, {meta['machine']})", "",
             f"Command: `{meta['command']}`; load average at start {meta['load_average_start']}, at end "
             f"{meta['load_average_end']}. Node at its default rate (1000 Hz, real_time_factor 1), hale, Wagner, "
             "5+5 modes, nonlinear, 36 m/s (LCO). Sinks interleaved per round.", "",
             "| rerun | runs | wall s | achieved Hz | real time % | ticks behind (per run) | lag p50/p99/max ms | "
             "tick p50/p99/max ms | CPU s per s (node) | CPU s per s (rerun server) |",
             "|" + "---|" * 10]
    for r in results:
        server = "-" if r["server_cpu_per_wall_s"] is None else f"{r['server_cpu_per_wall_s']:.3f}"
        lines.append(f"| {r['sink']} | {r['runs']} | {r['wall_s']:.1f} | {r['achieved_rate_hz']:.1f} | "
                     f"{r['real_time_percent']:.2f} | {r['ticks_behind_wall_clock']} ({', '.join(map(str, r['behind_per_run']))}) | "
                     f"{f(r['lag_ms'])} | {f(r['tick_ms'])} | {r['cpu_per_wall_s']:.3f} | {server} |")
    lines += ["", "WingStream.log_sim_state alone (no node), 1 call per simulated ms:", "",
              "| rerun | calls | mean us | p50 us | p99 us | max us | ms per simulated s |", "|" + "---|" * 7]
    for c in calls:
        lines.append(f"| {c['sink']} | {c['calls']} | {c['mean_us']} | {c['p50_us']} | {c['p99_us']} | {c['max_us']} | "
                     f"{c['per_simulated_s_ms']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=20.0, help="wall seconds measured per run (default 20)")
    parser.add_argument("--warmup", type=float, default=2.0, help="wall seconds before measuring (default 2)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds of (off, save, serve) (default 3)")
    parser.add_argument("--sinks", nargs="+", default=["off", "save", "serve"], choices=["off", "save", "serve"])
    parser.add_argument("--output", default=str(ROOT / "bench" / "results" / "rerun_overhead.json"))
    args = parser.parse_args(argv)
    os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 101 + 1))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    tmp = Path(tempfile.mkdtemp(prefix="rerun_overhead_"))
    meta = {"date": time.strftime("%Y-%m-%d %H:%M"),
            "machine": f"{platform.node()} {os.cpu_count()} CPU, Python {platform.python_version()}",
            "command": "bench/rerun_overhead.py " + " ".join(argv if argv is not None else sys.argv[1:]),
            "load_average_start": [round(x, 2) for x in os.getloadavg()]}

    def spec(kind: str, k: int) -> str:
        if kind == "save":
            return f"save:{tmp / f'run{k}.rrd'}"
        if kind == "serve":
            # the node's `rerun` parameter check accepts only a bare `serve` (ports 9090 web, 9876 gRPC)
            return "serve"
        return "off"

    runs: dict[str, list] = {s: [] for s in args.sinks}
    for k in range(args.rounds):
        for kind in args.sinks:
            r = run_sink(spec(kind, k), args.duration, args.warmup)
            print(json.dumps({key: v for key, v in r.items() if key not in ("lag_s", "tick_s")}), flush=True)
            runs[kind].append(r)
    results = [pooled(runs[s]) for s in args.sinks]
    calls = [log_call_cost(spec(kind, 99)) for kind in args.sinks]
    meta["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"meta": meta, "results": results, "log_call": calls}, indent=2) + "\n")
    text = markdown(results, calls, meta)
    out.with_suffix(".md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
