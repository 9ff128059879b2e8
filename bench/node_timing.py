"""Pacing benchmark of wing_sim_node: real_time_factor 1 at several rates, next to a bare rclpy timer.

For each rate the node (default model: hale, Wagner, 5+5 modes, nonlinear terms on) runs in this
process for --duration wall seconds with per-tick timing recorded, while two child processes run
at the same time: a bare rclpy timer at the same rate (SingleThreadedExecutor, trivial callback;
the baseline for jitter) and a subscriber of ~/tip_state (so publishing has a remote reader, as
in use). Reported, per rate:
  - achieved tick rate (ticks / wall time) vs nominal; ticks lost: owed by the schedule at the end,
    and behind the wall clock over the whole run (which includes any re-anchor after a stall);
    simulated time = ticks x dt (checked); schedule re-anchors; overrun wake-ups;
  - lag of each tick behind its absolute schedule (tick done - tick due), p50/p99/max;
  - period jitter |interval between successive tick completions - 1/rate|, p50/p99/max;
  - Simulator.step compute time (wall clock, and the stepping thread's CPU time, which leaves out
    preemption by the other processes on the 2 cores) and whole tick time (with publishing) p50/p99;
  - for the bare timer: achieved rate and the same jitter statistics of its callback times, and
    the ratios node lag p99 / bare jitter p99 and node jitter p99 / bare jitter p99;
  - garbage collections during the measured run (gc.callbacks: count and longest pause per
    generation; wing_sim.realtime.collector keeps them out of the ticks);
  - where the longest stalls were: inside Simulator.step off the CPU (wall minus thread CPU time:
    preemption, VM steal), in the rest of the tick (publishing), between ticks (executor wait and
    wake-up); the stepping thread's involuntary context switches and page faults (getrusage), and
    the machine's steal time (/proc/stat) over the run;
  - the stepping thread's and the bare timer's CPU time per wall second (under SCHED_FIFO their
    share of a CPU is what the kernel's real-time limits act on), and the gaps between tick
    completions longer than 40 ms (those limits stop a real-time thread for ~50 ms);
  - the load average (1 min) before and after each run.
--dds-threads normal leaves the node's DDS threads at normal priority (an A/B of that choice).
--turbulence dryden:sigma=1,length=533.4,seed=7 sets the node's turbulence parameters (default off).
Results: bench/results/node_timing.json and .md.
--rerun SINK sets the node's `rerun` parameter (default off); a bare `save` writes the .rrd into the
run's temporary folder (its size is reported).

    .venv/bin/python bench/node_timing.py                       # 60 s at 500 and 1000 Hz
    .venv/bin/python bench/node_timing.py --duration 5 --rates 1000
    .venv/bin/python bench/node_timing.py --rates 1000 --rerun save --output bench/results/node_timing_rerun.json
    .venv/bin/python bench/node_timing.py --rates 1000 --runs 5 --realtime-priority 50   # five runs, one row each
    .venv/bin/python bench/node_timing.py --rates 1000 --turbulence dryden:sigma=1,length=533.4,seed=7
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "bench")]
from machine import stats_ms  # noqa: E402

BARE_TIMER = r"""
import json, sys, time, rclpy
from rclpy.executors import SingleThreadedExecutor
rate, duration, out, priority = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3], int(sys.argv[4])
if priority > 0:
    import os
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
rclpy.init()
node = rclpy.create_node("bare_timer")
stamps = []
node.create_timer(1.0 / rate, lambda: stamps.append(time.monotonic()))
ex = SingleThreadedExecutor(); ex.add_node(node)
t0 = time.monotonic(); end = t0 + duration
while time.monotonic() < end and rclpy.ok():
    ex.spin_once(timeout_sec=0.05)
json.dump({"stamps": stamps, "cpu_s": time.thread_time(), "wall_s": time.monotonic() - t0}, open(out, "w"))
"""

SUBSCRIBER = r"""
import json, sys, time, rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from wing_sim_msgs_py import qos, topics
duration, out = float(sys.argv[1]), sys.argv[2]
rclpy.init()
node = rclpy.create_node("tip_listener")
count = [0]
node.create_subscription(JointState, topics.fully_qualified(topics.TIP_STATE), lambda m: count.__setitem__(0, count[0] + 1),
                         qos.profile("recording"))
ex = SingleThreadedExecutor(); ex.add_node(node)
end = time.monotonic() + duration
while time.monotonic() < end and rclpy.ok():
    ex.spin_once(timeout_sec=0.05)
