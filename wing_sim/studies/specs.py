"""Run specs of a study: plain dicts holding every input of one run, built before submission.

A spec carries the wing file's mapping itself (not its path), so a remote worker needs no file.
`expand_grid` turns a base spec and the axes of a study (airspeeds, `--vary KEY=...` values) into
the full-factorial list of specs, in row-major order of the axes as given; `check_vary_key` says
whether a name is a wing-file key of the base wing or a model option a run accepts.
"""
from __future__ import annotations

import itertools
import math

import numpy as np

from wing_sim.wing import wing_keys

__all__ = ["SIMULATE_DEFAULTS", "simulate_base", "MODEL_OPTIONS", "AERO_OPTION_MODELS", "parse_vary", "parse_values",
           "check_vary_key", "expand_grid", "set_input", "get_input"]

# every input of a `runs.simulate_run` spec but the wing and the airspeed, with its default
SIMULATE_DEFAULTS = {
    "bending_modes": 5, "torsion_modes": 5, "aero_model": "wagner", "aero_options": {}, "damping_ratio": None,
    "nonlinear_stiffness": True, "nonlinear_inertia": True, "duration_s": 60.0, "dt_s": 0.001, "sample_dt_s": 0.005,
    "substeps": 1, "kick_tip_velocity_mps": 0.5, "window_fraction": 0.25, "max_twist_deg": 30.0,
    "max_deflection_fraction": 0.4,
}


def simulate_base(wing: str | dict = "hale", **options) -> dict:
    """Base spec of `runs.simulate_run`: the wing (preset, path or mapping) and SIMULATE_DEFAULTS + options."""
    from wing_sim.wing import read_wing_data

    unknown = sorted(set(options) - set(SIMULATE_DEFAULTS) - {"airspeed_mps"})
    if unknown:
        raise ValueError(f"{unknown[0]}: not an input of a simulation run (known: {', '.join(SIMULATE_DEFAULTS)})")
    data = dict(wing) if isinstance(wing, dict) else read_wing_data(wing)
    return {"wing": data, **SIMULATE_DEFAULTS, **options}


# model options a --vary may name: name -> (integer-valued, lower bound, what it is)
MODEL_OPTIONS = {
    "airspeed_mps": (False, 0.0, "airspeed, m/s"),
    "bending_modes": (True, 1, "bending mode count P"),
    "torsion_modes": (True, 1, "torsion mode count Q"),
    "kick_tip_velocity_mps": (False, None, "initial tip velocity, m/s"),
    "states": (True, 1, "Peters 2D inflow states per element"),
    "elements": (True, 1, "Peters 2D spanwise elements"),
    "harmonics": (True, 1, "Peters-He 3D harmonics"),
    "radial": (True, 0, "Peters-He 3D highest radial index"),
}
AERO_OPTION_MODELS = {"states": "peters2d", "elements": "peters2d", "harmonics": "peters3d", "radial": "peters3d"}
_TOP_LEVEL = ("airspeed_mps", "bending_modes", "torsion_modes", "kick_tip_velocity_mps")


def parse_values(text: str, where: str) -> list[float]:
    """'START:STOP:N' (N points, both ends included) or 'a,b,c' -> floats; `where` names the option."""
    try:
        if ":" in text:
            start, stop, count = text.split(":")
            n = int(count)
            lo, hi = float(start), float(stop)
            if n < 1 or not (math.isfinite(lo) and math.isfinite(hi)) or (n > 1 and hi == lo):
                raise ValueError
            return np.linspace(lo, hi, n).tolist()
        values = [float(x) for x in text.split(",")]
        if not all(math.isfinite(v) for v in values):
            raise ValueError
        return values
    except ValueError:
        raise ValueError(f"{where}: expected START:STOP:N (N >= 1 points) or a,b,c; got {text!r}") from None


def parse_vary(text: str) -> tuple[str, list[float]]:
    """'KEY=START:STOP:N' or 'KEY=a,b,c' -> (KEY, values)."""
    key, sep, values = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ValueError(f"--vary: expected KEY=START:STOP:N or KEY=a,b,c, got {text!r}")
    return key, parse_values(values, f"--vary {key}")


def check_vary_key(key: str, values: list[float], base: dict, options: tuple[str, ...]) -> None:
    """Refuse a --vary key that is neither a wing-file key of the base wing nor one of `options`.

    Integer-valued options must get integers and every option its lower bound; a Peters option
    needs its aerodynamic model. Wing-file values are checked per run (a bad one fails that run).
    """
    kind = base["wing"].get("kind", "wing")
    keys = wing_keys(kind)
    if key in keys:
        return
    if key not in options:
        raise ValueError(f"--vary: unknown key {key!r} (wing-file keys: {', '.join(keys)}; "
                         f"model options: {', '.join(options)})")
    integer, lower, _ = MODEL_OPTIONS[key]
    if key in AERO_OPTION_MODELS and AERO_OPTION_MODELS[key] != base["aero_model"]:
        raise ValueError(f"--vary {key}: an option of --aero {AERO_OPTION_MODELS[key]}, "
                         f"not of {base['aero_model']}")
    if integer and any(v != int(v) for v in values):
        raise ValueError(f"--vary {key}: expected integers, got {values}")
    if lower is not None and any(v < lower for v in values):
        raise ValueError(f"--vary {key}: must be >= {lower}, got {min(values)!r}")


def set_input(spec: dict, key: str, value) -> None:
    """Put one varied input into a spec (in place): wing key, top-level option or aero option."""
    if key in _TOP_LEVEL:
        spec[key] = int(value) if MODEL_OPTIONS[key][0] else float(value)
    elif key in AERO_OPTION_MODELS:
        spec["aero_options"] = {**spec["aero_options"], key: int(value)}
    else:
        spec["wing"] = {**spec["wing"], key: float(value)}


def get_input(spec: dict, key: str):
    """The value of an input set by `set_input` (None where the spec leaves it to a default)."""
    if key in _TOP_LEVEL:
        return spec.get(key)
    if key in AERO_OPTION_MODELS:
        return spec["aero_options"].get(key)
    return spec["wing"].get(key)


def expand_grid(base: dict, axes: list[tuple[str, list]]) -> list[dict]:
    """Full-factorial specs over axes [(key, values), ...], first axis slowest; each a fresh dict."""
    specs = []
    for combo in itertools.product(*(values for _, values in axes)):
        spec = {**base, "wing": dict(base["wing"]), "aero_options": dict(base.get("aero_options", {}))}
        for (key, _), value in zip(axes, combo):
            set_input(spec, key, value)
        specs.append(spec)
    return specs
