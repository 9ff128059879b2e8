"""wing_sim: nonlinear aeroelastic simulation of high-aspect-ratio wings (plain Python, no ROS).

The public API (what a Python user imports; every quantity in SI units):

    load_wing(name_or_path)                  a wing (or typical section) from a preset or YAML file
    build_model(wing, P, Q, aero_model=...)  structure + aerodynamics (+ nonlinear beam): AeroelasticModel
    flutter_analysis(model)                  linear flutter speed (m/s) and frequency (rad/s)
    linearize(model, airspeed_mps)           x_t = A x + B u, y = C x + D u about the undeformed wing
    simulate(model, duration_s, airspeed)    nonlinear time response (TimeHistory)
    lco_summary(t, deflection, twist)        limit-cycle amplitude and frequency of a response
    Simulator                                the stateful fixed-step stepper the ROS node runs
    package_version()                        the installed distribution's version

The layers below (wing_sim.structure, .aero, .dynamics, .analysis, .viz, .bags, .realtime, .cli,
.ros) are importable directly; only wing_sim.ros needs rclpy. Names are loaded on first use, so
`import wing_sim` itself is cheap.
"""
from __future__ import annotations

import importlib

__all__ = ["load_wing", "build_model", "flutter_analysis", "linearize", "simulate", "lco_summary", "Simulator",
           "AERO_MODELS", "package_version"]

_WHERE = {
    "load_wing": "wing_sim.wing",
    "build_model": "wing_sim.dynamics.aeroelastic",
    "AERO_MODELS": "wing_sim.dynamics.aeroelastic",
    "flutter_analysis": "wing_sim.analysis.flutter",
    "simulate": "wing_sim.dynamics.runs",
    "lco_summary": "wing_sim.analysis.lco",
    "Simulator": "wing_sim.dynamics.simulator",
}


def linearize(model, airspeed_mps: float):
    """The model's linear state space at airspeed U (m/s): `AeroelasticModel.linear_system` (A, B, C, D, labels)."""
    return model.linear_system(airspeed_mps)


def package_version() -> str:
    """The installed distribution's version (setup.py), e.g. '0.1.0'; 'unknown' when not installed."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("wing_sim")
    except PackageNotFoundError:
        return "unknown"


def __getattr__(name: str):
    if name in _WHERE:
        value = getattr(importlib.import_module(_WHERE[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'wing_sim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
