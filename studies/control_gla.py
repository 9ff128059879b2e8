"""The long-run numbers of docs/control.md (gust-load alleviation): RMS root bending moment in Dryden
turbulence (L = 533.4 m, 25 m/s) with and without a controller, as time-domain records.

    .venv/bin/python studies/control_gla.py nonlinear --controller FILE.npz [--sigma 0.1] [--duration S] [--seed N]
    .venv/bin/python studies/control_gla.py nonlinear --open-loop [...]
    .venv/bin/python studies/control_gla.py linear --controller FILE.npz [--sigma 1] [--duration S] [--seed N]

`nonlinear`: the nonlinear hale wing (5 + 5 modes, Wagner, 1 kHz fixed step) with the controller in
the loop as the node runs it (`control.closed_loop.run_closed_loop`: sensors, one-tick delay,
actuator limits), or open loop through the compiled `simulate` (the same seeded gust series).
`linear`: the linear closed loop of the design plant (`control.gla.linear_time_domain`), driven by
the library's seeded turbulence generator, next to the Lyapunov and PSD figures of the same loop.
The first 500 s are discarded (the wing starts at rest); the statistical error (1 sigma) comes from
20 batch mean squares. Each run writes studies/results/control_gla_<part>_<tag>.json.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from wing_sim.control.gla import batch_rms
from wing_sim.disturbances.gust_input import GustInput
from wing_sim.disturbances.turbulence import TurbulenceSpec
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.dynamics.simulator import Simulator, ValidityLimits
from wing_sim.wing import load_wing

RESULTS = Path(__file__).resolve().parent / "results"
AIRSPEED_MPS = 25.0
LENGTH_M = 533.4
DISCARD_S = 500.0
DT_S = 1e-3


def _stats(series: dict) -> dict:
    out = {}
    for name, y in series.items():
        rms, err = batch_rms(y)
        out[name] = {"rms": rms, "stat_error_1sigma": err, "peak": float(np.abs(y).max())}
    return out


def nonlinear(controller_path: str | None, sigma: float, duration_s: float, seed: int, every: int = 20,
              discard_s: float = DISCARD_S) -> dict:
    """Nonlinear hale 5+5 Wagner at 25 m/s: closed loop (run_closed_loop) or open loop (simulate)."""
    from wing_sim.control.closed_loop import run_closed_loop
    from wing_sim.control.controller import load_controller
    from wing_sim.dynamics.runs import simulate

    model = build_model(load_wing("hale"), 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True)
    spec = TurbulenceSpec("dryden", sigma, LENGTH_M, seed)
    start = time.perf_counter()
    if controller_path is None:
        h = simulate(model, duration_s, AIRSPEED_MPS, kick_tip_velocity_mps=0.0, turbulence=spec, dt_s=DT_S,
                     sample_dt_s=every * DT_S, limits=ValidityLimits(), integrator="fixed")
        t, valid = h.time_s, bool(h.valid)
        series = {"root_bending_moment_nm": h.root_bending_moment_nm, "tip_deflection_m": h.tip_deflection_m,
                  "tip_twist_rad": h.tip_twist_rad}
    else:
        sim = Simulator(model, dt_s=DT_S)
        h = run_closed_loop(sim, load_controller(controller_path), duration_s, AIRSPEED_MPS, on_time_s=0.0,
                            gust=GustInput(DT_S, spec, ()), record_every=every)
        t, valid = h.time_s, bool(h.valid)
        series = {"root_bending_moment_nm": h.sensors[:, 3], "tip_deflection_m": h.tip_deflection_m,
                  "tip_twist_rad": h.tip_twist_rad, "flap_rad": h.flap_rad[:, 0],
                  "flap_rate_rad_s": h.flap_rate_rad_s[:, 0]}
    keep = t >= discard_s
    return {"case": {"wing": "hale", "modes": [5, 5], "aero": "wagner", "nonlinear": True,
                     "airspeed_mps": AIRSPEED_MPS, "turbulence": "dryden", "sigma_mps": sigma, "length_m": LENGTH_M,
                     "seed": seed, "duration_s": duration_s, "dt_s": DT_S, "record_every_ticks": every,
                     "discarded_s": discard_s, "controller": controller_path, "valid": valid,
                     "final_time_s": float(t[-1]) if t.size else 0.0},
            "time_domain": _stats({k: v[keep] for k, v in series.items()}),
            "wall_time_s": time.perf_counter() - start}


def linear(controller_path: str, sigma: float, duration_s: float, seed: int) -> dict:
    """Linear hale 5+5 Wagner at 25 m/s, open and closed loop: covariance, PSD and time-domain RMS."""
    from wing_sim.control import gla
    from wing_sim.control.controller import load_controller

    model = build_model(load_wing("hale"), 5, 5)
    spec = TurbulenceSpec("dryden", sigma, LENGTH_M, seed)
    ctrl = load_controller(controller_path)
    out = {"case": {"wing": "hale", "modes": [5, 5], "aero": "wagner", "nonlinear": False,
                    "airspeed_mps": AIRSPEED_MPS, "turbulence": "dryden", "sigma_mps": sigma, "length_m": LENGTH_M,
                    "seed": seed, "duration_s": duration_s, "dt_s": ctrl.dt_s, "discarded_s": DISCARD_S,
                    "controller": controller_path}}
    for label, c in (("open_loop", None), ("closed_loop", ctrl)):
        start = time.perf_counter()
        out[label] = {"covariance": gla.covariance_rms(model, c, spec, AIRSPEED_MPS, ctrl.dt_s),
                      "psd": gla.psd_rms(model, c, spec, AIRSPEED_MPS, ctrl.dt_s),
                      "time_domain": gla.time_domain(model, c, spec, AIRSPEED_MPS, ctrl.dt_s, duration_s, DISCARD_S),
                      "wall_time_s": time.perf_counter() - start}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("part", choices=("nonlinear", "linear"))
    parser.add_argument("--controller", metavar="FILE.npz")
    parser.add_argument("--open-loop", action="store_true")
    parser.add_argument("--sigma", type=float, default=None, help="turbulence RMS, m/s (default 0.1 nonlinear, 1 linear)")
    parser.add_argument("--duration", type=float, default=20500.0, help="record length, s (default 20500)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--discard", type=float, default=DISCARD_S, help="start of the record discarded, s (default 500)")
    parser.add_argument("--tag", default=None, help="result file tag (default: controller file stem or open)")
    args = parser.parse_args()
    if args.open_loop == bool(args.controller):
        parser.error("give --controller FILE or --open-loop")
    sigma = args.sigma if args.sigma is not None else (0.1 if args.part == "nonlinear" else 1.0)
    tag = args.tag or ("open" if args.open_loop else Path(args.controller).stem)
    if args.part == "nonlinear":
        result = nonlinear(args.controller, sigma, args.duration, args.seed, discard_s=args.discard)
    else:
        if args.open_loop:
            parser.error("linear: give --controller FILE (the open loop is computed next to it)")
        result = linear(args.controller, sigma, args.duration, args.seed)
    text = json.dumps(result, indent=1)
    print(text)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"control_gla_{args.part}_{tag}_s{args.seed}.json").write_text(text + "\n")


if __name__ == "__main__":
    main()
