"""The command line of `wing_sim_node` before rclpy sees it (no ROS): --help (usage and the parameter
table), --version, unknown arguments, and a --params-file that cannot be read."""
from __future__ import annotations

import os
import sys

from wing_sim.realtime.parameters import PARAMETER_TABLE

__all__ = ["usage", "command_line"]


def usage() -> str:
    """`wing_sim_node --help`: the command line and every parameter with its default and description."""
    from wing_sim.presets import params_file

    lines = ["usage: wing_sim_node [-h] [--version] [--ros-args [--params-file FILE] [-p NAME:=VALUE ...]]", "",
             "The wing_sim ROS 2 node: the aeroelastic model stepped at rate_hz, in real time or as fast as",
             "possible (docs/ros_interface.md). Runs until SIGINT/SIGTERM. ROS_DOMAIN_ID chooses the domain.", "",
             "options:", "  -h, --help     show this message and exit", "  --version      show the version and exit",
             "  --ros-args     ROS arguments, e.g. --params-file FILE, -p rate_hz:=500, -r __ns:=/wing1", "",
             f"default parameter file: {params_file()}", "", "parameters (-p NAME:=VALUE):"]
    for name, (default, text, kind, _) in PARAMETER_TABLE.items():
        change = {"rebuild": "runtime change rebuilds the model", "startup": "start-up only", "live": "live"}[kind]
        lines.append(f"  {name:<22} {default!r:<12} {text} ({change})")
    return "\n".join(lines)


def command_line(argv: list[str]) -> int | None:
    """Handle what comes before --ros-args: --help, --version (exit 0), anything else (exit 2), and a
    --params-file that cannot be read (one line, exit 2, before rcl parses it). None: start the node."""
    from wing_sim import package_version

    ros_start = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    own = argv[1:ros_start]
    if any(a in ("-h", "--help") for a in own):
        print(usage())
        return 0
    if "--version" in own:
        print(f"wing_sim_node {package_version()}")
        return 0
    if own:
        print(f"wing_sim_node: error: unrecognized arguments: {' '.join(own)} (ROS arguments go after --ros-args; "
              "see --help)", file=sys.stderr)
        return 2
    ros = argv[ros_start:]
    for i, arg in enumerate(ros):
        if arg == "--params-file":
            path = ros[i + 1] if i + 1 < len(ros) else None
            if path is None or not os.path.isfile(path) or not os.access(path, os.R_OK):
                print(f"wing_sim_node: error: --params-file {path or '(missing file name)'}: "
                      f"{'no such file' if path and not os.path.exists(path) else 'not a readable file'}",
                      file=sys.stderr)
                return 2
    return None
