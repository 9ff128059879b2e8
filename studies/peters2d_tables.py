"""Peters 2D finite-state inflow: the tables and plots of docs/peters2d.md (issue 4).

  1. lift deficiency C_N(k) of the N-state model against Theodorsen's C(k), k in [0.01, 2];
  2. typical section (config typical_section): flutter speed for N = 2..14 next to the seed's Table 4,
     with Wagner (Jones) and exact Theodorsen (determinant method) references;
  3. hale, P = Q = 1: flutter speed for N = 2..8, Z = 1..6 next to the seed's Table 5, for the
     default strip loads and for the all-mid-point reading (loads="midpoint");
  4. hale, P = Q = 3: the same grid (strip loads);
  5. aerodynamic state counts (seed Table 7);
  6. eigenvalue magnitudes that bound a fixed-step integrator (hale, U = 40 m/s).

Usage: PYTHONPATH=. .venv/bin/python studies/peters2d_tables.py [--out docs/img] [--quick]
Prints markdown tables; writes docs/img/peters2d_*.png. --quick skips the P = Q = 3 grid.
"""
from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
from scipy.optimize import fsolve

from wing_sim.aero.peters2d import MAX_STATES, inflow_matrices, lift_deficiency
from wing_sim.aero.strip import noncirculatory_loads, quasi_steady_loads, strip_geometry
from wing_sim.aero.theodorsen import theodorsen_c
from wing_sim.analysis.flutter import critical_damping, flutter_analysis
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.structure.galerkin import build_structure
from wing_sim.wing import WingFileError, load_wing, wing_from_dict

# seed (Modaress-Aval et al. 2019) Table 4: typical section, Peters 2D, N = 2..12; Wagner 50.07 m/s
SEED_TABLE4 = {2: 45.96, 3: 52.42, 4: 50.58, 5: 50.34, 6: 49.68, 7: 49.89, 8: 50.04, 9: 50.19, 10: 50.02,
               11: 50.55, 12: 48.90}
SEED_WAGNER_SECTION = 50.07
# seed Table 5: hale, rows N = 2..8, columns Z = 1..6; Wagner 32.99 m/s (Table 6)
SEED_TABLE5 = {
    2: (30.40, 30.86, 30.92, 30.95, 30.96, 30.96), 3: (34.91, 36.32, 36.45, 36.49, 36.51, 36.52),
    4: (30.95, 33.12, 33.41, 33.50, 33.55, 33.57), 5: (30.66, 32.69, 32.98, 33.07, 33.12, 33.14),
    6: (31.12, 32.73, 32.95, 33.02, 33.06, 33.07), 7: (31.38, 33.00, 33.22, 33.29, 33.32, 33.34),
    8: (31.46, 33.17, 33.39, 33.46, 33.49, 33.51)}
SEED_WAGNER_HALE = 32.99
SEED_TABLE7 = {"Wagner (P = Q = 1)": 4, "2D Peters (N = 8, Z = 5)": 40, "3D Peters (M = 8, N = 9)": 45}

LBF_N, FT_M = 4.4482216152605, 0.3048
K_GRID = np.geomspace(0.01, 2.0, 400)


def typical_section():
    """The typical_section preset; until it exists, seed Table 2 with the imperial springs."""
    try:
        return load_wing("typical_section")
    except WingFileError:
        return wing_from_dict(dict(kind="typical_section", name="typical_section(seed Table 2, imperial)",
                                   semi_chord_m=1.83 / 2, mass_kg_m=19.62, inertia_cg_kg_m=4.1021,
                                   plunge_stiffness_n_m2=134.47 * LBF_N / FT_M,
                                   pitch_stiffness_n_rad=1891.0 * LBF_N * FT_M, air_density_kg_m3=0.0889,
                                   elastic_axis_a=-0.2, cg_aft_of_ea_semichords=0.1))


def flutter(model, speeds):
    """(flutter speed m/s or None, frequency rad/s or None, unstable at the lowest speed?)."""
    low_unstable = critical_damping(model, speeds[0])[0] > 0.0
    res = flutter_analysis(model, speeds, track=False)
    return res.flutter_speed_mps, res.flutter_frequency_rad_s, low_unstable


def theodorsen_flutter(structure, rho_kg_m3, guess_speed, guess_omega):
    """Flutter (U m/s, omega rad/s) with Theodorsen's exact C(k) in strip theory: det = 0 (independent of Peters)."""
    st = structure
    g = strip_geometry(st.basis, (), rho_kg_m3)
    Mq, Cnc, Knc, _ = noncirculatory_loads(g, ())
    poly = lambda L, U: L[0] + U * L[1] + U * U * L[2]

    def residual(x):
        U, w = x
        Cqs, Kqs, _ = quasi_steady_loads(g, theodorsen_c(w * st.basis.semi_chord_m / U))
        D = (-w * w * (st.mass - poly(Mq, U)) + 1j * w * (st.damping - poly(Cnc, U) - poly(Cqs, U))
             + st.stiffness - poly(Knc, U) - poly(Kqs, U))
        d = np.linalg.det(D)
        return [d.real, d.imag]

    U, w = fsolve(residual, [guess_speed, guess_omega], xtol=1e-12)
    return float(U), float(w)


