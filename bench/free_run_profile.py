"""Where the free-running demo's time goes: one `make run` demo (wing_sim.ros.demo, 60 s simulated)
from TREE, with the CPU seconds of each process (driver, node, recorder) and of each of their
threads per simulated second, between the demo's t = 10 s and t = 50 s progress lines (so start-up
and the summary's analyses are left out), read from /proc (with each thread's time runnable but
waiting for a CPU, /proc/.../schedstat); with --pyspy also py-spy
(`record --idle --threads --nonblocking -s`, raw stacks) of all three over that window. py-spy
slows the run: take CPU figures from a run without it, proportions from a run with it.

    ROS_DOMAIN_ID=152 .venv/bin/python bench/free_run_profile.py . /tmp/prof [--pyspy] [--env K=V ...]
Writes OUTDIR/profile.json (and OUTDIR/pyspy.txt); bench/results/free_run_profile.md summarises runs.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

p = argparse.ArgumentParser()
p.add_argument("tree")
p.add_argument("out")
p.add_argument("--pyspy", action="store_true")
p.add_argument("--native", action="store_true")
p.add_argument("--env", nargs="*", default=[])
p.add_argument("--duration", type=float, default=60.0)
p.add_argument("--t0", type=float, default=10.0)
p.add_argument("--t1", type=float, default=50.0)
a = p.parse_args()
tree, out = Path(a.tree).resolve(), Path(a.out).resolve()
out.mkdir(parents=True, exist_ok=True)
if not os.environ.get("ROS_DOMAIN_ID"):
    raise SystemExit("free_run_profile: set ROS_DOMAIN_ID (a domain of your own)")
env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONPATH": str(tree)}
for kv in a.env:
    k, v = kv.split("=", 1)
    env[k] = v
py = sys.executable
demo = subprocess.Popen([py, "-u", "-m", "wing_sim.ros.demo", "--duration", str(a.duration), "--out", str(out / "demo")],
                        cwd=tree, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
lines = []
marks = {}
ev = {k: threading.Event() for k in ("t0", "t1")}


def reader():
    for line in demo.stdout:
        now = time.monotonic()
        lines.append((now, line.rstrip()))
        m = re.search(r"demo: t =\s*([\d.]+) s", line)
        if m:
            t = float(m.group(1))
            for key, target in (("t0", a.t0), ("t1", a.t1)):
                if key not in marks and t >= target:
                    marks[key] = (now, t)
                    ev[key].set()


threading.Thread(target=reader, daemon=True).start()


_TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")


def _cpu_s(stat_path: str) -> tuple[str, float, float]:
    """(comm, user s, system s) from a /proc stat file."""
    text = Path(stat_path).read_text()
    comm = text[text.index("(") + 1:text.rindex(")")]
    fields = text[text.rindex(")") + 2:].split()
    return comm, int(fields[11]) * _TICK_S, int(fields[12]) * _TICK_S


def procs() -> dict[str, int]:
    """{demo, node, recorder: pid} (the node and the recorder are the demo's children)."""
    d = {"demo": demo.pid}
    children = Path(f"/proc/{demo.pid}/task/{demo.pid}/children").read_text().split()
    for pid in map(int, children):
        cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        if "wing_sim.ros.node" in cmd:
            d["node"] = pid
        elif "wing_sim.ros.recorder" in cmd:
            d["recorder"] = pid
    return d


def sample(d):
    cpu_line = Path("/proc/stat").read_text().split("\n", 1)[0].split()
    s = {"wall": time.monotonic(), "steal": int(cpu_line[8]) * _TICK_S}   # CPU time the hypervisor took
    for name, pid in d.items():
        _, user, system = _cpu_s(f"/proc/{pid}/stat")
        threads = {}
        for task in Path(f"/proc/{pid}/task").iterdir():
            try:
                comm, tu, ts = _cpu_s(str(task / "stat"))
            except OSError:
                continue
            try:   # schedstat: ns on a CPU, ns runnable but waiting for one (run queue), time slices
                wait_ns = int((task / "schedstat").read_text().split()[1])
            except (OSError, ValueError, IndexError):
                wait_ns = 0
            threads[int(task.name)] = (comm, tu + ts, wait_ns * 1e-9)
        s[name] = {"cpu": user + system, "user": user, "sys": system, "threads": threads}
    return s


ev["t0"].wait(600)
d = procs()
s0 = sample(d)
spy = None
if a.pyspy:
    cmd = [str(Path(sys.executable).parent / "py-spy"), "record", "--pid", str(demo.pid), "-s", "--idle", "--threads",
           "--nonblocking", "-r", "100", "-f", "raw", "-o", str(out / "pyspy.txt"), "-d", "600"]
    if a.native:
        cmd.append("--native")
    spy = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
ev["t1"].wait(600)
s1 = sample(d)
if spy is not None:
    spy.send_signal(2)
    spy.wait(60)
demo.wait(900)
sim = marks["t1"][1] - marks["t0"][1]
wall = s1["wall"] - s0["wall"]
res = {"tree": str(tree), "sim_s": sim, "wall_s": wall, "rtf_window": sim / wall, "load": os.getloadavg(),
       "env": a.env, "pyspy": a.pyspy, "steal_cpus": round((s1["steal"] - s0["steal"]) / wall, 3), "procs": {}}
for name in d:
    cpu = s1[name]["cpu"] - s0[name]["cpu"]
    th, waits = {}, {}
    for tid, (comm, t1, w1) in s1[name]["threads"].items():
        _, t0, w0 = s0[name]["threads"].get(tid, (comm, 0.0, 0.0))
        key = f"{comm}:{tid}"
        if t1 - t0 > 0.05:
            th[key] = round((t1 - t0) / sim, 4)
            waits[key] = round((w1 - w0) / sim, 4)
    res["procs"][name] = {"pid": d[name], "cpu_s_per_sim_s": round(cpu / sim, 4),
                          "user_per_sim_s": round((s1[name]["user"] - s0[name]["user"]) / sim, 4),
                          "sys_per_sim_s": round((s1[name]["sys"] - s0[name]["sys"]) / sim, 4),
                          "us_per_tick": round(cpu / sim * 1000, 1), "threads_cpu_s_per_sim_s": th,
                          "threads_run_queue_wait_s_per_sim_s": waits}
try:
    res["summary"] = json.loads((out / "demo" / "summary.json").read_text())
except Exception as exc:
    res["summary_error"] = str(exc)
(out / "profile.json").write_text(json.dumps(res, indent=1, default=str))
(out / "demo_stdout.txt").write_text("\n".join(f"{t:.3f} {l}" for t, l in lines))
print(json.dumps({k: v for k, v in res.items() if k != "summary"}, indent=1, default=str))
s = res.get("summary", {})
print("wall_time_s", s.get("wall_time_s"), "bag", s.get("bag_tip_state"), "exit", s.get("exit_codes"))
