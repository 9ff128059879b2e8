"""Screenshot of the rerun web viewer served by wing_sim, rendered by headless Chromium.

Starts wing_sim_node (config/wing_sim.yaml) with rerun:=serve (gRPC + web viewer on 127.0.0.1) at
an airspeed above the flutter speed, kicks it (~/kick) so that a limit cycle builds up, opens the
viewer URL the node logs in headless Chromium (Debian `chromium`; WebGL2 on SwiftShader), waits for
it to render (--wait, default 35 s) and saves a PNG. Chromium is driven over the DevTools protocol
on a pipe (--remote-debugging-pipe): a plain `--screenshot` fires before the viewer has drawn.

    .venv/bin/python tools/screenshot_viewer.py                       # -> docs/rerun_screenshot.png
    .venv/bin/python tools/screenshot_viewer.py --url http://127.0.0.1:9090/?url=... -o shot.png
"""
from __future__ import annotations

import argparse
import base64
import fcntl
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

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


class DevTools:
    """Chrome DevTools protocol over --remote-debugging-pipe (fd 3: commands in, fd 4: replies out;
    messages are JSON terminated by NUL)."""

    def __init__(self, chromium: str, args: list[str]):
        cmd_r, cmd_w = os.pipe()
        out_r, out_w = os.pipe()
        # keep the child's ends above 4 so that dup2 onto 3 and 4 cannot clobber one another
        cmd_r2 = fcntl.fcntl(cmd_r, fcntl.F_DUPFD, 10)
        out_w2 = fcntl.fcntl(out_w, fcntl.F_DUPFD, 10)
        os.close(cmd_r)
        os.close(out_w)

        def child_fds():
            os.dup2(cmd_r2, 3)
            os.dup2(out_w2, 4)

        self.proc = subprocess.Popen([chromium, "--remote-debugging-pipe", *args], pass_fds=(3, 4),
                                     preexec_fn=child_fds, stdin=subprocess.DEVNULL,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(cmd_r2)
        os.close(out_w2)
        self._w = os.fdopen(cmd_w, "wb", buffering=0)
        self._r = os.fdopen(out_r, "rb", buffering=0)
        self._buf = b""
        self._id = 0

    def call(self, method: str, params: dict | None = None, session: str | None = None, timeout_s: float = 60.0):
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        self._w.write(json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            while b"\0" not in self._buf:
                chunk = self._r.read(1 << 16)
                if not chunk:
                    raise RuntimeError(f"chromium closed the DevTools pipe during {method}")
                self._buf += chunk
            raw, self._buf = self._buf.split(b"\0", 1)
            reply = json.loads(raw)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
        raise TimeoutError(method)

    def close(self) -> None:
        try:
            self.call("Browser.close", timeout_s=5)
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def screenshot(url: str, out: Path, wait_s: float, width: int, height: int, chromium: str) -> None:
    profile = tempfile.mkdtemp(prefix="wing_sim_chromium_")
    args = ["--headless=new", "--no-sandbox", "--no-first-run", "--disable-dev-shm-usage", "--hide-scrollbars",
            "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
            f"--window-size={width},{height}", f"--user-data-dir={profile}", "about:blank"]
    tools = DevTools(chromium, args)
    try:
        target = tools.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = tools.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        tools.call("Page.enable", session=session)
        tools.call("Emulation.setDeviceMetricsOverride", {"width": width, "height": height, "deviceScaleFactor": 1,
                                                          "mobile": False}, session=session)
        tools.call("Page.navigate", {"url": url}, session=session)
        time.sleep(wait_s)
        data = tools.call("Page.captureScreenshot", {"format": "png"}, session=session, timeout_s=120)["data"]
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(base64.b64decode(data))
    finally:
        tools.close()
        shutil.rmtree(profile, ignore_errors=True)


def _child_env() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env.setdefault("CI", "1")
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 101 + 1))
    return env


def start_node(airspeed_mps: float, log_path: Path) -> tuple[subprocess.Popen, str]:
    """wing_sim_node with rerun:=serve; returns (process, viewer URL from its log)."""
    log = log_path.open("w+")
    proc = subprocess.Popen(
        [sys.executable, "-m", "wing_sim.ros.node", "--ros-args", "--params-file", str(ROOT / "config" / "wing_sim.yaml"),
         "-p", "rerun:=serve", "-p", f"initial_airspeed:={airspeed_mps}"],
        env=_child_env(), cwd=str(ROOT), stdout=log, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        text = log_path.read_text()
        found = re.search(r"rerun viewer: (\S+)", text)
        if found:
            return proc, found.group(1)
        if proc.poll() is not None:
            raise RuntimeError(f"wing_sim_node exited ({proc.returncode}):\n{text}")
        time.sleep(0.1)
    proc.kill()
    raise RuntimeError("wing_sim_node did not log a rerun viewer URL within 60 s")


def kick(times: int = 1) -> None:
    """Call ~/kick of the wing_sim node (a tip-velocity impulse starts the limit cycle)."""
    import rclpy
    from std_srvs.srv import Trigger

    from wing_sim_msgs_py import topics

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("screenshot_kicker", context=ctx)
    try:
        client = node.create_client(Trigger, topics.fully_qualified(topics.KICK))
        if not client.wait_for_service(timeout_sec=20):
            raise RuntimeError("~/kick service not available")
        from rclpy.executors import SingleThreadedExecutor

        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        for _ in range(times):
            future = client.call_async(Trigger.Request())
            executor.spin_until_future_complete(future, timeout_sec=10)
    finally:
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("-o", "--output", default=str(ROOT / "docs" / "rerun_screenshot.png"))
    parser.add_argument("--url", default=None, help="viewer URL of an already served run (default: start the node)")
    parser.add_argument("--airspeed", type=float, default=36.0, help="node's initial airspeed, m/s (default 36: LCO)")
    parser.add_argument("--wait", type=float, default=35.0, help="seconds to let the viewer load and render (default 35)")
    parser.add_argument("--size", default="1600x1000", help="viewport WIDTHxHEIGHT (default 1600x1000)")
    parser.add_argument("--chromium", default=shutil.which("chromium") or "chromium")
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.size.lower().split("x"))
    os.environ.update({k: v for k, v in _child_env().items() if k in ("CI", "ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")})
    node = None
    tmp = Path(tempfile.mkdtemp(prefix="wing_sim_shot_"))
    try:
        url = args.url
        if url is None:
            node, url = start_node(args.airspeed, tmp / "node.log")
            kick()
            print(f"node running, viewer at {url}", flush=True)
        screenshot(url, Path(args.output), args.wait, width, height, args.chromium)
        print(f"wrote {args.output}")
    finally:
        if node is not None:
            node.send_signal(signal.SIGINT)
            try:
                node.wait(15)
            except subprocess.TimeoutExpired:
                node.kill()
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
