"""The numbers of docs/gusts.md: Kuessner/Sears fit, PSD-method vs time-domain RMS in Dryden turbulence,
1-cos gust peaks linear vs nonlinear, turbulence above flutter.

    .venv/bin/python studies/gust_results.py sears|rms|rms_nonlinear|peaks|lco [--duration S] [--dt S] [--seed N]

rms_nonlinear runs the nonlinear and the linear wing on the same seeded gust record (sigma = 0.1 m/s)
and reports both RMS and their paired ratio.

Each part prints a JSON object (and writes it to studies/results/gust_<part>.json).
"""
from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from scipy.special import hankel2, jv

from wing_sim.aero.gust import KUSSNER_TWO_TERM
from wing_sim.analysis.gust_response import GUST_OUTPUTS, lyapunov_rms, psd_rms, response_peaks
from wing_sim.analysis.lco import analyze
from wing_sim.disturbances.discrete import OneMinusCosineGust
from wing_sim.disturbances.turbulence import TurbulenceSpec
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.dynamics.runs import simulate
from wing_sim.dynamics.simulator import ValidityLimits
from wing_sim.wing import load_wing

RESULTS = Path(__file__).resolve().parent / "results"


def sears_table() -> dict:
    """|S(k)| (exact, Bessel/Hankel) and the two-term Kuessner fit, magnitudes and leading-edge phases."""
    rows = []
    for k in (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0):
        c = hankel2(1, k) / (hankel2(1, k) + 1j * hankel2(0, k))
        s = (jv(0, k) - 1j * jv(1, k)) * c + 1j * jv(1, k)
        exact_le = s * np.exp(-1j * k)
        fit = sum(a * b / (b + 1j * k) for a, b in KUSSNER_TWO_TERM)
        rows.append({"k": k, "sears_abs": abs(s), "fit_abs": abs(fit), "abs_error_rel": abs(fit) / abs(s) - 1.0,
                     "sears_phase_le_deg": math.degrees(np.angle(exact_le)), "fit_phase_deg": math.degrees(np.angle(fit)),
                     "complex_error": abs(fit - exact_le)})
    return {"sears": rows}


def batch_rms(y: np.ndarray, batches: int = 20) -> tuple[float, float]:
    """RMS of y and its 1-sigma statistical error from `batches` batch mean squares."""
    ms = np.array([np.mean(b**2) for b in np.array_split(y, batches)])
    mean = ms.mean()
    return float(np.sqrt(mean)), float(0.5 * ms.std(ddof=1) / np.sqrt(batches) / mean * np.sqrt(mean))


def _turbulent_run(nonlinear: bool, spec: TurbulenceSpec, duration_s: float, dt_s: float):
    """hale 5+5 Wagner at 25 m/s from rest in `spec`, sampled every 0.05 s; the records after the first
    500 s (the wing starts at rest, the turbulence stationary), the run's validity and wall time."""
    model = build_model(load_wing("hale"), 5, 5, nonlinear_stiffness=nonlinear, nonlinear_inertia=nonlinear)
    start = time.perf_counter()
    # the linear wing has no validity range (its tip rms is 4.9 m at sigma = 1 m/s, beyond the third-order
    # beam's 6.4 m limit a fifth of the time): no limits for it
    limits = ValidityLimits() if nonlinear else ValidityLimits(math.inf, math.inf)
    h = simulate(model, duration_s, 25.0, kick_tip_velocity_mps=0.0, turbulence=spec, dt_s=dt_s, sample_dt_s=0.05,
                 limits=limits)
    keep = h.time_s >= 500.0
    series = {"tip_deflection_m": h.tip_deflection_m[keep], "tip_twist_rad": h.tip_twist_rad[keep],
              "root_bending_moment_nm": h.root_bending_moment_nm[keep], "gust_mps": h.gust_mps[keep]}
    return series, h.valid, time.perf_counter() - start


