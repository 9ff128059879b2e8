"""Nonlinear time-marching results of issue 3 against the seed's §3.8 (Figs. 10-18).

Every run: HALE wing (config/wings/hale.yaml), Wagner aerodynamics, no structural damping, zero
angle of attack, from rest with a 0.5 m/s tip-velocity kick through bending mode 1
(`Simulator.kick`), classical RK4 at dt = 1 ms (the real-time node's integrator) unless stated,
LCO measured on the last 25 % of the record (`wing_sim.analysis.lco`). Runs are spread over the cores.

Sections (each prints a markdown table; plots go to --img-dir, default docs/img, as nl_*.png):
  linear      linear flutter speed/frequency (lead's flutter_analysis) and linear vs nonlinear at 32/33 m/s
  tip         tip deflection/twist histories at 35 and 40 m/s, 5+5 modes (Figs. 17, 18)
  sweep       RMS and Poincare peaks against airspeed 30..42 m/s step 0.5, plus 40..42 step 0.1 (Fig. 15)
  ramp        continuation: from the 41 m/s LCO, airspeed ramped 41 -> 43 m/s over 120 s (time-varying input)
  inertia     with/without nonlinear inertia at 33, 35, 38, 40 m/s (Fig. 16)
  modes       convergence over P = Q = 1..5 at 35, 38, 40 m/s and the 4+4 modal amplitudes at 35 (Figs. 10, 12, 14)
  spectra     spectra of tip twist at 33, 35, 38, 40, 41 m/s and their width (Fig. 13)
  integrator  fixed-step RK4 (1 ms, 0.5 ms) against DOP853 (rtol 1e-10) at 35, 41 and 41.2 m/s

Usage: PYTHONPATH=. .venv/bin/python studies/nonlinear_results.py [section ...] [--jobs 2] [--cache DIR]
Histories are cached (npz) in --cache so plots can be redone without re-simulating.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import multiprocessing
import os
import time
from pathlib import Path

import numpy as np

SECTIONS = ("linear", "tip", "sweep", "ramp", "inertia", "modes", "spectra", "integrator")
KICK = 0.5


def spec(speed, modes=(5, 5), stiffness=True, inertia=True, integrator="fixed", dt=0.001, duration=90.0):
    return {"speed": float(speed), "modes": list(modes), "stiffness": stiffness, "inertia": inertia,
            "integrator": integrator, "dt": dt, "duration": float(duration)}


def _key(s: dict) -> str:
    return hashlib.sha1(json.dumps(s, sort_keys=True).encode()).hexdigest()[:16]


def run(task):
    """Simulate one spec (history cached in an npz), then analyse it: returns the summary dict."""
    s, cache = task
    path = Path(cache) / f"{_key(s)}.npz"
    if not path.exists():
        _simulate(s, path)
    with np.load(path, allow_pickle=False) as data:
        return summarize(json.loads(str(data["meta"])), data["t"], data["twist"], data["defl"])


def _simulate(s: dict, path: Path) -> None:
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.dynamics.runs import simulate
    from wing_sim.wing import load_wing

    model = build_model(load_wing("hale"), *s["modes"], nonlinear_stiffness=s["stiffness"],
                        nonlinear_inertia=s["inertia"])
    start = time.perf_counter()
    h = simulate(model, s["duration"], s["speed"], kick_tip_velocity_mps=KICK, integrator=s["integrator"],
                 dt_s=s["dt"], sample_dt_s=0.005, rtol=1e-10, atol=1e-12)
    meta = {**s, "valid": h.valid, "reason": h.reason, "final_time_s": float(h.time_s[-1]),
            "wall_s": time.perf_counter() - start, "nfev": h.info.get("nfev")}
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, meta=json.dumps(meta), t=h.time_s, eta=h.eta, twist=h.tip_twist_rad,
                        defl=h.tip_deflection_m, names=np.array(h.mode_names))


def summarize(meta: dict, t, twist, defl) -> dict:
    """LCO analysis (wing_sim.analysis.lco) of tip twist and deflection of one run."""
    from wing_sim.analysis.lco import analyze

    out = dict(meta)
    if t.size >= 16:
        tw, df = analyze(t, twist), analyze(t, defl)
        out.update(twist_amp_deg=math.degrees(tw.amplitude), twist_rms_deg=math.degrees(tw.rms),
                   defl_amp_m=df.amplitude, defl_rms_m=df.rms, defl_mean_m=df.mean, freq_hz=tw.frequency_hz,
                   growth=tw.growth_ratio, decayed=bool(tw.decayed and df.decayed),
                   lco=bool(meta["valid"] and tw.is_lco and df.is_lco), mult=tw.period_multiplicity,
                   spread=tw.peak_spread, width_hz=tw.spectral_width_hz,
                   peaks_twist_deg=np.degrees(tw.peaks).tolist(), peaks_defl_m=df.peaks.tolist(),
                   window=list(tw.window_s))
    return out


def history(s, cache):
    return np.load(Path(cache) / f"{_key(s)}.npz", allow_pickle=False)


def run_all(specs, jobs, cache):
    todo = [(s, cache) for s in specs]
    if jobs == 1:
        return [run(t) for t in todo]
    with multiprocessing.get_context("fork").Pool(jobs) as pool:
        return pool.map(run, todo, chunksize=1)


def fmt(v, f="{:.3f}"):
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f.format(v)


def state(r):
    if not r["valid"]:
        return "left validity range"
    if r.get("lco"):
        return "LCO" + ("" if r["mult"] == 1 else (f", period {r['mult']}" if r["mult"] else ", not periodic"))
    return "decayed" if r.get("decayed") else "not settled"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


# -- sections ---------------------------------------------------------------------------------------
def section_linear(args):
    from wing_sim.analysis.flutter import flutter_analysis
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.wing import load_wing

    print("\n### Linear flutter (lead's flutter_analysis), HALE, Wagner\n")
    print("| P = Q | flutter speed m/s | frequency rad/s |\n|---|---|---|")
    for k in range(1, 6):
        r = flutter_analysis(build_model(load_wing("hale"), k, k), np.arange(20.0, 45.0, 1.0))
        print(f"| {k} | {fmt(r.flutter_speed_mps)} | {fmt(r.flutter_frequency_rad_s)} |")
    specs = [spec(U, stiffness=nl, inertia=nl, duration=60.0) for U in (32.0, 33.0) for nl in (False, True)]
    res = run_all(specs, args.jobs, args.cache)
    print("\n| U m/s | model | growth ratio (window halves) | twist amplitude deg | state |\n|---|---|---|---|---|")
    for r in res:
        print(f"| {r['speed']:.1f} | {'nonlinear' if r['stiffness'] else 'linear'} | {fmt(r.get('growth'), '{:.4f}')} "
              f"| {fmt(r.get('twist_amp_deg'), '{:.4g}')} | {state(r)} |")


def section_tip(args):
    specs = [spec(35.0), spec(40.0)]
    res = run_all(specs, args.jobs, args.cache)
    print("\n### Tip response, 5+5 modes (seed Figs. 17, 18)\n")
    print("| U m/s | tip twist amplitude deg (seed) | tip deflection amplitude m | frequency Hz | RMS twist deg | state |")
    print("|---|---|---|---|---|---|")
    for r, seed in zip(res, ("< 8", "< 15")):
        print(f"| {r['speed']:.0f} | {r['twist_amp_deg']:.3f} ({seed}) | {r['defl_amp_m']:.4f} | {r['freq_hz']:.4f} "
              f"| {r['twist_rms_deg']:.3f} | {state(r)} |")
    plt = _plt()
    for s in specs:
        h = history(s, args.cache)
        fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
        a.plot(h["t"], h["defl"], lw=0.6)
        b.plot(h["t"], np.degrees(h["twist"]), lw=0.6, color="C1")
        a.set_ylabel("tip deflection (m)")
        b.set_ylabel("tip twist (deg)")
        b.set_xlabel("time (s)")
        a.set_title(f"HALE, Wagner, 5+5 modes, nonlinear, U = {s['speed']:g} m/s (cf. seed Fig. {17 if s['speed'] == 35 else 18})")
        fig.tight_layout()
        fig.savefig(Path(args.img_dir) / f"nl_tip_{int(s['speed'])}.png", dpi=110)
        plt.close(fig)


def section_sweep(args):
    coarse = [spec(U) for U in np.arange(30.0, 42.01, 0.5)]
    fine = [spec(round(U, 2)) for U in np.arange(40.1, 42.0, 0.1) if round(U * 2, 6) != round(U * 2)]
    res = run_all(coarse + fine, args.jobs, args.cache)
    res.sort(key=lambda r: r["speed"])
    print("\n### RMS and Poincare peaks against airspeed, 5+5 modes, 90 s runs (seed Fig. 15)\n")
    print("| U m/s | RMS twist deg | RMS deflection m | twist amplitude deg | frequency Hz | peak spread % | state |")
    print("|---|---|---|---|---|---|---|")
    for r in res:
        ok = r["valid"]  # a run stopped at the validity limit has no settled window: no statistics
        print(f"| {r['speed']:.1f} | {fmt(r.get('twist_rms_deg') if ok else None)} "
              f"| {fmt(r.get('defl_rms_m') if ok else None, '{:.4f}')} | {fmt(r.get('twist_amp_deg') if ok else None)} "
              f"| {fmt(r.get('freq_hz') if ok else None, '{:.4f}')} "
              f"| {fmt(100 * r['spread'] if ok and r.get('lco') else None, '{:.3g}')} | {state(r)} "
              + (f"(t = {r['final_time_s']:.1f} s)" if not ok else "") + " |")
    plt = _plt()
    fig, (ax_p, ax_r) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 7))
    for r in res:
        pk = r.get("peaks_twist_deg", [])
        color = "k" if r["valid"] else "r"
        ax_p.plot(np.full(len(pk), r["speed"]), pk, ".", color=color, ms=2)
    ok = [r for r in res if r["valid"]]
    ax_r.plot([r["speed"] for r in ok], [r["twist_rms_deg"] for r in ok], "o-", ms=3, label="RMS tip twist (deg)")
    ax_r2 = ax_r.twinx()
    ax_r2.plot([r["speed"] for r in ok], [r["defl_rms_m"] for r in ok], "s--", ms=3, color="C1")
    ax_r2.set_ylabel("RMS tip deflection (m)", color="C1")
    bad = [r["speed"] for r in res if not r["valid"]]
    for ax in (ax_p, ax_r):
        for u in bad:
            ax.axvline(u, color="r", lw=0.4, alpha=0.5)
    ax_p.set_ylabel("tip twist peaks (deg)")
    ax_r.set_ylabel("RMS tip twist (deg)", color="C0")
    ax_r.set_xlabel("airspeed (m/s)  (red: left the model's validity range, |twist| > 30 deg)")
    ax_p.set_title("HALE, Wagner, 5+5, nonlinear: bifurcation diagram and RMS (cf. seed Fig. 15)")
    fig.tight_layout()
    fig.savefig(Path(args.img_dir) / "nl_bifurcation.png", dpi=120)
    plt.close(fig)


def _ramp_speed(t):
    return float(np.interp(t, [0.0, 30.0, 150.0], [41.0, 41.0, 43.0]))


def _ramp(cache):
    path = Path(cache) / "ramp_41_43.npz"
    if not path.exists():
        from wing_sim.dynamics.aeroelastic import build_model
        from wing_sim.dynamics.runs import simulate
        from wing_sim.wing import load_wing

        model = build_model(load_wing("hale"), 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True)
        h = simulate(model, 150.0, _ramp_speed, kick_tip_velocity_mps=KICK)
        np.savez_compressed(path, t=h.time_s, twist=h.tip_twist_rad, speed=h.airspeed_mps, valid=h.valid,
                            reason=h.reason)
    return np.load(path, allow_pickle=False)


def section_ramp(args):
    h = _ramp(args.cache)
    t, twist, speed = h["t"], np.degrees(h["twist"]), h["speed"]
    print("\n### Continuation: airspeed 41 m/s for 30 s, then ramped at 1/60 m/s per s to 43 m/s, 5+5\n")
    print("| time s | airspeed m/s | max tip twist deg | min tip twist deg |\n|---|---|---|---|")
    for lo in range(20, int(t[-1]) + 1, 10):
        k = (t >= lo) & (t < lo + 10)
        if k.any():
            print(f"| {lo}-{lo + 10} | {speed[k][0]:.2f}-{speed[k][-1]:.2f} | {twist[k].max():.2f} | {twist[k].min():.2f} |")
    print(f"\nvalid: {bool(h['valid'])} {h['reason']}")
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, twist, lw=0.4)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("tip twist (deg)")
    ax2 = ax.twinx()
    ax2.plot(t, speed, color="C3")
    ax2.set_ylabel("airspeed (m/s)", color="C3")
    ax.set_title("HALE, Wagner, 5+5: LCO continued along a slow airspeed ramp 41 -> 43 m/s")
    fig.tight_layout()
    fig.savefig(Path(args.img_dir) / "nl_ramp.png", dpi=110)
    plt.close(fig)


def section_inertia(args):
    specs = [spec(U, inertia=i) for U in (33.0, 35.0, 38.0, 40.0) for i in (True, False)]
    res = run_all(specs, args.jobs, args.cache)
    print("\n### With and without the nonlinear inertia/damping terms, 5+5 (seed Fig. 16)\n")
    print("| U m/s | twist amp deg, with | without | change | deflection amp m, with | without | change |")
    print("|---|---|---|---|---|---|---|")
    for with_, without in zip(res[::2], res[1::2]):
        dt = without["twist_amp_deg"] / with_["twist_amp_deg"] - 1
        dd = without["defl_amp_m"] / with_["defl_amp_m"] - 1
        print(f"| {with_['speed']:.0f} | {with_['twist_amp_deg']:.4f} | {without['twist_amp_deg']:.4f} | {100 * dt:+.3f} % "
              f"| {with_['defl_amp_m']:.5f} | {without['defl_amp_m']:.5f} | {100 * dd:+.3f} % |")
    plt = _plt()
    fig, axes = plt.subplots(4, 1, figsize=(8, 9))
    for ax, s_with, s_without in zip(axes, specs[::2], specs[1::2]):
        for s, label, style in ((s_with, "with", "-"), (s_without, "without", "--")):
            h = history(s, args.cache)
            k = h["t"] >= h["t"][-1] - 3.0
            ax.plot(h["t"][k], h["defl"][k], style, lw=0.8, label=f"{label} nonlinear inertia")
        ax.set_ylabel(f"{s_with['speed']:g} m/s\ntip defl. (m)")
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("time (s), last 3 s of 90 s runs")
    axes[0].set_title("HALE, Wagner, 5+5: nonlinear inertia/damping terms on and off (cf. seed Fig. 16)")
    fig.tight_layout()
    fig.savefig(Path(args.img_dir) / "nl_inertia.png", dpi=110)
    plt.close(fig)


def section_modes(args):
    speeds = (35.0, 38.0, 40.0)
    specs = [spec(U, modes=(k, k)) for U in speeds for k in range(1, 6)]
    res = run_all(specs, args.jobs, args.cache)
    print("\n### Convergence over the number of modes P = Q (seed Figs. 10, 12)\n")
    print("| U m/s | P = Q | twist amplitude deg | deflection amplitude m | frequency Hz | state |\n|---|---|---|---|---|---|")
    for r in res:
        print(f"| {r['speed']:.0f} | {r['modes'][0]} | {fmt(r.get('twist_amp_deg'), '{:.4f}')} "
              f"| {fmt(r.get('defl_amp_m'), '{:.5f}')} | {fmt(r.get('freq_hz'), '{:.4f}')} | {state(r)} |")
    plt = _plt()
    fig, axes = plt.subplots(len(speeds), 1, figsize=(8, 8))
    for ax, U in zip(axes, speeds):
        for k in range(1, 6):
            h = history(spec(U, modes=(k, k)), args.cache)
            if not json.loads(str(h["meta"]))["valid"]:
                ax.plot([], [], lw=0.8, label=f"P = Q = {k} (left validity range)")
                continue
            sel = h["t"] >= h["t"][-1] - 2.0
            ax.plot(h["t"][sel], np.degrees(h["twist"][sel]), lw=0.8, label=f"P = Q = {k}")
        ax.set_ylabel(f"{U:g} m/s\ntip twist (deg)")
    for ax in axes:
        ax.legend(fontsize=6, ncol=3, loc="upper right")
    axes[-1].set_xlabel("time (s), last 2 s of 90 s runs")
    axes[0].set_title("HALE, Wagner, nonlinear: convergence with modes (cf. seed Figs. 10a, 12)")
    fig.tight_layout()
    fig.savefig(Path(args.img_dir) / "nl_modes.png", dpi=110)
    plt.close(fig)
    # modal amplitudes (Fig. 10b/c: 4+4 at 35 m/s; Fig. 14: 5+5 at 40 m/s)
    from wing_sim.analysis.lco import analyze

    print("\n| case | " + " | ".join(f"mode amplitude {n}" for n in ("b1", "b2", "b3", "b4", "b5", "t1", "t2", "t3", "t4", "t5"))
          + " |\n|---|" + "---|" * 10)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6))
    for ax, s in zip(axes, (spec(35.0, modes=(4, 4)), spec(40.0, modes=(5, 5)))):
        h = history(s, args.cache)
        P = s["modes"][0]
        sel = h["t"] >= h["t"][-1] - 2.0
        amps = []
        for j, name in enumerate(h["names"]):
            amps.append(analyze(h["t"], h["eta"][:, j]).amplitude)
            ax.plot(h["t"][sel], h["eta"][sel, j], lw=0.8, label=str(name))
        cells = [f"{a:.2e}" for a in amps[:P]] + ["–"] * (5 - P) + [f"{a:.2e}" for a in amps[P:]] + ["–"] * (5 - P)
        print(f"| {s['speed']:g} m/s, {P}+{P} | " + " | ".join(cells) + " |")
        ax.set_ylabel(f"{s['speed']:g} m/s, {P}+{P}\nmodal amplitude (m, rad)")
        ax.legend(fontsize=6, ncol=5)
    axes[-1].set_xlabel("time (s), last 2 s")
    axes[0].set_title("Modal amplitudes (cf. seed Figs. 10b-c and 14)")
    fig.tight_layout()
    fig.savefig(Path(args.img_dir) / "nl_modal_amplitudes.png", dpi=110)
    plt.close(fig)


def section_spectra(args):
    from wing_sim.analysis.lco import final_window, spectrum

    speeds = (33.0, 35.0, 38.0, 40.0, 41.0, 41.2)
    res = run_all([spec(U) for U in speeds], args.jobs, args.cache)
    print("\n### Spectral broadening with airspeed, tip twist over the settled window (seed Fig. 13)\n")
    print("| U m/s | dominant Hz | width above 5 % of peak, Hz | lines above 1 % of peak | state |\n|---|---|---|---|---|")
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5))
    for U, r in zip(speeds, res):
        h = history(spec(U), args.cache)
        win = final_window(h["t"], 0.25, 10.0)
        sp = spectrum(h["t"][win], np.degrees(h["twist"][win]))
        a = sp.amplitude[1:]
        above = a > 0.01 * a.max()
        lines = int(np.count_nonzero(above[1:] & ~above[:-1]) + above[0])
        print(f"| {U:.1f} | {sp.dominant_hz():.4f} | {sp.width_above_hz(0.05):.3f} | {lines} | {state(r)} |")
        ax.semilogy(sp.frequency_hz, np.maximum(sp.amplitude, 1e-7), lw=0.7, label=f"{U:g} m/s")
    ax.set_xlim(0, 15)
    ax.set_ylim(1e-5, 30)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("tip twist amplitude (deg), Hann window")
    ax.legend(fontsize=8)
    ax.set_title("HALE, Wagner, 5+5, nonlinear: spectra of tip twist (cf. seed Fig. 13)")
    fig.tight_layout()
    fig.savefig(Path(args.img_dir) / "nl_spectra.png", dpi=110)
    plt.close(fig)


def section_integrator(args):
    specs = [spec(U, integrator=i, dt=dt) for U in (35.0, 41.0, 41.2)
             for i, dt in (("fixed", 0.001), ("fixed", 0.0005), ("reference", 0.001))]
    res = run_all(specs, args.jobs, args.cache)
    print("\n### Fixed-step RK4 against the reference DOP853 (rtol 1e-10, atol 1e-12), 5+5, 90 s\n")
    print("| U m/s | integrator | twist amplitude deg | vs reference | deflection amplitude m | vs reference | frequency Hz | wall s |")
    print("|---|---|---|---|---|---|---|---|")
    for i in range(0, len(res), 3):
        ref = res[i + 2]
        for r in res[i:i + 3]:
            name = "DOP853" if r["integrator"] == "reference" else f"RK4 {1000 * r['dt']:g} ms"
            print(f"| {r['speed']:.1f} | {name} | {r['twist_amp_deg']:.5f} | {100 * (r['twist_amp_deg'] / ref['twist_amp_deg'] - 1):+.2e} % "
                  f"| {r['defl_amp_m']:.6f} | {100 * (r['defl_amp_m'] / ref['defl_amp_m'] - 1):+.2e} % | {r['freq_hz']:.5f} | {r['wall_s']:.0f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sections", nargs="*", help=f"any of {', '.join(SECTIONS)} (default: all)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--cache", default="/tmp/wing_sim_nonlinear_cache")
    parser.add_argument("--img-dir", default=str(Path(__file__).resolve().parent.parent / "docs" / "img"))
    args = parser.parse_args()
    Path(args.img_dir).mkdir(parents=True, exist_ok=True)
    unknown = set(args.sections) - set(SECTIONS)
    if unknown:
        parser.error(f"unknown section(s) {', '.join(sorted(unknown))}; choose from {', '.join(SECTIONS)}")
    for name in args.sections or SECTIONS:
        start = time.perf_counter()
        globals()[f"section_{name}"](args)
        print(f"\n({name}: {time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
