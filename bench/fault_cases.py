"""The eleven failures of issue 12, re-run against a source tree: prints and stores what happened.

    flock /tmp/wing_sim_heavy.lock .venv/bin/python bench/fault_cases.py --tree . --label after
    flock /tmp/wing_sim_heavy.lock .venv/bin/python bench/fault_cases.py --tree /path/to/old/checkout \\
        --python /path/to/old/checkout/.venv/bin/python --label before

Every child (node, recorder, wing-sim, clients) runs `--python` with the tree on PYTHONPATH, so the
same script measures the code before and after. Results: bench/results/fault_cases_<label>.json;
`--table before after` writes bench/results/fault_cases.md from two stored runs. Needs root for
the 20 MB tmpfs of case 1 (skipped otherwise). ROS_DOMAIN_ID from the environment.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "bench" / "results"
NODE = "wing_sim_faults"

# A client run by --python: counts tip_state / commands / diagnostics, calls services and parameters.
CLIENT = r"""
import json, math, sys, time, threading, rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rcl_interfaces.srv import SetParameters
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import SetBool, Trigger
from sensor_msgs.msg import JointState
from diagnostic_msgs.msg import DiagnosticArray
from wing_sim_msgs_py import qos, topics
mode, node_name, out = sys.argv[1], sys.argv[2], sys.argv[3]
arg = sys.argv[4] if len(sys.argv) > 4 else ""
rclpy.init()
n = rclpy.create_node("fault_client")
fq = lambda e: topics.fully_qualified(e, node_name)
got = {"tip": 0, "tip_nan": 0, "air_seen": 0, "flap_seen": 0, "diag": []}
def on_tip(m):
    got["tip"] += 1
    if not all(math.isfinite(x) for x in list(m.position) + list(m.velocity)):
        got["tip_nan"] += 1
def on_diag(m):
    for s in m.status:
        if s.name.startswith(node_name + ":"):
            got["diag"].append({"level": s.level[0], "message": s.message, "values": {kv.key: kv.value for kv in s.values}})
n.create_subscription(JointState, fq(topics.TIP_STATE), on_tip, qos.profile("recording"))
n.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 100)
n.create_subscription(Float64, fq(topics.AIRSPEED), lambda m: got.__setitem__("air_seen", got["air_seen"] + 1), qos.profile("command"))
n.create_subscription(Float64MultiArray, fq(topics.CONTROL_SURFACES), lambda m: got.__setitem__("flap_seen", got["flap_seen"] + 1), qos.profile("command"))
ex = SingleThreadedExecutor(); ex.add_node(n)
stop = [False]
def spin():
    while not stop[0]:
        ex.spin_once(timeout_sec=0.01)
threading.Thread(target=spin, daemon=True).start()
end = time.monotonic() + 60
while got["tip"] == 0 and not got["diag"] and time.monotonic() < end:
    time.sleep(0.05)
result = {"tip_before": got["tip"]}
if mode == "commands":          # 20 Hz per topic for 8 s, a quarter invalid
    air = n.create_publisher(Float64, fq(topics.AIRSPEED), qos.profile("command"))
    flaps = n.create_publisher(Float64MultiArray, fq(topics.CONTROL_SURFACES), qos.profile("command"))
    time.sleep(1.0)
    for i in range(160):
        air.publish(Float64(data=float("nan") if i % 4 == 0 else 20.0))
        flaps.publish(Float64MultiArray(data=[0.1, 0.2] if i % 4 == 1 else [0.01]))
        time.sleep(0.05)
    time.sleep(4.0)
    result["sent_per_topic"] = 160
elif mode == "services":        # 20 bursts of 30; arg: "default" or "deep" client QoS
    kw = {"qos_profile": qos.profile("service")} if arg == "deep" and "service" in qos.PROFILES else {}
    cl = [n.create_client(Trigger, fq(topics.RESET), **kw), n.create_client(SetBool, fq(topics.PAUSE), **kw),
          n.create_client(Trigger, fq(topics.KICK), **kw)]
    for c in cl:
        c.wait_for_service(10.0)
    futures = []
    for b in range(20):
        for i in range(30):
            k = i % 4
            futures.append(cl[0].call_async(Trigger.Request()) if k == 0 else
                           cl[1].call_async(SetBool.Request(data=k == 1)) if k < 3 else cl[2].call_async(Trigger.Request()))
        time.sleep(0.05)
    end = time.monotonic() + 30
    while not all(f.done() for f in futures) and time.monotonic() < end:
        time.sleep(0.05)
    result["answered"] = sum(1 for f in futures if f.done() and f.result() is not None)
    result["sent"] = len(futures)