def md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def fmt(u, low_unstable=False):
    if low_unstable:
        return "unstable at 1 m/s"
    return "—" if u is None else f"{u:.2f}"


def study_lift_deficiency(out: Path, plt):
    C = theodorsen_c(K_GRID)
    rows, errs = [], []
    for N in range(1, MAX_STATES + 1):
        e = np.abs(lift_deficiency(K_GRID, N) - C)
        A, _, _ = inflow_matrices(N)
        errs.append(e.max())
        rows.append((N, f"{e.max():.4f}", f"{K_GRID[e.argmax()]:.3f}", f"{np.abs(lift_deficiency(0.143, N)[0] - theodorsen_c(0.143)):.4f}",
                     f"{lift_deficiency(1e6, N)[0].real:.5f}", f"{np.linalg.cond(A):.2e}"))
    print("\n### Lift deficiency: max |C_N(k) - C(k)| over k in [0.01, 2]\n")
    print(md_table(["N", "max error", "at k", "error at k = 0.143", "C_N(k -> inf) (exact 0.5)", "cond(A)"], rows))
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ax[0].plot(C.real, C.imag, "k", lw=2.5, label="Theodorsen C(k)")
    for N in (2, 4, 8, 12):
        cn = lift_deficiency(K_GRID, N)
        ax[0].plot(cn.real, cn.imag, label=f"Peters N = {N}")
    ax[0].set(xlabel="Re C", ylabel="Im C", title="lift deficiency, k = 0.01 ... 2")
    ax[0].legend()
    for N in (2, 4, 6, 8, 10, 12):
        ax[1].loglog(K_GRID, np.abs(lift_deficiency(K_GRID, N) - C), label=f"N = {N}")
    ax[1].set(xlabel="k = omega b / U", ylabel="|C_N(k) - C(k)|", title="error against Theodorsen")
    ax[1].legend(ncol=2)
    fig.tight_layout()
    fig.savefig(out / "peters2d_lift_deficiency.png", dpi=110)
    plt.close(fig)


def study_section(out: Path, plt):
    sec = typical_section()
    speeds = np.arange(1.0, 131.0, 1.0)
    wag, wag_w, _ = flutter(build_model(sec, aero_model="wagner"), speeds)
    theo, theo_w = theodorsen_flutter(build_structure(sec), sec.air_density_kg_m3, wag, wag_w)
    print(f"\n### Typical section `{sec.name}`\n")
    print(f"Wagner (Jones) {wag:.3f} m/s at {wag_w:.3f} rad/s (k = {wag_w * sec.semi_chord_m / wag:.4f}); "
          f"exact Theodorsen {theo:.3f} m/s at {theo_w:.3f} rad/s. Seed: Wagner {SEED_WAGNER_SECTION} m/s.\n")
    rows, ours, seed = [], [], []
    for N in range(2, MAX_STATES + 1):
        u, w, low = flutter(build_model(sec, aero_model="peters2d", states=N), speeds)
        s = SEED_TABLE4.get(N)
        ours.append(u / wag)
        seed.append(s / SEED_WAGNER_SECTION if s else np.nan)
        rows.append((N, fmt(u, low), f"{w:.3f}", f"{100 * (u - wag) / wag:+.2f}", f"{100 * (u - theo) / theo:+.2f}",
                     s if s else "", f"{100 * (s - SEED_WAGNER_SECTION) / SEED_WAGNER_SECTION:+.2f}" if s else ""))
    print(md_table(["N", "U_F m/s", "omega_F rad/s", "vs Wagner %", "vs Theodorsen %", "seed U_F", "seed vs its Wagner %"],
                   rows))
    Ns = np.arange(2, MAX_STATES + 1)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(Ns, ours, "o-", label=f"this model / its Wagner ({wag:.2f} m/s)")
    ax.plot(Ns, seed, "s--", label=f"seed Table 4 / its Wagner ({SEED_WAGNER_SECTION} m/s)")
    ax.axhline(theo / wag, color="k", lw=0.8, label="exact Theodorsen / Wagner")
    ax.axhspan(0.99, 1.01, color="0.9")
    ax.set(xlabel="inflow states N", ylabel="flutter speed / Wagner flutter speed",
           title="typical section: Peters 2D flutter speed vs N")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "peters2d_section_flutter.png", dpi=110)
    plt.close(fig)