json.dump({"received": count[0]}, open(out, "w"))
"""


def child_env() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    env["PYTHONPATH"] = str(ROOT)
    return env


def steal_s() -> float:
    """Time the hypervisor ran something else on this VM's CPUs, summed over CPUs (s, /proc/stat)."""
    try:
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


def thread_usage() -> dict:
    """The calling (stepping) thread's context switches and page faults so far."""
    r = resource.getrusage(resource.RUSAGE_THREAD)
    return {"cpu_s": r.ru_utime + r.ru_stime, "involuntary_switches": r.ru_nivcsw, "voluntary_switches": r.ru_nvcsw,
            "major_faults": r.ru_majflt, "minor_faults": r.ru_minflt}


def stall_sources(log, period_s: float) -> dict:
    """Longest off-CPU time inside Simulator.step and inside the whole tick (wall - thread CPU:
    preemption by the kernel, another thread or the hypervisor), longest rest of a tick (publishing:
    tick - step), longest gap between ticks beyond the period (done[i] - done[i-1] - tick[i] -
    period: executor, status, garbage collection, sleep and wake-up), in ms; plus how many ticks
    had each over 1 ms; and `worst_lag`: what the tick with the largest lag was made of."""
    step, cpu, tick, tick_cpu, done = (np.asarray(x) for x in (log.step_s, log.step_cpu_s, log.tick_s, log.tick_cpu_s,
                                                               log.done_s))
    off_cpu = step - cpu
    tick_off_cpu = tick - tick_cpu if tick_cpu.size == tick.size else np.zeros(0)
    publish = tick - step
    gap = np.diff(done) - tick[1:] - period_s if done.size > 1 else np.zeros(0)
    out = {}
    for name, v in (("step_off_cpu", off_cpu), ("tick_off_cpu", tick_off_cpu), ("rest_of_tick", publish),
                    ("between_ticks", gap)):
        out[f"{name}_ms_max"] = round(1e3 * float(v.max()), 3) if v.size else None
        out[f"{name}_over_1ms"] = int((v > 1e-3).sum())
    out["worst_lag"] = worst_lag(log, period_s, gap, tick_off_cpu)
    return out


def worst_lag(log, period_s: float, gap, tick_off_cpu) -> dict:
    """The tick with the largest lag: its lag, and the ticks that led up to it since the last tick
    that was on time (lag < one period): how many, their summed wall time, summed off-CPU time and
    summed gaps between them beyond the period (ms). Lag = what these add up to, so the split says
    whether the stall was our code (wall on the CPU), preemption (off CPU) or the loop between ticks."""
    done, scheduled = np.asarray(log.done_s), np.asarray(log.scheduled_s)
    if done.size == 0:
        return {}
    lag = done - scheduled
    i = int(np.argmax(lag))
    j = i
    while j > 0 and lag[j - 1] >= period_s:
        j -= 1
    tick = np.asarray(log.tick_s)
    span = slice(j, i + 1)
    gaps = gap[max(0, j - 1):i] if gap.size else np.zeros(0)
    return {"lag_ms": round(1e3 * float(lag[i]), 3), "ticks_behind": i - j + 1,
            "tick_wall_ms": round(1e3 * float(tick[span].sum()), 3),
            "tick_off_cpu_ms": round(1e3 * float(tick_off_cpu[span].sum()), 3) if tick_off_cpu.size else None,
            "between_ticks_ms": round(1e3 * float(np.clip(gaps, 0, None).sum()), 3),
            "longest_between_ticks_ms": round(1e3 * float(gaps.max()), 3) if gaps.size else 0.0}


def long_gaps(done_s, threshold_s: float = 0.04) -> dict:
    """Gaps between successive tick completions longer than threshold_s (40 ms: the kernel's ~50 ms
    real-time stops show as such gaps): how many, and the longest (ms)."""
    gaps = np.diff(np.asarray(done_s))
    big = gaps[gaps > threshold_s]
    return {"over_40ms": int(big.size), "max_ms": round(1e3 * float(gaps.max()), 3) if gaps.size else None}


def _turbulence_parameters(text: str | None) -> list:
    """The node parameters of a --turbulence spec (none when off)."""
    from rclpy.parameter import Parameter

    from wing_sim.disturbances.turbulence import parse_turbulence

    if not text:
        return []
    spec = parse_turbulence(text)
    return [Parameter("turbulence_model", value=spec.model), Parameter("turbulence_sigma_mps", value=float(spec.sigma_mps)),
            Parameter("turbulence_length_scale_m", value=float(spec.length_m)),
            Parameter("turbulence_seed", value=int(spec.seed))]


