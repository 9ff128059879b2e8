"""Where the shipped configuration lives: the node's parameter file and the preset wings.

The repository keeps them in config/ (config/wing_sim.yaml, config/wings/*.yaml). setup.py ships
that folder twice: as package data of the virtual package `wing_sim.config` (so a plain
`pip install .`, editable or not, and a colcon build find it through the import system), and as
ROS data files under share/wing_sim/config (where `ros2 launch` users look for parameter files).
The lookup order: the source tree next to this package (a checkout, PYTHONPATH=.), the package data,
then share/wing_sim/config of the ament index (colcon) and of sys.prefix.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["config_dir", "params_file", "wings_dir"]

_PACKAGE = "wing_sim"
_DATA_PACKAGE = "wing_sim.config"    # setup.py: package_dir maps it to config/


def _candidates() -> list[Path]:
    found = [Path(__file__).resolve().parent.parent / "config"]
    from importlib.util import find_spec

    try:   # a namespace package (no __init__.py): its folders are its search locations
        spec = find_spec(_DATA_PACKAGE)
    except ModuleNotFoundError:
        spec = None
    found += [Path(p) for p in (spec.submodule_search_locations or [])] if spec is not None else []
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            found.append(Path(prefix) / "share" / _PACKAGE / "config")
    found.append(Path(sys.prefix) / "share" / _PACKAGE / "config")
    return found


def config_dir() -> Path:
    """The first configuration folder that holds the preset wings (config/ of the source tree when
    run from a checkout); the source-tree path if none does (so an error names where it looked)."""
    candidates = _candidates()
    return next((c for c in candidates if (c / "wings").is_dir()), candidates[0])


def wings_dir() -> Path:
    """The folder of the preset wing files (hale.yaml, typical_section.yaml, ...)."""
    return config_dir() / "wings"


def params_file() -> Path:
    """The node's default parameter file, wing_sim.yaml (ros__parameters format)."""
    return config_dir() / "wing_sim.yaml"
