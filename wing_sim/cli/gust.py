"""wing-sim gust: the linear wing's response to vertical gusts and turbulence.

Frequency response of tip deflection (m), tip twist (rad) and root bending moment (N m) per m/s of
the vertical gust velocity w_g at the leading edge (e^{+i w t}; `wing_sim.analysis.gust_response`),
and their RMS in continuous turbulence by the PSD method (and the Lyapunov covariance of the wing
with the shaping filter), optionally next to a time-domain run of the same case (--time-domain S:
the fixed-step simulator with the seeded generator; linear unless --nonlinear).
"""
from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np

from wing_sim.cli.common import add_model_arguments, model_from_args, print_json

__all__ = ["add_arguments", "run"]

DEFAULT_OMEGAS = "0.01,0.03,0.1,0.3,0.5,1,2,3,5,10,20,50"


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    parser.add_argument("--speed", type=float, default=25.0, help="airspeed U, m/s (default 25)")
    parser.add_argument("--omegas", default=DEFAULT_OMEGAS, help=f"frequencies, rad/s, comma-separated "
                        f"(default {DEFAULT_OMEGAS})")
    parser.add_argument("--turbulence", default="dryden:sigma=1,length=533.4",
                        metavar="dryden|von_karman:sigma=M/S,length=M,seed=N", help="turbulence for the RMS "
                        "(default dryden:sigma=1,length=533.4)")
    parser.add_argument("--time-domain", type=float, default=0.0, metavar="S",
                        help="also run S s of simulated time in that turbulence and report its RMS (0: no run)")
    parser.add_argument("--nonlinear", action="store_true", help="the time-domain run with the nonlinear beam terms")
    parser.add_argument("--dt", type=float, default=0.002, help="tick of the time-domain run, s (default 0.002)")
    parser.add_argument("--plot", metavar="FILE.png", help="plot |G(i w)| and the output spectra")


def _omegas(text: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ValueError(f"--omegas: expected comma-separated frequencies in rad/s, got {text!r}") from None
    if values.size == 0 or not np.all(np.isfinite(values)) or np.any(values < 0):
        raise ValueError(f"--omegas: frequencies must be finite and >= 0 rad/s, got {text!r}")
    return values


def _time_domain(args, spec) -> dict:
    from wing_sim.analysis.gust_response import GUST_OUTPUTS
    from wing_sim.dynamics.runs import simulate
    from wing_sim.dynamics.simulator import ValidityLimits

    model = model_from_args(args, nonlinear_stiffness=args.nonlinear, nonlinear_inertia=args.nonlinear)
    limits = ValidityLimits() if args.nonlinear else ValidityLimits(math.inf, math.inf)
    h = simulate(model, args.time_domain, args.speed, kick_tip_velocity_mps=0.0, turbulence=spec, dt_s=args.dt,
                 sample_dt_s=max(args.dt, 0.01), limits=limits)
    keep = h.time_s >= min(0.1 * h.time_s[-1], 500.0)  # from rest: the start-up discarded
    rms = {name: float(np.sqrt(np.mean(getattr(h, name)[keep] ** 2))) for name in GUST_OUTPUTS}
    return {"duration_s": float(h.time_s[-1]), "discarded_s": float(h.time_s[keep][0]), "valid": h.valid,
            "reason": h.reason, "nonlinear": args.nonlinear, "rms": rms,
            "gust_rms_mps": float(np.sqrt(np.mean(h.gust_mps[keep] ** 2)))}


def _plot(path, omegas, response, model, args, spec) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wing_sim.analysis.gust_response import GUST_OUTPUTS, frequency_response

    grid = np.geomspace(1e-3, max(100.0, omegas.max()), 600)
    G = frequency_response(model, args.speed, grid)
    fig, axes = plt.subplots(3, 2, figsize=(10, 8))
    for k, name in enumerate(GUST_OUTPUTS):
        axes[k, 0].loglog(grid, np.abs(G[:, k]), lw=0.8)
        axes[k, 0].loglog(omegas, np.abs(response[:, k]), "o", ms=3)
        axes[k, 0].set_ylabel(f"|{name}| per m/s")
        axes[k, 1].loglog(grid, np.abs(G[:, k]) ** 2 * spec.psd(grid, args.speed), lw=0.8, color="C1")
        axes[k, 1].set_ylabel(f"PSD {name} per rad/s")
    for ax in axes[-1]:
        ax.set_xlabel("omega (rad/s)")
    axes[0, 0].set_title(f"{model.model.name}, U = {args.speed:g} m/s: gust frequency response")
    axes[0, 1].set_title(f"output spectra, {spec.model} sigma {spec.sigma_mps:g} m/s, L {spec.length_m:g} m")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(args) -> int:
    from wing_sim.analysis.gust_response import GUST_OUTPUTS, frequency_response, lyapunov_rms, psd_rms
    from wing_sim.disturbances.turbulence import parse_turbulence

    if not (math.isfinite(args.speed) and args.speed > 0):
        raise ValueError(f"--speed: must be a positive airspeed in m/s, got {args.speed}")
    if not (math.isfinite(args.time_domain) and args.time_domain >= 0):
        raise ValueError(f"--time-domain: must be a duration >= 0 s, got {args.time_domain}")
    omegas = _omegas(args.omegas)
    spec = parse_turbulence(args.turbulence)
    model = model_from_args(args)
    response = frequency_response(model, args.speed, omegas)
    psd = psd_rms(model, args.speed, spec)
    result = {
        "airspeed_mps": args.speed, "wing": model.model.name, "modes": list(args.modes), "aero_model": model.aero.name,
        "turbulence": asdict(spec),
        "frequency_response": [
            {"omega_rad_s": float(w), **{name: {"magnitude": float(abs(g)), "phase_deg": math.degrees(np.angle(g))}
                                         for name, g in zip(GUST_OUTPUTS, row)}} for w, row in zip(omegas, response)],
        "rms": psd.rms, "rms_lyapunov": lyapunov_rms(model, args.speed, spec),
        "rms_fraction_below_0p1_rad_s": psd.fraction_below_0p1_rad_s,
        "psd_omega_range_rad_s": list(psd.omega_range_rad_s),
    }
    if args.time_domain > 0:
        result["time_domain"] = _time_domain(args, spec)
    if args.plot:
        _plot(args.plot, omegas, response, model, args, spec)
    if args.json:
        print_json(result)
        return 0
    print(f"{model.model.name}: {model.aero.name}, P={args.modes[0]} Q={args.modes[1]}, U = {args.speed:g} m/s; "
          f"per m/s of w_g at the leading edge")
    print("  omega rad/s   " + "   ".join(f"{name:>26s}" for name in GUST_OUTPUTS))
    for w, row in zip(omegas, response):
        print(f"  {w:11.4g}   " + "   ".join(f"{abs(g):14.5g} {math.degrees(np.angle(g)):8.2f} deg" for g in row))
    print(f"  RMS, {spec.model} sigma {spec.sigma_mps:g} m/s L {spec.length_m:g} m (PSD method): "
          + ", ".join(f"{name} {v:.5g}" for name, v in psd.rms.items()))
    if "time_domain" in result:
        td = result["time_domain"]
        print(f"  RMS, time domain ({td['duration_s']:g} s, from {td['discarded_s']:g} s): "
              + ", ".join(f"{name} {v:.5g}" for name, v in td["rms"].items()))
    return 0