elif mode in ("set_wing", "set_unknown"):
    c = n.create_client(SetParameters, fq("~/set_parameters"))
    c.wait_for_service(10.0)
    p = Parameter("wing", value=arg) if mode == "set_wing" else Parameter("no_such", value=1)
    t0 = time.monotonic()
    f = c.call_async(SetParameters.Request(parameters=[p.to_parameter_msg()]))
    while not f.done() and time.monotonic() - t0 < 30:
        time.sleep(0.01)
    result["answer_s"] = round(time.monotonic() - t0, 3) if f.done() else None
    result["reason"] = f.result().results[0].reason if f.done() else None
    t1 = got["tip"]; time.sleep(2.0); result["tip_in_2s_after"] = got["tip"] - t1
else:                           # watch for `arg` seconds (mode kick: after a ~/kick)
    if mode == "kick":
        k = n.create_client(Trigger, fq(topics.KICK))
        k.wait_for_service(10.0)
        k.call_async(Trigger.Request())
    time.sleep(float(arg or 5))
result.update(tip=got["tip"], tip_nan=got["tip_nan"], air_seen=got["air_seen"], flap_seen=got["flap_seen"],
              diag_last=got["diag"][-1] if got["diag"] else None, diag_count=len(got["diag"]),
              nan_values=sum(1 for d in got["diag"] for v in d["values"].values() if v.lower() in ("nan", "inf", "-inf")))
