"""wing_sim: nonlinear aeroelastic simulator of high-aspect-ratio wings (model library; no ROS here)."""
from __future__ import annotations

__all__ = ["package_version"]


def package_version() -> str:
    """The installed distribution's version (setup.py), e.g. '0.1.0'; 'unknown' when not installed."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("wing_sim")
    except PackageNotFoundError:
        return "unknown"