def _case(spec: TurbulenceSpec, duration_s: float, dt_s: float) -> dict:
    """The linear wing's PSD-method and Lyapunov RMS in `spec`, with the case description."""
    linear = build_model(load_wing("hale"), 5, 5)
    psd = psd_rms(linear, 25.0, spec)
    return {"case": {"wing": "hale", "modes": [5, 5], "aero": "wagner", "airspeed_mps": 25.0,
                     "turbulence": spec.model, "sigma_mps": spec.sigma_mps, "length_m": spec.length_m,
                     "seed": spec.seed, "duration_s": duration_s, "dt_s": dt_s, "discarded_s": 500.0},
            "psd": {"rms": psd.rms, "omega_range_rad_s": psd.omega_range_rad_s, "points": psd.points,
                    "fraction_below_0p1_rad_s": psd.fraction_below_0p1_rad_s},
            "lyapunov": lyapunov_rms(linear, 25.0, spec)}


def _time_domain(series: dict, psd_rms_by_output: dict) -> dict:
    """RMS with its statistical error of each output, and its ratio to the linear PSD figure."""
    out = {}
    for name in GUST_OUTPUTS:
        rms, err = batch_rms(series[name])
        out[name] = {"rms": rms, "stat_error_1sigma": err, "ratio_to_psd": rms / psd_rms_by_output[name]}
    return out


def rms_paths(duration_s: float, dt_s: float, seed: int) -> dict:
    """Linear hale 5+5 Wagner at 25 m/s in Dryden turbulence, sigma = 1 m/s, L = 533.4 m: the PSD
    integral and the Lyapunov covariance next to a time-domain run."""
    spec = TurbulenceSpec("dryden", 1.0, 533.4, seed)
    out = _case(spec, duration_s, dt_s)
    series, valid, wall = _turbulent_run(False, spec, duration_s, dt_s)
    w_rms, w_err = batch_rms(series["gust_mps"])
    out["case"].update(nonlinear=False, valid=valid)
    return {**out, "time_domain": _time_domain(series, out["psd"]["rms"]),
            "gust_rms": {"rms": w_rms, "stat_error_1sigma": w_err}, "wall_time_s": wall}


def paired_ratio(y: np.ndarray, x: np.ndarray, batches: int = 20) -> tuple[float, float]:
    """rms(y)/rms(x) of two records driven by the same gust, and its 1-sigma statistical error from
    `batches` paired batch mean squares (delta method: the common gust cancels to first order)."""
    my = np.array([np.mean(b**2) for b in np.array_split(y, batches)])
    mx = np.array([np.mean(b**2) for b in np.array_split(x, batches)])
    ratio = float(np.sqrt(my.mean() / mx.mean()))
    d = my / my.mean() - mx / mx.mean()
    return ratio, float(0.5 * ratio * d.std(ddof=1) / np.sqrt(batches))


def rms_nonlinear(duration_s: float, dt_s: float, seed: int, sigma: float = 0.1) -> dict:
    """The nonlinear wing at sigma = 0.1 m/s (inside its validity range) and the linear wing on the same
    seeded gust record, next to the linear PSD integral: the RMS of each with its statistical error and
    the paired nonlinear/linear ratio."""
    spec = TurbulenceSpec("dryden", sigma, 533.4, seed)
    out = _case(spec, duration_s, dt_s)
    linear, linear_valid, linear_wall = _turbulent_run(False, spec, duration_s, dt_s)
    nonlinear, valid, wall = _turbulent_run(True, spec, duration_s, dt_s)
    if not np.array_equal(linear["gust_mps"], nonlinear["gust_mps"]):
        raise RuntimeError("the linear and the nonlinear run saw different gust records")
    w_rms, w_err = batch_rms(linear["gust_mps"])
    out["case"].update(linear_valid=linear_valid, nonlinear_valid=valid)
    ratios = {name: dict(zip(("ratio", "stat_error_1sigma"), paired_ratio(nonlinear[name], linear[name])))
              for name in GUST_OUTPUTS}
    return {**out, "linear_time_domain": _time_domain(linear, out["psd"]["rms"]),
            "nonlinear_time_domain": _time_domain(nonlinear, out["psd"]["rms"]), "nonlinear_over_linear": ratios,
            "gust_rms": {"rms": w_rms, "stat_error_1sigma": w_err},
            "wall_time_s": {"linear": linear_wall, "nonlinear": wall}}