def hale_grid(hale, PQ, loads, speeds):
    grid = {}
    for N in range(2, 9):
        for Z in range(1, 7):
            m = build_model(hale, PQ, PQ, aero_model="peters2d", states=N, elements=Z, loads=loads)
            grid[N, Z] = flutter(m, speeds)
    return grid


def print_grid(grid, with_seed):
    rows = []
    for N in range(2, 9):
        row = [N]
        for Z in range(1, 7):
            u, _, low = grid[N, Z]
            cell = fmt(u, low)
            if with_seed and u is not None and not low:
                cell += f" ({SEED_TABLE5[N][Z - 1]:.2f}, {u - SEED_TABLE5[N][Z - 1]:+.2f})"
            row.append(cell)
        rows.append(row)
    head = ["N"] + [f"Z = {Z}" + (" (seed, diff)" if with_seed else "") for Z in range(1, 7)]
    print(md_table(head, rows))


def study_hale(out: Path, plt, quick: bool):
    hale = load_wing("hale")
    speeds = np.arange(1.0, 61.0, 1.0)
    wag = {PQ: flutter(build_model(hale, PQ, PQ, aero_model="wagner"), speeds) for PQ in (1, 3)}
    print("\n### hale, P = Q = 1 (strip loads, the default)\n")
    print(f"Wagner: {wag[1][0]:.3f} m/s at {wag[1][1]:.3f} rad/s (seed {SEED_WAGNER_HALE}); "
          f"P = Q = 3: {wag[3][0]:.3f} m/s at {wag[3][1]:.3f} rad/s.\n")
    grid = hale_grid(hale, 1, "strip", speeds)
    print_grid(grid, True)
    diffs = np.array([grid[N, Z][0] - SEED_TABLE5[N][Z - 1] for N in range(2, 9) for Z in range(1, 7)])
    corner = grid[8, 5][0]
    print(f"\nmax |ours - seed| over the 42 cells: {np.abs(diffs).max():.3f} m/s; corner N = 8, Z = 5: "
          f"{corner:.3f} m/s, {100 * (corner - wag[1][0]) / wag[1][0]:+.2f} % from our Wagner, "
          f"{100 * (corner - SEED_WAGNER_HALE) / SEED_WAGNER_HALE:+.2f} % from the seed's Wagner.")
    rows = []
    for N in (8, 10, 12):
        cells = [fmt(flutter(build_model(hale, 1, 1, aero_model="peters2d", states=N, elements=Z), speeds)[0])
                 for Z in (5, 10, 20)]
        rows.append([N] + cells)
    print("\nbeyond the seed's grid (P = Q = 1):\n")
    print(md_table(["N", "Z = 5", "Z = 10", "Z = 20"], rows))
    theo = theodorsen_flutter(build_structure(hale, 1, 1), hale.air_density_kg_m3, wag[1][0], wag[1][1])
    print(f"\nexact Theodorsen strip theory (determinant, P = Q = 1): {theo[0]:.3f} m/s at {theo[1]:.3f} rad/s "
          f"(k = {theo[1] * hale.semi_chord_m / theo[0]:.3f}).")
    print("\n### hale, P = Q = 1, loads = \"midpoint\" (every load at the element mid-point, lumped)\n")
    mid = hale_grid(hale, 1, "midpoint", speeds)
    print_grid(mid, True)

    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    Zs = np.arange(1, 7)
    for N, colour in zip((2, 5, 8), ("C0", "C1", "C2")):
        ax[0].plot(Zs, [grid[N, Z][0] for Z in Zs], "o-", color=colour, label=f"N = {N} strip loads")
        ax[0].plot(Zs, SEED_TABLE5[N], "x", color=colour, ms=10, label=f"N = {N} seed Table 5")
        ax[0].plot(Zs, [mid[N, Z][0] for Z in Zs], ":", color=colour, label=f"N = {N} all mid-point")
    ax[0].axhline(wag[1][0], color="k", lw=0.8, label="Wagner (this code)")
    ax[0].set(xlabel="spanwise elements Z", ylabel="flutter speed, m/s", title="hale, P = Q = 1")
    ax[0].legend(fontsize=7, ncol=2)
    Ns = np.arange(2, 9)
    ax[1].plot(Ns, [grid[N, 5][0] for N in Ns], "o-", label="this code, Z = 5")
    ax[1].plot(Ns, [SEED_TABLE5[N][4] for N in Ns], "x", ms=10, label="seed Table 5, Z = 5")
    ax[1].axhline(wag[1][0], color="k", lw=0.8, label="Wagner (this code)")
    ax[1].axhline(SEED_WAGNER_HALE, color="k", ls="--", lw=0.8, label="Wagner (seed)")
    ax[1].set(xlabel="inflow states N", ylabel="flutter speed, m/s", title="hale, Z = 5 (seed Fig. 9)")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "peters2d_hale_flutter.png", dpi=110)
    plt.close(fig)

    if not quick:
        print("\n### hale, P = Q = 3 (strip loads)\n")
        grid3 = hale_grid(hale, 3, "strip", speeds)
        print_grid(grid3, False)
        m = build_model(hale, 3, 3, aero_model="peters2d", states=8, elements=1)
        ev = np.linalg.eigvals(m.linear_system(1.0).A)
        k = np.argmax(np.where(np.abs(ev.imag) > 1e-6, ev.real, -np.inf))
        print(f"\nN = 8, Z = 1 at 1 m/s: least stable root {ev[k].real:+.4f} {abs(ev[k].imag):+.2f}j 1/s.")
    return hale


