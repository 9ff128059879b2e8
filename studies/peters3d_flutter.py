"""hale flutter with Peters-He 3D inflow next to Wagner and the seed's 32.78 m/s (docs/peters3d.md).

For each model: the flutter speed found by the lead's solver (first crossing of the critical damping
on the grid, refined by Brent), the frequency, the divergence speed, and the sign of the critical
damping on the grid (+ = some oscillatory root unstable), which shows where the 3D model's torsion
branch is unstable at low speed; then the convergence in M up to 72, and the quasi-steady trailed-wake
shortcut (Theodorsen sections + steady 3D downwash). Run from the repository
root (about 15 minutes):

    PYTHONPATH=. .venv/bin/python studies/peters3d_flutter.py
"""
from __future__ import annotations

import time

import numpy as np
from scipy.optimize import fsolve

from wing_sim.aero.peters3d import fixed_wing_inflow
from wing_sim.aero.strip import noncirculatory_loads, strip_geometry
from wing_sim.aero.theodorsen import theodorsen_c
from wing_sim.analysis.flutter import critical_damping, flutter_analysis
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.structure.galerkin import build_structure
from wing_sim.wing import load_wing

SPEEDS = np.arange(2.0, 60.5, 2.0)
CASES = [
    ("wagner", {}),
    ("peters3d", dict(harmonics=8, radial=9)),
    ("peters3d", dict(harmonics=8, radial=9, reflection=False)),
    ("peters3d", dict(harmonics=8, radial=9, chord_average=False)),
    ("peters3d", dict(harmonics=16, radial=17)),
    ("peters3d", dict(harmonics=24, radial=25)),
    ("peters3d", dict(harmonics=32, radial=33)),
    ("peters3d", dict(harmonics=40, radial=41)),
]


def main() -> int:
    wing = load_wing("hale")
    print(f"hale, P = Q = 1, speeds {SPEEDS[0]:g}..{SPEEDS[-1]:g} m/s step {SPEEDS[1] - SPEEDS[0]:g}; seed: Wagner 32.99, "
          "3D Peters (M = 8, N = 9) 32.78 m/s")
    print("| model | options | states | flutter m/s | rad/s | divergence m/s | critical damping sign on the grid |")
    print("|---|---|---|---|---|---|---|")
    for damping in (None, 0.01):
        for aero, opts in CASES:
            t0 = time.perf_counter()
            model = build_model(wing, 1, 1, aero_model=aero, damping_ratio=damping, **opts)
            res = flutter_analysis(model, SPEEDS, track=False)
            signs = "".join("+" if critical_damping(model, U)[0] > 0.0 else "-" for U in SPEEDS)
            f = lambda v: "none" if v is None else f"{v:.2f}"
            label = ", ".join(f"{k}={v}" for k, v in opts.items()) + ("" if damping is None else f", zeta={damping}")
            print(f"| {aero} | {label} | {model.n_aero_states} | {f(res.flutter_speed_mps)} | "
                  f"{f(res.flutter_frequency_rad_s)} | {f(res.divergence_speed_mps)} | `{signs}` |"
                  f" <!-- {time.perf_counter() - t0:.0f} s -->", flush=True)
    convergence(wing)
    quasi_steady_trailed(wing)
    return 0


def convergence(wing) -> None:
    """Flutter speed against M (N = M + 1) up to M = 72, on the bracket 20..42 m/s only (~8 min)."""
    print("\nConvergence in M (speeds 20..42 m/s; the low-speed branch is not re-checked here)\n")
    print("| M | states | flutter m/s | rad/s |")
    print("|---|---|---|---|")
    for M in (8, 16, 24, 32, 40, 48, 56, 64, 72):
        model = build_model(wing, 1, 1, aero_model="peters3d", harmonics=M, radial=M + 1)
        res = flutter_analysis(model, np.arange(20.0, 42.5, 2.0), track=False, tol_mps=1e-3)
        f = lambda v: "none" if v is None else f"{v:.2f}"
        print(f"| {M} | {model.n_aero_states} | {f(res.flutter_speed_mps)} | {f(res.flutter_frequency_rad_s)} |", flush=True)


def quasi_steady_trailed(wing) -> None:
    """Flutter of Theodorsen sections under the *steady* Peters-He trailed-wake downwash (P = Q = 1).

    The classical low-frequency shortcut (lifting line + C(k)): c_l = 2 pi C(k) (w/U - H (b/L) c_l)
    with H the steady inflow operator (reading . L . forcing) of `fixed_wing_inflow`; solved for
    det D(U, omega) = 0 from the strip solution. H = 0 is exact-Theodorsen strip theory.
    """
    st = build_structure(wing, 1, 1)
    basis = st.basis
    g = strip_geometry(basis, (), wing.air_density_kg_m3)
    Mq, Cnc, Knc, _ = noncirculatory_loads(g, ())
    poly = lambda c, U: c[0] + U * c[1] + U * U * c[2]
    L, b, rho = basis.length_m, basis.semi_chord_m, wing.air_density_kg_m3

    def det(x, H):
        U, om = x
        C = theodorsen_c(om * b / U)
        w_per_eta = (1j * om * g.downwash_eta_d[0] + U * g.downwash_eta[1]) / U
        cl = np.linalg.solve(np.eye(H.shape[0]) + 2 * np.pi * C * (b / L) * H, 2 * np.pi * C * w_per_eta)
        D = (-om * om * (st.mass - poly(Mq, U)) + 1j * om * (st.damping - poly(Cnc, U))
             + st.stiffness - poly(Knc, U) - g.lift_projection @ (rho * U * U * b * cl))
        d = np.linalg.det(D)
        return [d.real, d.imag]

    print("\nTheodorsen sections + steady trailed wake (quasi-steady 3D correction)\n")
    print("| H from | flutter m/s | rad/s |")
    print("|---|---|---|")
    for M in (0, 4, 8, 16, 32):
        if M == 0:
            H, label = np.zeros((basis.s_m.size,) * 2), "none (strip theory)"
        else:
            fw = fixed_wing_inflow(basis.s_m / L, basis.weight_m / L, b / L, M, M + 1)
            H, label = fw.reading @ fw.gain @ fw.forcing, f"Peters-He steady, M = {M}"
        U, om = fsolve(det, [33.5, 21.5], args=(H,), xtol=1e-12)
        print(f"| {label} | {U:.2f} | {om:.2f} |")


if __name__ == "__main__":
    raise SystemExit(main())
