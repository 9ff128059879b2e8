"""Peters-He 3D vs strip theory vs a vortex lattice for the seed's prescribed motions (docs/peters3d.md).

Prints the tables of docs/peters3d.md and writes the figures docs/img/peters3d_*.png.
Run from the repository root (about 5 minutes on one core):

    PYTHONPATH=. .venv/bin/python studies/peters3d_lift_study.py
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np
from scipy.integrate import quad
from scipy.special import j0

sys.path.insert(0, os.path.dirname(__file__))
from peters3d_vlm import vlm_reference  # noqa: E402

from wing_sim.aero.lifting_line import rectangular_wing  # noqa: E402
from wing_sim.aero.theodorsen import theodorsen_c  # noqa: E402
from wing_sim.analysis.unsteady_lift import MOTIONS, unsteady_lift  # noqa: E402

IMG = os.path.join(os.path.dirname(__file__), "..", "docs", "img")
CONVERGED = 48          # harmonics for a converged 3D answer at k AR <= 16 (test_unsteady_lift)
ASPECT_RATIOS = (6.0, 10.0, 15.0, 20.0, 32.0)
fmt = lambda z: f"{z.real:.3f} {z.imag:+.3f}i"


def rel_diff(x, c3, c2, x_max=0.8):
    """max over x <= x_max of |c3 - c2|, relative to max |c2| (the seed's 'matches except near the tip')."""
    inner = x <= x_max
    return float(np.max(np.abs(c3 - c2)[inner]) / np.max(np.abs(c2)))


def steady_table():
    print("\n## Steady limit (pitch theta = x): wing lift coefficient C_L per rad")
    print("| AR | lifting line | VLM | M=8 chord-avg | M=8 point | M=16 point | M=32 point | M=64 point |")
    print("|---|---|---|---|---|---|---|---|")
    for ar in (6.0, 32.0):
        ll = rectangular_wing(ar, lambda eta: np.abs(eta), terms=160).lift_coefficient
        x, c, dx, _ = vlm_reference(ar, 0.0, lambda x: x)
        vlm = float(np.sum(c.real * dx))
        cells = [f"{ll:.4f}", f"{vlm:.4f} ({vlm / ll - 1:+.1%})"]
        for M, avg in ((8, True), (8, False), (16, False), (32, False), (64, False)):
            cl = unsteady_lift(ar, 0.0, harmonics=M, radial=M + 1, chord_average=avg, stations=160).lift_coefficient_3d.real
            cells.append(f"{cl:.4f} ({cl / ll - 1:+.1%})")
        print(f"| {ar:g} | " + " | ".join(cells) + " |")


def chord_averaged_2d_limit():
    """Infinite-state limit of the chord-averaged model for AR -> infinity (docs/peters3d.md §2D limit):
    C = 1/(1 + F), F = (pi k/2) J0(k)^2 + i k PV int_0^inf kappa J0(kappa)^2 / (kappa^2 - k^2) d kappa."""
    print("\n## 2D limit of the chord-averaged inflow (infinite states) against Theodorsen")
    print("| k | chord-averaged model C | Theodorsen C(k) | abs difference |")
    print("|---|---|---|---|")
    rows = []
    for k in (0.01, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0):
        A = 400.0
        pv = quad(lambda t: t * j0(t) ** 2 / (t + k), 0.0, A, weight="cauchy", wvar=k, limit=4000)[0] + 1.0 / (np.pi * A)
        F = 0.5 * np.pi * k * j0(k) ** 2 + 1j * k * pv
        cm, ct = 1.0 / (1.0 + F), complex(theodorsen_c(k))
        rows.append((k, cm, ct))
        print(f"| {k} | {fmt(cm)} | {fmt(ct)} | {abs(cm - ct):.4f} |")
    return rows


def point_load_log_growth(omega_disk=1.0):
    """Oscillating elliptic lift on the full wing (point loads): lift-weighted inflow over its steady value."""
    from wing_sim.aero.peters3d import fixed_wing_inflow

    x, w = np.polynomial.legendre.leggauss(300)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    load = np.sqrt(1.0 - x**2)
    print(f"\n## Point loads, prescribed elliptic lift at omega R / U = {omega_disk:g}: "
          "lift-weighted inflow / steady exact (1/4 of the peak lift coefficient on rho U^2 R)")
    cells = []
    for M in (4, 8, 16, 24, 32):
        wing = fixed_wing_inflow(x, w, 0.01, M, M + 1, reflection=True, chord_average=False)
        sys_ = 1j * omega_disk * wing.gain @ wing.mass + np.eye(wing.n_states)
        alpha = np.linalg.solve(sys_, wing.gain @ (wing.forcing @ load))
        lam = wing.reading @ alpha
        cells.append(f"M={M}: {fmt(np.sum(w * lam * load) / np.sum(w * load) / 0.25)}")
    print(", ".join(cells))


def unsteady_tables(ks=(0.1, 0.5)):
    results = {}
    for k in ks:
        print(f"\n## Pitch theta = x about the quarter chord, k = {k}: C_L per rad and inboard difference from strip theory")
        print("(difference: max over x <= 0.8 of |c_l,3D - c_l,2D| / max |c_l,2D|; tip: c_l,3D / c_l,2D at x = 0.95)")
        print("| AR | k AR | 2D strip C_L | VLM C_L | M=8 C_L | M=48 C_L | VLM diff | M=8 diff | M=48 diff | VLM tip | M=48 tip |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for ar in ASPECT_RATIOS:
            t0 = time.perf_counter()
            r8 = unsteady_lift(ar, k, "pitch")
            rc = unsteady_lift(ar, k, "pitch", harmonics=CONVERGED, radial=CONVERGED + 1)
            xv, cv, dxv, _ = vlm_reference(ar, k, lambda x: x)
            c2v = (r8.lift_2d[-1] / r8.x[-1]) * xv  # strip theory is linear in theta = x
            tip = lambda x, c3, c2: abs(np.interp(0.95, x, np.abs(c3)) / np.interp(0.95, x, np.abs(c2)))
            row = (ar, k * ar, r8.lift_coefficient_2d, complex(np.sum(cv * dxv)), r8.lift_coefficient_3d,
                   rc.lift_coefficient_3d, rel_diff(xv, cv, c2v), r8.relative_difference(0.8),
                   rc.relative_difference(0.8), tip(xv, cv, c2v), tip(rc.x, rc.lift_3d, rc.lift_2d))
            results[(ar, k)] = (r8, rc, (xv, cv))
            print(f"| {ar:g} | {k * ar:g} | {fmt(row[2])} | {fmt(row[3])} | {fmt(row[4])} | {fmt(row[5])} | "
                  f"{row[6]:.3f} | {row[7]:.3f} | {row[8]:.3f} | {row[9]:.2f} | {row[10]:.2f} |", flush=True)
            _ = time.perf_counter() - t0
    return results


def steady_difference_table():
    print("\n## Steady pitch theta = x: inboard difference from strip theory (k = 0)")
    print("| AR | VLM diff | M=8 diff | lifting line diff |")
    print("|---|---|---|---|")
    out = {}
    for ar in ASPECT_RATIOS:
        r = unsteady_lift(ar, 0.0, "pitch")
        xv, cv, _, _ = vlm_reference(ar, 0.0, lambda x: x)
        ll = rectangular_wing(ar, lambda eta: np.abs(eta), terms=160)
        c_ll = ll.lift_per_dynamic_pressure_m(r.x) * ar / 2.0
        out[ar] = (rel_diff(xv, cv, 2 * np.pi * xv), r.relative_difference(0.8), rel_diff(r.x, c_ll, r.lift_2d))
        print(f"| {ar:g} | {out[ar][0]:.3f} | {out[ar][1]:.3f} | {out[ar][2]:.3f} |")
    return out


def pitch_heave(k=0.5, ar=32.0):
    m = MOTIONS["pitch+heave"]
    r8 = unsteady_lift(ar, k, "pitch+heave")
    rc = unsteady_lift(ar, k, "pitch+heave", harmonics=CONVERGED, radial=CONVERGED + 1)
    xv, cv, dxv, _ = vlm_reference(ar, k, m.pitch, m.heave)
    print(f"\n## Pitch (3x - x^3)/2 + heave (15x^2 - 5x^4 + x^6)/11 (h/b = 1 per rad, in phase), AR {ar:g}, k = {k}")
    c2v = np.interp(xv, r8.x, r8.lift_2d.real) + 1j * np.interp(xv, r8.x, r8.lift_2d.imag)
    print(f"C_L: 2D {fmt(r8.lift_coefficient_2d)}, VLM {fmt(complex(np.sum(cv * dxv)))}, M=8 {fmt(r8.lift_coefficient_3d)}, "
          f"M=48 {fmt(rc.lift_coefficient_3d)}; inboard difference VLM {rel_diff(xv, cv, c2v):.3f}, "
          f"M=8 {r8.relative_difference():.3f}, M=48 {rc.relative_difference():.3f}")
    return r8, rc, (xv, cv)


def plot_case(name, r8, rc, vlm, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, sharex=True, figsize=(10, 7))
    xv, cv = vlm
    for col, part in ((0, "real"), (1, "imag")):
        g = lambda z: getattr(np.asarray(z), part)
        ax = axes[0, col]
        ax.plot(r8.x, g(r8.lift_2d), "k--", label="2D strip (Theodorsen)")
        ax.plot(xv, g(cv), "o", ms=3, color="0.4", label="vortex lattice (reference)")
        ax.plot(r8.x, g(r8.lift_3d), "b-", label=f"Peters-He M={r8.harmonics}, N={r8.radial}")
        ax.plot(rc.x, g(rc.lift_3d), "r-", label=f"Peters-He M={rc.harmonics}, N={rc.radial}")
        ax.set_ylabel(f"{'Re' if part == 'real' else 'Im'} c_l per rad")
        ax = axes[1, col]
        ax.plot(r8.x, g(r8.inflow_2d), "k--")
        ax.plot(r8.x, g(r8.inflow_3d), "b-")
        ax.plot(rc.x, g(rc.inflow_3d), "r-")
        ax.set_ylabel(f"{'Re' if part == 'real' else 'Im'} lambda_0 / U per rad")
        ax.set_xlabel("x = s / L")
    axes[0, 0].legend(fontsize=8)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(os.path.join(IMG, name), dpi=110)
    plt.close(fig)


def plot_aspect_ratios(results, k):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, len(ASPECT_RATIOS)))
    for ar, col in zip(ASPECT_RATIOS, colors):
        r8, rc, (xv, cv) = results[(ar, k)]
        for ax, part in zip(axes, ("real", "imag")):
            g = lambda z: getattr(np.asarray(z), part)
            ax.plot(rc.x, g(rc.lift_3d), "-", color=col, label=f"AR {ar:g} Peters-He M=48")
            ax.plot(xv, g(cv), "o", ms=3, color=col)
    r8 = results[(ASPECT_RATIOS[0], k)][0]
    for ax, part in zip(axes, ("real", "imag")):
        ax.plot(r8.x, getattr(r8.lift_2d, part), "k--", label="2D strip")
        ax.set_xlabel("x = s / L")
        ax.set_ylabel(f"{'Re' if part == 'real' else 'Im'} c_l per rad")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"pitch theta = x, k = {k}: lines Peters-He (M = 48), dots vortex lattice")
    fig.tight_layout()
    fig.savefig(os.path.join(IMG, f"peters3d_aspect_ratios_k{k:g}.png"), dpi=110)
    plt.close(fig)