def run_rate(rate_hz: int, duration_s: float, warmup_s: float, priority: int = 0, rerun: str = "off",
             dds_threads: str = "fifo", turbulence: str | None = None) -> dict:
    import rclpy
    from rclpy.parameter import Parameter

    from wing_sim.realtime.collector import GcPauses
    from wing_sim.ros import node as node_module
    from wing_sim.ros.node import WingSimNode

    if dds_threads == "normal":     # the A/B: the node leaves its DDS threads at normal priority
        node_module.set_thread_priority = lambda *args, **kwargs: 0

    tmp = Path(tempfile.mkdtemp(prefix="node_timing_"))
    rrd = tmp / f"node_{rate_hz}.rrd" if rerun == "save" else None
    if rrd is not None:
        rerun = f"save:{rrd}"
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = WingSimNode(context=ctx, record_timing=True, parameter_overrides=[
        Parameter("rate_hz", value=int(rate_hz)), Parameter("real_time_factor", value=1.0),
        Parameter("initial_airspeed", value=36.0),    # above flutter: a limit cycle, the busy case
        Parameter("realtime_priority", value=int(priority)), Parameter("rerun", value=rerun),
        *_turbulence_parameters(turbulence)])
    node.simulator.kick(0.5)
    total = warmup_s + duration_s + 1.0
    children = [subprocess.Popen([sys.executable, "-c", BARE_TIMER, str(rate_hz), str(total), str(tmp / "bare.json"), str(priority)],
                                 env=child_env()),
                subprocess.Popen([sys.executable, "-c", SUBSCRIBER, str(total + 1.0), str(tmp / "sub.json")], env=child_env())]
    try:
        time.sleep(1.0)   # children up and discovered
        end = time.monotonic() + warmup_s
        node.run(until=lambda n: time.monotonic() >= end)
        log = node.timing
        log.clear()
        ticks0, resyncs0, overruns0 = node.ticks, node._pacer.resyncs, node._pacer.overruns
        load0, steal0, usage0 = os.getloadavg()[0], steal_s(), thread_usage()
        start = time.monotonic()
        end = start + duration_s
        with GcPauses() as gc_pauses:
            node.run(until=lambda n: time.monotonic() >= end)
        stop = time.monotonic()
        usage = {k: v - usage0[k] for k, v in thread_usage().items()}
        steal = steal_s() - steal0
        ticks = node.ticks - ticks0
        state = node.simulator.state()
        owed = node._pacer.anchor_tick + int((stop - node._pacer.anchor_wall_s) * rate_hz) - node.ticks
        resyncs, overruns = node._pacer.resyncs - resyncs0, node._pacer.overruns - overruns0
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        for c in children:
            c.wait(total + 10)
    done = np.asarray(log.done_s)
    lag = done - np.asarray(log.scheduled_s)
    period = 1.0 / rate_hz
    jitter = np.abs(np.diff(done) - period)
    bare_out = json.loads((tmp / "bare.json").read_text())
    bare = np.asarray(bare_out["stamps"])
    bare = bare[(bare >= start) & (bare <= stop)]
    bare_jitter = np.abs(np.diff(bare) - period)
    received = json.loads((tmp / "sub.json").read_text())["received"]
    bare_p99 = stats_ms(bare_jitter)["p99"]
    ratio = lambda x: round(x / bare_p99, 2) if bare_p99 else None
    return {
        "rate_hz": rate_hz, "real_time_factor": 1.0, "realtime_priority": int(priority), "duration_s": round(stop - start, 3),
        "ticks": ticks, "achieved_rate_hz": round(ticks / (stop - start), 3),
        "rate_error_percent": round(100.0 * (ticks / (stop - start) - rate_hz) / rate_hz, 4),
        "ticks_owed_at_end": int(owed), "schedule_resyncs": int(resyncs), "overrun_wakeups": int(overruns),
        "ticks_behind_wall_clock": int(round((stop - start) * rate_hz)) - ticks,
        "max_ticks_per_wakeup": int(max(log.batch)) if log.batch else 0,
        "sim_time_equals_ticks_x_dt": bool(abs(state.time_s - node.ticks * period) < 1e-9 * max(1.0, state.time_s)),
        "lag_ms": stats_ms(lag), "period_jitter_ms": stats_ms(jitter),
        "step_compute_ms": stats_ms(log.step_s), "step_cpu_ms": stats_ms(log.step_cpu_s),
        "tick_total_ms": stats_ms(log.tick_s),
        "bare_timer": {"callbacks": int(bare.size), "achieved_rate_hz": round((bare.size - 1) / (bare[-1] - bare[0]), 3) if bare.size > 1 else None,
                       "period_jitter_ms": stats_ms(bare_jitter)},
        "lag_p99_over_bare_jitter_p99": ratio(stats_ms(lag)["p99"]),
        "jitter_p99_over_bare_jitter_p99": ratio(stats_ms(jitter)["p99"]),
        "gc_pauses": gc_pauses.as_dict(), "stalls": stall_sources(log, period),
        "stepping_thread": usage, "stepping_thread_cpu_share": round(usage["cpu_s"] / (stop - start), 3),
        "bare_timer_cpu_share": round(bare_out["cpu_s"] / bare_out["wall_s"], 3), "dds_threads": dds_threads,
        "long_gaps": long_gaps(done), "steal_ms_all_cpus": round(1e3 * steal, 1),
        "load_1min_before": round(load0, 2), "load_1min_after": round(os.getloadavg()[0], 2),
        "tip_state_received_by_subscriber": received,
        "turbulence": turbulence or "off", "rerun": rerun, "rrd_bytes": rrd.stat().st_size if rrd is not None and rrd.exists() else None,
    }


