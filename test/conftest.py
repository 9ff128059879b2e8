"""Test-session set-up shared by every test file.

- CI=1 (rerun analytics off) and one ROS_DOMAIN_ID per test run (1..101: the caller's choice, e.g.
  `make test`'s, or one from the PID), made exclusive among concurrent runs on this machine by a lock
  file, with discovery kept on this machine, so concurrent runs never see each other's nodes; child
  processes inherit them.
- Fixtures to start a second process with the venv's python and a clean environment (the ROS
  wheels' bootstrap: a child that inherits `_ROS_WHEELS_BOOTSTRAP_COMPLETE` without the ROS library path cannot import rclpy).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest


def _claim_ros_domain(preferred: int) -> tuple[int, object]:
    """A ROS domain id in 1..101 that no other test run on this machine holds: an exclusive lock on
    /tmp/wing_sim_ros_domain_<id>.lock, kept for the whole session, starting from `preferred`."""
    import fcntl
    import tempfile

    for k in range(101):
        domain = (preferred - 1 + k) % 101 + 1
        handle = open(Path(tempfile.gettempdir()) / f"wing_sim_ros_domain_{domain}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        return domain, handle
    return preferred, None


os.environ.setdefault("CI", "1")
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
try:
    _preferred = int(os.environ.get("ROS_DOMAIN_ID", ""))
except ValueError:
    _preferred = os.getpid() % 101 + 1
_DOMAIN, _DOMAIN_LOCK = _claim_ros_domain(_preferred if 1 <= _preferred <= 101 else os.getpid() % 101 + 1)
os.environ["ROS_DOMAIN_ID"] = str(_DOMAIN)

REPO_ROOT = Path(__file__).resolve().parent.parent
VENV_PYTHON = Path(sys.prefix) / "bin" / "python"


def clean_child_env(extra: dict | None = None) -> dict:
    """A copy of this process's environment fit for a child python: the ROS bootstrap guard removed
    (the child re-bootstraps itself), the repository on PYTHONPATH, and `extra` applied on top."""
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO_ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env["PYTHONUNBUFFERED"] = "1"
    env.update(extra or {})
    return env


@pytest.fixture(scope="module")
def hale():
    """The hale wing file (shared by the model tests; a test module may define its own)."""
    from wing_sim.wing import load_wing

    return load_wing("hale")


@pytest.fixture(scope="module")
def linear55(hale):
    """hale, 5 + 5 modes, Wagner, linear."""
    from wing_sim.dynamics.aeroelastic import build_model

    return build_model(hale, 5, 5)


@pytest.fixture
def child_env():
    """Factory: child_env(extra=None) -> environment dict for a child process."""
    return clean_child_env


@pytest.fixture
def spawn_python(tmp_path):
    """Factory: spawn_python(args, env=None, **popen_kwargs) -> Popen running the venv's python with
    `args` (e.g. ['-m', 'wing_sim.ros.node', '--ros-args', ...] or ['-c', code]), stdout/stderr to files
    in tmp_path (read them with `proc.read_output()`). Every process still alive at teardown gets
    SIGINT, then SIGKILL after 5 s."""
    procs = []

    def spawn(args, env=None, **kwargs):
        n = len(procs)
        out = open(tmp_path / f"child{n}.out", "w+")
        err = open(tmp_path / f"child{n}.err", "w+")
        proc = subprocess.Popen([str(VENV_PYTHON), *args], env=clean_child_env(env), cwd=str(REPO_ROOT),
                                stdout=out, stderr=err, stdin=subprocess.DEVNULL, **kwargs)

        def read_output():
            out.flush(), err.flush()
            return (Path(out.name).read_text(), Path(err.name).read_text())

        proc.read_output = read_output
        procs.append((proc, out, err))
        return proc

    yield spawn
    for proc, out, err in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        out.close()
        err.close()


@pytest.fixture
def context():
    """A fresh rclpy context for one test (ROS tests: their own nodes and clients live in it)."""
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)