def gust_peaks() -> dict:
    """1-cos gusts from the undeformed wing at rest (no gravity), linear vs nonlinear, 5+5 Wagner."""
    wing = load_wing("hale")
    models = {"linear": build_model(wing, 5, 5),
              "nonlinear": build_model(wing, 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True)}
    cases = [(25.0, 1.0, 10.0), (25.0, 1.0, 50.0), (30.0, 3.0, 20.0)]
    rows = []
    for speed, amplitude, gradient in cases:
        gust = OneMinusCosineGust(amplitude, gradient, 1.0)
        row = {"airspeed_mps": speed, "amplitude_mps": amplitude, "gradient_m": gradient}
        for name, model in models.items():
            h = simulate(model, 30.0, speed, kick_tip_velocity_mps=0.0, gusts=(gust,), sample_dt_s=0.005)
            row[name] = {"peaks": response_peaks(h), "valid": h.valid, "reason": h.reason}
        rows.append(row)
    return {"peaks": rows}


def above_flutter(duration_s: float = 200.0) -> dict:
    """34 m/s (above the 32.66 m/s linear flutter speed), nonlinear, Dryden sigma = 0.1 m/s from rest:
    the turbulence alone starts the flutter, which grows into the limit cycle; next to a kick start."""
    wing = load_wing("hale")
    model = build_model(wing, 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True)
    spec = TurbulenceSpec("dryden", 0.1, 533.4, 7)
    out = {}
    for name, kwargs in (("turbulence", {"turbulence": spec, "kick_tip_velocity_mps": 0.0}),
                         ("kick", {"kick_tip_velocity_mps": 0.5})):
        h = simulate(model, duration_s, 34.0, **kwargs)
        twist = analyze(h.time_s, h.tip_twist_rad)
        deflection = analyze(h.time_s, h.tip_deflection_m)
        first = h.time_s[np.flatnonzero(np.abs(h.tip_twist_rad) > 0.5 * twist.amplitude)]
        out[name] = {"valid": h.valid, "tip_twist_amplitude_deg": math.degrees(twist.amplitude),
                     "tip_deflection_amplitude_m": deflection.amplitude, "frequency_hz": twist.frequency_hz,
                     "is_lco": bool(twist.is_lco), "time_to_half_amplitude_s": float(first[0]) if first.size else None}
    return {"above_flutter": out}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("part", choices=("sears", "rms", "rms_nonlinear", "peaks", "lco"))
    parser.add_argument("--duration", type=float, default=20000.0, help="time-domain record, s")
    parser.add_argument("--dt", type=float, default=0.002, help="tick of the time-domain run, s")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--sigma", type=float, default=0.1, help="rms gust velocity of rms_nonlinear, m/s (default 0.1)")
    args = parser.parse_args()
    if args.part == "sears":
        result = sears_table()
    elif args.part == "rms":
        result = rms_paths(args.duration, args.dt, args.seed)
    elif args.part == "rms_nonlinear":
        result = rms_nonlinear(args.duration, args.dt, args.seed, args.sigma)
    elif args.part == "peaks":
        result = gust_peaks()
    else:
        result = above_flutter()
    RESULTS.mkdir(exist_ok=True)
    text = json.dumps(result, indent=1)
    suffix = f"_{args.seed}" if args.part.startswith("rms") else ""
    if args.part == "rms_nonlinear" and args.sigma != 0.1:
        suffix += f"_sigma{args.sigma:g}"
    (RESULTS / f"gust_{args.part}{suffix}.json").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