def markdown(results: list[dict], meta: dict) -> str:
    lines = [f"# wing_sim_node pacing ({meta['date']}, {meta['machine']})", "",
             f"Command: `{meta['command']}`; load average at the end {tuple(round(x, 2) for x in meta['load_average_at_end'])}; "
             f"realtime_priority {meta['realtime_priority']}; rerun {meta.get('rerun', 'off')}; "
             f"turbulence {meta.get('turbulence', 'off')}; model: hale, Wagner, 5+5 modes, nonlinear, at 36 m/s (LCO); "
             "one remote subscriber of ~/tip_state; a bare rclpy timer at the same rate in another process.", "",
             "| rate Hz | achieved Hz | error % | ticks owed at end | ticks behind wall | resyncs | overrun wake-ups | max ticks/wake | "
             "lag p50/p99/max ms | jitter p50/p99/max ms | step p50/p99 ms | step CPU p50/p99 ms | tick p50/p99 ms | bare timer Hz | "
             "bare jitter p50/p99/max ms |",
             "|" + "---|" * 15]
    f = lambda s: f"{s['p50']:.3f} / {s['p99']:.3f} / {s['max']:.3f}"
    g = lambda s: f"{s['p50']:.3f} / {s['p99']:.3f}"
    for r in results:
        b = r["bare_timer"]
        lines.append(f"| {r['rate_hz']} | {r['achieved_rate_hz']:.2f} | {r['rate_error_percent']:+.3f} | {r['ticks_owed_at_end']} | {r['ticks_behind_wall_clock']} | "
                     f"{r['schedule_resyncs']} | {r['overrun_wakeups']} | {r['max_ticks_per_wakeup']} | {f(r['lag_ms'])} | "
                     f"{f(r['period_jitter_ms'])} | {g(r['step_compute_ms'])} | {g(r['step_cpu_ms'])} | {g(r['tick_total_ms'])} | "
                     f"{b['achieved_rate_hz']:.2f} | {f(b['period_jitter_ms'])} |")
    lines += ["", "Per run: load (1 min) before -> after; node lag p99 and jitter p99 over the bare timer's jitter p99; "
              "garbage collections in the measured run (count, longest pause); the longest stall of each kind "
              "(ms, and ticks over 1 ms): off the CPU inside Simulator.step, in the rest of the tick (publishing), "
              "between ticks; the stepping thread's involuntary context switches; steal time of the VM (all CPUs); "
              "the stepping thread's and the bare timer's CPU time per wall second (their share of one CPU); "
              "gaps between tick completions over 40 ms (the kernel's ~50 ms real-time stops); the DDS threads' scheduling; "
              "the longest off-CPU time inside one tick (wall - thread CPU: preempted); the tick with the largest lag, "
              "split into the ticks behind schedule since the last one on time: their wall time, the part of it off the "
              "CPU, and the time between them beyond the period (executor, status, collection, wake-up).", "",
              "| run | rate Hz | load before -> after | lag p99 / bare p99 | jitter p99 / bare p99 | GC gen0/1/2 count | "
              "GC max pause ms | step off-CPU max ms (n>1ms) | rest of tick max ms (n>1ms) | between ticks max ms (n>1ms) | "
              "involuntary switches | steal ms | stepping CPU share | bare timer CPU share | gaps > 40 ms (max ms) | DDS threads | "
              "tick off-CPU max ms (n>1ms) | worst lag ms = ticks behind: wall / off-CPU / between ticks ms |",
              "|" + "---|" * 18]
    for i, r in enumerate(results, 1):
        if "gc_pauses" not in r:
            continue
        gcp, st = r["gc_pauses"], r["stalls"]
        counts = "/".join(str(gcp[f"gen{g}"]["collections"]) for g in range(3))
        pause = max(gcp[f"gen{g}"]["max_ms"] for g in range(3))
        lines.append(f"| {i} | {r['rate_hz']} | {r['load_1min_before']} -> {r['load_1min_after']} | "
                     f"{r['lag_p99_over_bare_jitter_p99']} | {r['jitter_p99_over_bare_jitter_p99']} | {counts} | {pause:.3f} | "
                     f"{st['step_off_cpu_ms_max']} ({st['step_off_cpu_over_1ms']}) | {st['rest_of_tick_ms_max']} "
                     f"({st['rest_of_tick_over_1ms']}) | {st['between_ticks_ms_max']} ({st['between_ticks_over_1ms']}) | "
                     f"{r['stepping_thread']['involuntary_switches']} | {r['steal_ms_all_cpus']} | "
                     f"{r.get('stepping_thread_cpu_share')} | {r.get('bare_timer_cpu_share')} | "
                     f"{r.get('long_gaps', {}).get('over_40ms')} ({r.get('long_gaps', {}).get('max_ms')}) | {r.get('dds_threads')} | "
                     f"{st.get('tick_off_cpu_ms_max')} ({st.get('tick_off_cpu_over_1ms')}) | {_worst(st.get('worst_lag') or {})} |")
    return "\n".join(lines) + "\n"


