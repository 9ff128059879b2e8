"""The task functions of studies: one run spec (plain dict) in, one plain record out.

`simulate_run`: a time response from rest with a tip kick at one airspeed (`wing-sim simulate`
semantics), analysed on its settled final window (RMS, Poincare-section peaks, amplitude,
frequency, decayed/LCO flags). `flutter_run`: the linear flutter and divergence speeds of the model.
A record's `status` is "ok" or "failed" and `reason` says why a run failed (a run that left the
model's validity range is a failed run whose partial outputs are kept). Records hold only what
the inputs determine (no wall times), so the same spec gives the same record wherever it runs.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["model_spec", "wing_of", "model_of", "simulate_run", "flutter_run", "turbulence_run", "TURBULENCE_OUTPUTS"]

_MODEL_KEYS = ("wing", "bending_modes", "torsion_modes", "aero_model", "aero_options", "damping_ratio",
               "nonlinear_stiffness", "nonlinear_inertia")
_MODELS: dict = {}


def model_spec(spec: dict) -> dict:
    """The part of a run spec that determines the assembled model."""
    return {k: spec[k] for k in _MODEL_KEYS}


def wing_of(spec: dict):
    """The validated Wing / TypicalSection of a spec's wing mapping (WingFileError names a bad key)."""
    from wing_sim.wing import wing_from_dict

    return wing_from_dict(spec["wing"])


def model_of(spec: dict):
    """The AeroelasticModel of a spec, kept for the next run with the same model (one per process)."""
    from wing_sim.dynamics.aeroelastic import build_model

    key = repr(sorted(model_spec(spec).items()))
    model = _MODELS.get(key)
    if model is None:
        _MODELS.clear()
        model = _MODELS[key] = build_model(
            wing_of(spec), spec["bending_modes"], spec["torsion_modes"], aero_model=spec["aero_model"],
            nonlinear_stiffness=spec["nonlinear_stiffness"], nonlinear_inertia=spec["nonlinear_inertia"],
            damping_ratio=spec["damping_ratio"], **spec["aero_options"])
    return model


_UNSETTLED = {"rms_tip_deflection_m": math.nan, "rms_tip_twist_deg": math.nan, "peaks_tip_twist_deg": [],
              "peaks_tip_deflection_m": [], "amplitude_tip_twist_deg": math.nan, "frequency_hz": math.nan,
              "decayed": False, "lco": False, "period_multiplicity": None, "spectral_width_hz": math.nan}


def simulate_run(spec: dict) -> dict:
    """One airspeed: simulate from rest + kick, analyse the settled window (SI units, angles in deg)."""
    from wing_sim.analysis.lco import analyze
    from wing_sim.dynamics.runs import simulate
    from wing_sim.dynamics.simulator import ValidityLimits

    limits = ValidityLimits(math.radians(spec["max_twist_deg"]), spec["max_deflection_fraction"])
    history = simulate(model_of(spec), spec["duration_s"], spec["airspeed_mps"], None,
                       kick_tip_velocity_mps=spec["kick_tip_velocity_mps"], dt_s=spec["dt_s"],
                       sample_dt_s=spec["sample_dt_s"], min_substeps=spec["substeps"], limits=limits)
    out = {"status": "ok" if history.valid else "failed", "reason": history.reason,
           "speed_mps": float(spec["airspeed_mps"]), "valid": history.valid, "final_time_s": float(history.time_s[-1])}
    if history.time_s.size < 16:
        return {**out, **_UNSETTLED}
    window = spec["window_fraction"]
    d = analyze(history.time_s, history.tip_deflection_m, window_fraction=window)
    w = analyze(history.time_s, history.tip_twist_rad, window_fraction=window)
    return {**out, "rms_tip_deflection_m": d.rms, "rms_tip_twist_deg": math.degrees(w.rms),
            "peaks_tip_twist_deg": np.degrees(w.peaks).tolist(), "peaks_tip_deflection_m": d.peaks.tolist(),
            "amplitude_tip_twist_deg": math.degrees(w.amplitude), "amplitude_tip_deflection_m": d.amplitude,
            "frequency_hz": w.frequency_hz, "decayed": bool(w.decayed and d.decayed),
            "lco": bool(history.valid and w.is_lco and d.is_lco), "period_multiplicity": w.period_multiplicity,
            "spectral_width_hz": w.spectral_width_hz, "window_s": list(w.window_s)}


def flutter_run(spec: dict) -> dict:
    """Linear flutter speed (m/s) and frequency (rad/s), divergence speed (m/s); None where not found."""
    from wing_sim.analysis.flutter import flutter_analysis

    result = flutter_analysis(model_of(spec), spec["speeds_mps"], tol_mps=spec["tol_mps"], track=False)
    return {"status": "ok", "reason": "", "flutter_speed_mps": result.flutter_speed_mps,
            "flutter_frequency_rad_s": result.flutter_frequency_rad_s,
            "divergence_speed_mps": result.divergence_speed_mps,
            "unstable_at_lowest_speed": result.unstable_at_lowest_speed}


TURBULENCE_OUTPUTS = ("root_bending_moment_nm", "tip_deflection_m", "tip_twist_deg")


def turbulence_run(spec: dict) -> dict:
    """One seed: simulate in the spec's turbulence ({model, sigma_mps, length_m, seed}) from rest (plus
    the spec's kick), then peak |y| and RMS of y about zero over t >= settle_s for TURBULENCE_OUTPUTS."""
    from wing_sim.disturbances.turbulence import TurbulenceSpec
    from wing_sim.dynamics.runs import simulate
    from wing_sim.dynamics.simulator import ValidityLimits

    limits = ValidityLimits(math.radians(spec["max_twist_deg"]), spec["max_deflection_fraction"])
    history = simulate(model_of(spec), spec["duration_s"], spec["airspeed_mps"], None,
                       kick_tip_velocity_mps=spec["kick_tip_velocity_mps"], dt_s=spec["dt_s"],
                       sample_dt_s=spec["sample_dt_s"], min_substeps=spec["substeps"], limits=limits,
                       turbulence=TurbulenceSpec(**spec["turbulence"]))
    keep = history.time_s >= spec["settle_s"]
    series = {"root_bending_moment_nm": history.root_bending_moment_nm, "tip_deflection_m": history.tip_deflection_m,
              "tip_twist_deg": np.degrees(history.tip_twist_rad)}
    out = {"status": "ok" if history.valid else "failed", "reason": history.reason, "valid": history.valid,
           "final_time_s": float(history.time_s[-1]), "seed": int(spec["turbulence"]["seed"]),
           "rms_gust_mps": float(np.sqrt(np.mean(history.gust_mps[keep] ** 2))) if keep.any() else math.nan}
    for name, y in series.items():
        y = y[keep]
        out[f"peak_{name}"] = float(np.max(np.abs(y))) if y.size else math.nan
        out[f"rms_{name}"] = float(np.sqrt(np.mean(y**2))) if y.size else math.nan
    return out