stop[0] = True
json.dump(result, open(out, "w"))
import os; os._exit(0)
"""


class Tree:
    def __init__(self, tree: Path, python: str, tmp: Path):
        self.tree, self.python, self.tmp = tree, python, tmp
        env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
        env.update(PYTHONPATH=str(tree), PYTHONUNBUFFERED="1", CI="1")
        self.env = env
        self.params = tmp / "params.yaml"
        import yaml

        params = yaml.safe_load((tree / "config" / "wing_sim.yaml").read_text())["wing_sim"]
        self.params.write_text(yaml.safe_dump({NODE: params}))

    def spawn(self, args, name="p", **kw):
        out, err = open(self.tmp / f"{name}.out", "w+"), open(self.tmp / f"{name}.err", "w+")
        proc = subprocess.Popen([self.python, *args], env=self.env, cwd=str(self.tree), stdout=out, stderr=err,
                                stdin=subprocess.DEVNULL, **kw)
        proc.err_path = Path(err.name)
        return proc

    def node(self, *params, name="node"):
        args = ["-m", "wing_sim.ros.node", "--ros-args", "--params-file", str(self.params), "-r", f"__node:={NODE}"]
        for p in params:
            args += ["-p", p]
        return self.spawn(args, name=name)

    def client(self, mode, arg="", timeout=120):
        out = self.tmp / f"client_{mode}.json"
        out.unlink(missing_ok=True)
        proc = self.spawn(["-c", CLIENT, mode, NODE, str(out), arg], name=f"client_{mode}")
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
        return json.loads(out.read_text()) if out.exists() else {"error": proc.err_path.read_text()[-300:]}

    def cli(self, *args, timeout=30):
        t0 = time.monotonic()
        proc = self.spawn(["-m", "wing_sim.cli.main", *args], name="cli",
                          preexec_fn=lambda: __import__("resource").setrlimit(
                              __import__("resource").RLIMIT_AS, (3 << 30, 3 << 30)))
        try:
            code = proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            code = "timeout"
        err = proc.err_path.read_text()
        return {"code": code, "seconds": round(time.monotonic() - t0, 2), "traceback": "Traceback" in err,
                "last_line": (err.strip().splitlines() or [""])[-1][:200]}


def stop(proc, sig=signal.SIGINT, timeout=10.0):
    """Send `sig`; seconds until exit (None if it did not exit: then SIGKILL)."""
    if proc.poll() is not None:
        return 0.0
    t0 = time.monotonic()
    proc.send_signal(sig)
    try:
        proc.wait(timeout)
        return round(time.monotonic() - t0, 2)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        return None


def wing_file(tree: Path, tmp: Path, name: str, edit) -> str:
    base = (tree / "config" / "wings" / "hale.yaml").read_text()
    path = tmp / name
    path.write_text(edit(base))
    return str(path)


# billion laughs inside `description` (a key every version accepts), its 9^9 leaves the value of semi_span_m
BOMB = "description:\n" + "".join(f"  - &l{i} [{','.join([f'*l{i - 1}'] * 9) if i else ','.join(['lol'] * 9)}]\n"
                                  for i in range(9))


def case1_recorder_full_disk(t: Tree) -> dict:
    disk = t.tmp / "disk"
    disk.mkdir(exist_ok=True)
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=20m", "tmpfs", str(disk)], capture_output=True).returncode:
        return {"skipped": "cannot mount a tmpfs"}
    node = t.node("real_time_factor:=0.0", "shape_rate_hz:=1000.0", "shape_points:=1000")
    try:
        time.sleep(8.0)
        rec = t.spawn(["-m", "wing_sim.ros.recorder", "-o", str(disk / "bag"), "--node-name", NODE], name="rec")
        t0 = time.monotonic()
        try:
            rec.wait(120)
            by_itself = round(time.monotonic() - t0, 1)
        except subprocess.TimeoutExpired:
            by_itself = None
        out = {"exited_by_itself_s": by_itself, "disk_full": subprocess.run(["df", "--output=pcent", str(disk)],
               capture_output=True, text=True).stdout.split()[-1]}
        if by_itself is None:
            out["sigint_s"] = stop(rec, signal.SIGINT)
            if out["sigint_s"] is None:
                out["note"] = "SIGINT ignored for 10 s: SIGKILLed"
        err = rec.err_path.read_text()
        out.update(code=rec.returncode, traceback="Traceback" in err,
                   error_lines=sum(1 for ln in err.splitlines() if "error" in ln.lower()),
                   last_line=(err.strip().splitlines() or [""])[-1][:160], node_alive=node.poll() is None)
        return out
    finally:
        stop(node)
        subprocess.run(["umount", "-l", str(disk)], capture_output=True)


def case2_nan(t: Tree) -> dict:
    wing = wing_file(t.tree, t.tmp, "cg.yaml", lambda b: b.replace("cg_aft_of_ea_semichords: 0.0 ", "cg_aft_of_ea_semichords: 1.0e+6 "))
    node = t.node(f"wing:={wing}", "real_time_factor:=1.0")
    watch = t.client("watch", "6", timeout=90)
    code = node.poll()
    stop(node)
    sim = t.cli("simulate", "--wing", wing, "--speed", "20", "--duration", "0.5", "--json")
    return {"node_exit": code, "tip_received": watch.get("tip"), "tip_with_nan": watch.get("tip_nan"),
            "node_stderr": (node.err_path.read_text().strip().splitlines() or [""])[-1][:160], "simulate": sim}


def case3_commands_behind(t: Tree) -> dict:
    node = t.node("rate_hz:=10000", "real_time_factor:=1.0", "diagnostics_rate_hz:=2.0")
    r = t.client("commands", timeout=120)
    stop(node)
    v = (r.get("diag_last") or {}).get("values", {})
    get = lambda k: int(v.get(k, 0) or 0)
    node_air = get("accepted_airspeed_commands") + sum(get(f"rejected_airspeed_{k}") for k in ("nan", "inf", "negative", "out_of_range"))
    node_flap = get("accepted_flap_commands") + sum(get(f"rejected_flaps_{k}") for k in ("wrong_length", "not_finite"))
    return {"sent_per_topic": r.get("sent_per_topic"), "independent_subscriber": [r.get("air_seen"), r.get("flap_seen")],
            "node_accepted_plus_rejected": [node_air, node_flap],
            "node_dropped": [v.get("dropped_airspeed_commands", "n/a"), v.get("dropped_flap_commands", "n/a")],
            "level": (r.get("diag_last") or {}).get("level"), "message": (r.get("diag_last") or {}).get("message"),
            "real_time_factor": v.get("real_time_factor"), "nan_values": r.get("nan_values")}


def case4_bombs(t: Tree) -> dict:
    bomb = wing_file(t.tree, t.tmp, "bomb.yaml", lambda b: BOMB + b.replace("semi_span_m: 16.0", "semi_span_m: *l8")
                     .replace("description:", "notes:"))
    big = wing_file(t.tree, t.tmp, "big.yaml", lambda b: b + "description: [" + ",".join(["1"] * 25_000_000) + "]\n")
    out = {"simulate_bomb": t.cli("simulate", "--wing", bomb, "--duration", "0.1", timeout=40),
           "simulate_50MB": t.cli("simulate", "--wing", big, "--duration", "0.1", timeout=40)}
    node = t.node("real_time_factor:=1.0")
    r = t.client("set_wing", bomb, timeout=90)
    out["node_set_wing_bomb"] = {"answer_s": r.get("answer_s"), "reason": (r.get("reason") or "")[:160],
                                 "tip_in_2s_after": r.get("tip_in_2s_after")}
    stop(node)
    return out


def case5_rerun(t: Tree) -> dict:
    holder = socket.socket()
    holder.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    holder.bind(("127.0.0.1", 0))
    holder.listen()
    port = holder.getsockname()[1]
    try:
        node = t.node(f"rerun:=serve:{port}:{port + 1}", name="serve")
        try:
            node.wait(40)
            exited = node.returncode
            sigint = None
        except subprocess.TimeoutExpired:
            exited = "running"
            sigint = stop(node, signal.SIGINT, 30.0)
        err = node.err_path.read_text()
        serve = {"exit": exited, "sigint_s": sigint, "logged_viewer_url": "rerun viewer:" in err,
                 "last_line": (err.strip().splitlines() or [""])[-1][:160]}
    finally:
        holder.close()
    missing = t.tmp / "nonexistent" / "dir"
    node = t.node(f"rerun:=save:{missing}/x.rrd", name="save")
    try:
        node.wait(40)
        code = node.returncode
    except subprocess.TimeoutExpired:
        code = "running"
        stop(node)
    return {"serve_port_taken": serve, "save_missing_dir": {"exit": code, "dir_created": missing.exists()}}


def case6_tracebacks(t: Tree) -> dict:
    files = {"int_key": wing_file(t.tree, t.tmp, "intkey.yaml", lambda b: b + "5: 3\n"),
             "huge_int": wing_file(t.tree, t.tmp, "hugeint.yaml", lambda b: b.replace("semi_span_m: 16.0", "semi_span_m: 1" + "0" * 400)),
             "deep_nesting": wing_file(t.tree, t.tmp, "deep.yaml", lambda b: b + "description: " + "[" * 5000 + "]" * 5000 + "\n")}
    out = {k: t.cli("flutter", "--wing", v) for k, v in files.items()}
    node = t.node("real_time_factor:=1.0")
    out["param_int_key_reason"] = (t.client("set_wing", files["int_key"], timeout=90).get("reason") or "")[:160]
    out["param_unknown_reason"] = (t.client("set_unknown", timeout=90).get("reason") or "")[:160]
    stop(node)
    return out


def case7_diagnostics(t: Tree) -> dict:
    node = t.node("rate_hz:=10000", "real_time_factor:=1.0")
    r = t.client("watch", "6", timeout=90)
    stop(node)
    d = r.get("diag_last") or {}
    behind = {"level": d.get("level"), "message": d.get("message"), "real_time_factor": d.get("values", {}).get("real_time_factor")}
    node = t.node("nonlinear_stiffness:=false", "nonlinear_inertia:=false", "initial_airspeed:=45.0",
                  "real_time_factor:=0.0", name="diverge")
    r = t.client("kick", "8", timeout=90)
    stop(node)
    d = r.get("diag_last") or {}
    return {"behind_at_10kHz": behind, "error_state": {"level": d.get("level"), "nan_values_in_all_statuses": r.get("nan_values"),
                                                        "message": (d.get("message") or "")[:100]}}


def case8_absurd(t: Tree) -> dict:
    def flaps(b):
        head = b.split("flaps:")[0]
        return head + "flaps:\n" + "".join("  - {span_start_m: 12.0, span_end_m: 16.0, hinge_semichords: 0.6}\n" for _ in range(500))
    edits = {"span_1e300": lambda b: b.replace("semi_span_m: 16.0", "semi_span_m: 1.0e+300"),
             "span_1e6": lambda b: b.replace("semi_span_m: 16.0", "semi_span_m: 1.0e+6"),
             "500_flaps": flaps, "gj_1e12": lambda b: b.replace("gj_n_m2: 1.0e4", "gj_n_m2: 1.0e+12")}
    return {k: t.cli("simulate", "--wing", wing_file(t.tree, t.tmp, f"{k}.yaml", e), "--speed", "20", "--duration", "1",
                     "--json", timeout=90) for k, e in edits.items()}


def case9_duplicate(t: Tree) -> dict:
    first = t.node("real_time_factor:=1.0", name="first")
    t.client("watch", "1", timeout=90)
    second = t.node("real_time_factor:=1.0", name="second")
    t0 = time.monotonic()
    try:
        second.wait(40)
        out = {"second_exit": second.returncode, "second_exit_after_s": round(time.monotonic() - t0, 1)}
    except subprocess.TimeoutExpired:
        out = {"second_exit": "still running after 40 s"}
    out["second_last_line"] = (second.err_path.read_text().strip().splitlines() or [""])[-1][:200]
    out["first_alive"] = first.poll() is None
    stop(second)
    stop(first)
    return out


def case10_services(t: Tree) -> dict:
    node = t.node("real_time_factor:=1.0")
    default = t.client("services", "default", timeout=120)
    deep = t.client("services", "deep", timeout=120)
    stop(node)
    return {"default_client_qos": f"{default.get('answered')}/{default.get('sent')}",
            "service_qos_client": f"{deep.get('answered')}/{deep.get('sent')}"}


def case11_help(t: Tree) -> dict:
    proc = t.spawn(["-m", "wing_sim.ros.node", "--help"], name="help")
    t0 = time.monotonic()
    try:
        code = proc.wait(30)
        seconds = round(time.monotonic() - t0, 2)
    except subprocess.TimeoutExpired:
        code, seconds = "still running after 30 s (node started)", None
        stop(proc)
    out = Path(str(proc.err_path).replace(".err", ".out")).read_text()
    return {"exit": code, "seconds": seconds, "printed_usage": "usage" in out.lower()}


CASES = [case1_recorder_full_disk, case2_nan, case3_commands_behind, case4_bombs, case5_rerun, case6_tracebacks,
         case7_diagnostics, case8_absurd, case9_duplicate, case10_services, case11_help]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", default=str(ROOT))
    parser.add_argument("--python", default=sys.executable)
    parser.add_argument("--label", default="after")
    parser.add_argument("--only", nargs="*", type=int, help="case numbers (1..11)")
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="fault_cases_"))
    t = Tree(Path(args.tree).resolve(), args.python, tmp)
    path = RESULTS / f"fault_cases_{args.label}.json"
    results = json.loads(path.read_text()) if path.exists() else {}
    results["load_average_start"] = os.getloadavg()
    for i, case in enumerate(CASES, 1):
        if args.only and i not in args.only:
            continue
        t0 = time.monotonic()
        try:
            results[case.__name__] = case(t)
        except Exception as exc:  # noqa: BLE001 - a case that breaks the harness is reported, not fatal
            results[case.__name__] = {"harness_error": f"{type(exc).__name__}: {exc}"}
        print(case.__name__, f"({time.monotonic() - t0:.0f} s):", json.dumps(results[case.__name__]), flush=True)
    results["load_average_end"] = os.getloadavg()
    RESULTS.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=1) + "\n")
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