def _worst(w: dict) -> str:
    if not w:
        return ""
    return (f"{w['lag_ms']} = {w['ticks_behind']}: {w['tick_wall_ms']} / {w['tick_off_cpu_ms']} / "
            f"{w['between_ticks_ms']} (longest {w['longest_between_ticks_ms']})")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=60.0, help="wall seconds measured per rate (default 60)")
    parser.add_argument("--warmup", type=float, default=2.0, help="wall seconds run before measuring (default 2)")
    parser.add_argument("--rates", type=int, nargs="+", default=[500, 1000], help="rates in Hz (default 500 1000)")
    parser.add_argument("--realtime-priority", type=int, default=0, metavar="N",
                        help="SCHED_FIFO priority for the node's stepping thread and the bare timer (root; default 0 = normal)")
    parser.add_argument("--rerun", default="off", metavar="SINK",
                        help="the node's rerun parameter (default off; a bare `save` = an .rrd in the run's temp folder)")
    parser.add_argument("--runs", type=int, default=1, help="runs per rate, one result row each (default 1)")
    parser.add_argument("--dds-threads", choices=("fifo", "normal"), default="fifo",
                        help="with a priority: the node's DDS threads under SCHED_FIFO one level lower (fifo, "
                             "what the node does) or left at normal priority (normal, for an A/B)")
    parser.add_argument("--turbulence", default=None, metavar="dryden|von_karman:sigma=M/S,length=M,seed=N",
                        help="the node's turbulence parameters (default off)")
    parser.add_argument("--output", default=None,
                        help="results file (default bench/results/node_timing.json, node_timing_rt.json with a priority)")
    args = parser.parse_args(argv)
    if args.turbulence:
        from wing_sim.disturbances.turbulence import parse_turbulence

        try:
            parse_turbulence(args.turbulence)
        except ValueError as exc:
            parser.error(str(exc))
    os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 101 + 1))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("CI", "1")   # no rerun analytics
    out = Path(args.output or ROOT / "bench" / "results" / ("node_timing_rt.json" if args.realtime_priority else "node_timing.json"))
    out.parent.mkdir(parents=True, exist_ok=True)
    results = []
    for rate in args.rates:
        for _ in range(args.runs):
            r = run_rate(rate, args.duration, args.warmup, args.realtime_priority, args.rerun, args.dds_threads,
                         args.turbulence)
            print(json.dumps(r), flush=True)
            results.append(r)
            meta = {"date": time.strftime("%Y-%m-%d %H:%M"),
                    "machine": f"{platform.node()} {os.cpu_count()} CPU, Python {platform.python_version()}",
                    "command": "bench/node_timing.py " + " ".join(argv if argv is not None else sys.argv[1:]),
                    "load_average_at_end": os.getloadavg(), "realtime_priority": args.realtime_priority, "rerun": args.rerun,
                    "turbulence": args.turbulence or "off"}
            out.write_text(json.dumps({"meta": meta, "results": results}, indent=2) + "\n")   # after every run
            out.with_suffix(".md").write_text(markdown(results, meta))
    print(markdown(results, meta))
    return 0


if __name__ == "__main__":
    sys.exit(main())
