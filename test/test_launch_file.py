"""launch/wing_sim.launch.py names only what the installed package has (issue 17).

The launch packages are not installable here, so the file is read with ast, not run: every
Node(package=..., executable=...) must be wing_sim and one of its console scripts; every parameter it
sets must be a node parameter; the default parameter file it builds from FindPackageShare('wing_sim')
must be one that setup.py installs under share/wing_sim, and so must the launch file itself.
"""
from __future__ import annotations

import ast
from importlib.metadata import entry_points
from pathlib import Path

from wing_sim.realtime.parameters import PARAMETER_TABLE

ROOT = Path(__file__).resolve().parent.parent
LAUNCH = ROOT / "launch" / "wing_sim.launch.py"


def _calls(tree: ast.AST, name: str) -> list[ast.Call]:
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", None) == name]


def _keyword(call: ast.Call, key: str):
    return next((k.value for k in call.keywords if k.arg == key), None)


def test_every_node_is_an_installed_executable_of_wing_sim():
    tree = ast.parse(LAUNCH.read_text())
    nodes = _calls(tree, "Node")
    scripts = {e.name for e in entry_points(group="console_scripts") if e.value.startswith("wing_sim.")}
    assert {"wing_sim_node", "wing_sim_recorder"} <= scripts
    named = set()
    for node in nodes:
        assert ast.literal_eval(_keyword(node, "package")) == "wing_sim"
        named.add(ast.literal_eval(_keyword(node, "executable")))
    assert named == {"wing_sim_node", "wing_sim_recorder"} and named <= scripts
    node = next(n for n in nodes if ast.literal_eval(_keyword(n, "executable")) == "wing_sim_node")
    assert ast.literal_eval(_keyword(node, "name")) == "wing_sim"   # the key of config/wing_sim.yaml
    overrides = [d for d in _keyword(node, "parameters").elts if isinstance(d, ast.Dict)]
    keys = {ast.literal_eval(k) for d in overrides for k in d.keys}
    assert keys and keys <= set(PARAMETER_TABLE)


def test_the_files_it_names_are_installed_under_share():
    tree = ast.parse(LAUNCH.read_text())
    share = [c for c in _calls(tree, "PathJoinSubstitution")]
    assert len(share) == 1
    parts = share[0].args[0].elts
    assert ast.literal_eval(parts[0].args[0]) == "wing_sim"              # FindPackageShare("wing_sim")
    relative = Path(*(ast.literal_eval(p) for p in parts[1:]))
    assert relative == Path("config/wing_sim.yaml") and (ROOT / relative).is_file()
    setup = ast.parse((ROOT / "setup.py").read_text())
    data_files = _keyword(_calls(setup, "setup")[0], "data_files")
    targets = {ast.literal_eval(t.elts[0]) if isinstance(t.elts[0], ast.Constant) else ast.unparse(t.elts[0])
               for t in data_files.elts}
    assert "f'share/{PACKAGE}/config'" in targets and "f'share/{PACKAGE}/launch'" in targets
