"""Layering: every module outside `wing_sim.ros` imports without rclpy, rerun, rosbags or mcap.

Each module is imported in a fresh interpreter whose meta-path finder refuses those packages, so a
module-level import of one (direct or through another wing_sim module) fails the test with the
module's name. Function-level imports (e.g. rerun inside a plotting call) are allowed: they run only
when that function is called.
"""
from __future__ import annotations

import json
import pkgutil
import subprocess
import sys

import wing_sim

FORBIDDEN = ("rclpy", "rerun", "rosbags", "mcap", "mcap_ros2")
ROS_PACKAGE = "wing_sim.ros"

_PROBE = r"""
import importlib, importlib.abc, json, sys

FORBIDDEN = set(json.loads(sys.argv[1]))

class Refuse(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in FORBIDDEN:
            raise ImportError(f"{name} is not importable in this test")
        return None

sys.meta_path.insert(0, Refuse())
failed = {}
for module in json.loads(sys.argv[2]):
    try:
        importlib.import_module(module)
    except Exception as exc:
        failed[module] = f"{type(exc).__name__}: {exc}"
print(json.dumps(failed))
"""


def library_modules() -> list[str]:
    """Every module of the wing_sim package except the ROS layer, found by walking the package."""
    names = [wing_sim.__name__]
    for info in pkgutil.walk_packages(wing_sim.__path__, prefix="wing_sim."):
        if info.name == ROS_PACKAGE or info.name.startswith(ROS_PACKAGE + "."):
            continue
        names.append(info.name)
    return sorted(names)


def test_the_walk_finds_every_layer():
    names = library_modules()
    for package in ("structure", "aero", "dynamics", "analysis", "viz", "bags", "realtime", "cli"):
        assert any(n.startswith(f"wing_sim.{package}.") for n in names), package
    assert not any(n.startswith(ROS_PACKAGE) for n in names)


def test_the_probe_refuses_the_forbidden_packages():
    """The probe itself works: a forbidden import fails, an allowed one succeeds."""
    out = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(FORBIDDEN), json.dumps(["rclpy", "json"])],
                         capture_output=True, text=True, check=True)
    failed = json.loads(out.stdout)
    assert set(failed) == {"rclpy"}


def test_every_library_module_imports_without_ros_rerun_or_bag_packages():
    """All library modules in one fresh interpreter with the refusing finder installed first.

    A module that needs a refused package fails, and so does every module importing it: each is
    named with its error.
    """
    out = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(FORBIDDEN), json.dumps(library_modules())],
                         capture_output=True, text=True, check=True)
    problems = json.loads(out.stdout)
    assert not problems, "\n".join(f"{m}: {e}" for m, e in problems.items())