def study_counts(hale):
    no_flap = dataclasses.replace(hale, flaps=())
    rows = [("Wagner, P = Q = 1, no flap", build_model(no_flap, aero_model="wagner").n_aero_states,
             SEED_TABLE7["Wagner (P = Q = 1)"]),
            ("Wagner, P = Q = 1, with the hale aileron", build_model(hale, aero_model="wagner").n_aero_states, ""),
            ("Peters 2D, N = 8, Z = 5", build_model(hale, aero_model="peters2d", states=8, elements=5).n_aero_states,
             SEED_TABLE7["2D Peters (N = 8, Z = 5)"]),
            ("Peters-He 3D, M = 8 (other module)", "", SEED_TABLE7["3D Peters (M = 8, N = 9)"])]
    print("\n### Aerodynamic states (seed Table 7)\n")
    print(md_table(["model", "states here", "seed"], rows))


def rk4_max_step(eigenvalues):
    """Largest fixed step h (s) with every h*lambda inside the RK4 stability region |R(z)| <= 1."""
    R = lambda z: np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)
    lo, hi = 0.0, 10.0 / np.abs(eigenvalues).max()
    for _ in range(60):
        h = 0.5 * (lo + hi)
        stable = np.all(R(h * eigenvalues[eigenvalues.real < 0]) <= 1.0 + 1e-12)
        lo, hi = (h, hi) if stable else (lo, h)
    return lo


def study_time_step(hale, out: Path, plt):
    U = 40.0
    print(f"\n### Eigenvalues that bound a fixed step (hale, U = {U:.0f} m/s)\n")
    rows = []
    for N, Z, PQ in ((8, 5, 1), (8, 5, 3), (8, 5, 5), (5, 5, 1), (12, 5, 1)):
        m = build_model(hale, PQ, PQ, aero_model="peters2d", states=N, elements=Z)
        aero = np.linalg.eigvals(m.aero_at(U).A)
        full = np.linalg.eigvals(m.linear_system(U).A)
        rows.append((N, Z, PQ, f"{np.abs(aero).max():.1f}", f"{np.abs(full).max():.1f}",
                     f"{1e3 * rk4_max_step(full):.3f}"))
    m = build_model(hale, 1, 1, aero_model="wagner")
    full = np.linalg.eigvals(m.linear_system(U).A)
    rows.append(("Wagner", "", 1, f"{np.abs(np.linalg.eigvals(m.aero_at(U).A)).max():.1f}",
                 f"{np.abs(full).max():.1f}", f"{1e3 * rk4_max_step(full):.3f}"))
    print(md_table(["N", "Z", "P = Q", "max abs eig, aero block A (1/s)", "max abs eig, full A(U) (1/s)",
                    "RK4 max stable step (ms)"], rows))
    fig, ax = plt.subplots(figsize=(7, 4))
    for N, marker in ((5, "s"), (8, "o"), (12, "^")):
        ev = np.linalg.eigvals(build_model(hale, 1, 1, aero_model="peters2d", states=N, elements=5).linear_system(U).A)
        ax.plot(ev.real, ev.imag, marker, mfc="none", label=f"Peters 2D N = {N}, Z = 5")
    ax.plot(full.real, full.imag, "kx", label="Wagner")
    ax.set(xlabel="Re lambda, 1/s", ylabel="Im lambda, 1/s", xscale="symlog",
           title=f"hale, P = Q = 1, eigenvalues of A(U) at U = {U:.0f} m/s")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "peters2d_eigenvalues.png", dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/img", help="directory for the plots")
    parser.add_argument("--quick", action="store_true", help="skip the P = Q = 3 grid")
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    study_lift_deficiency(out, plt)
    study_section(out, plt)
    hale = study_hale(out, plt, args.quick)
    study_counts(hale)
    study_time_step(hale, out, plt)
    print(f"\n({time.time() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