def plot_two_d_limit(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    k = np.array([r[0] for r in rows])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(k, [r[1].real for r in rows], "b-o", label="chord-averaged Peters-He, 2D limit: Re")
    ax.plot(k, [r[1].imag for r in rows], "b--o", label="   Im")
    ax.plot(k, [r[2].real for r in rows], "k-", label="Theodorsen Re C(k)")
    ax.plot(k, [r[2].imag for r in rows], "k--", label="Theodorsen Im C(k)")
    ax.set_xscale("log")
    ax.set_xlabel("k = omega b / U")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(IMG, "peters3d_two_d_limit.png"), dpi=110)
    plt.close(fig)


def main() -> int:
    os.makedirs(IMG, exist_ok=True)
    start = time.perf_counter()
    steady_table()
    steady_difference_table()
    point_load_log_growth()
    rows = chord_averaged_2d_limit()
    plot_two_d_limit(rows)
    results = unsteady_tables()
    for ar in (6.0, 32.0):
        r8, rc, vlm = results[(ar, 0.5)]
        plot_case(f"peters3d_pitch_ar{ar:g}.png", r8, rc, vlm, f"pitch theta = x, AR {ar:g}, k = 0.5 (k AR = {0.5 * ar:g})")
    plot_aspect_ratios(results, 0.5)
    plot_aspect_ratios(results, 0.1)
    r8, rc, vlm = pitch_heave()
    plot_case("peters3d_pitch_heave_ar32.png", r8, rc, vlm, "pitch + heave, AR 32, k = 0.5")
    print(f"\n({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
