"""Energy drift of the real-time fixed-step integrator on the conservative nonlinear beam (issue 3).

The integrator measured is the Simulator's own: the compiled RK4 of `wing_sim.dynamics.kernel.FastRHS`,
with the aerodynamics and the structural damping switched off (aerodynamics=False, damping=False),
HALE wing, P = Q = 5, both nonlinear groups on. Total energy
    E = 1/2 eta_d^T M0 eta_d + 1/2 eta^T K0 eta + T4(eta, eta_d) + V4(eta)
(T4, V4 from NonlinearBeam.kinetic_energy / potential_energy, independent of the right-hand side).
Cases: the issue's large free vibration (from rest, tip deflection 2 m through bending 1, tip twist
10 deg through torsion 1) and an LCO-sized one (0.05 m, 7 deg, the 35 m/s LCO of docs/nonlinear_results.md).
Drift = E(t_end)/E0 - 1 after `periods` first-bending periods (2 pi / 2.2427 rad/s = 2.80 s each),
and the largest |E/E0 - 1| seen (sampled every 100 steps).

With --reference, the same two cases with DOP853 (rtol 1e-10, atol 1e-12) on the same right-hand side.

Usage: PYTHONPATH=. .venv/bin/python studies/nonlinear_energy_drift.py [--periods 100] [--dt 1e-3 5e-4 2.5e-4] [--reference]
"""
from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.dynamics.integrators import integrate_reference
from wing_sim.dynamics.kernel import FastRHS
from wing_sim.structure.beam_modes import bending_frequencies_rad_s
from wing_sim.structure.nonlinear import total_energy
from wing_sim.wing import load_wing


def drift(tip_deflection_m: float, tip_twist_deg: float, dt_s: float, periods: float, modes=(5, 5),
          reference: bool = False) -> dict:
    wing = load_wing("hale")
    model = build_model(wing, *modes, nonlinear_stiffness=True, nonlinear_inertia=True, damping_ratio=0.0)
    s, beam, n = model.structure, model.nonlinear, model.n_modes
    kernel = FastRHS(model, aerodynamics=False, damping=False)

    energy = lambda x: total_energy(s, beam, x[:n], x[n:2 * n])

    x = np.zeros(model.n_states)
    x[0] = tip_deflection_m / s.basis.tip_phi[0]
    x[modes[0]] = math.radians(tip_twist_deg) / s.basis.tip_theta[0]
    e0 = energy(x)
    w1 = bending_frequencies_rad_s(wing.semi_span_m, wing.ei_flap_n_m2, wing.mass_per_length_kg_m, 1)[0]
    steps = int(round(periods * 2 * math.pi / w1 / dt_s))
    zero = np.zeros(kernel.n_inputs)
    worst = 0.0
    start = time.perf_counter()
    if reference:  # DOP853 at rtol 1e-10 on the same right-hand side, sampled every 100 dt_s
        t_end = steps * dt_s
        _, X, _ = integrate_reference(lambda t, y: kernel.derivative(y, 0.0, zero), (0.0, t_end), x,
                                      t_eval=np.linspace(0.0, t_end, steps // 100 + 1), rtol=1e-10, atol=1e-12)
        worst = max(abs(energy(row) / e0 - 1.0) for row in X)
        x = X[-1]
    for k in range(0 if reference else steps):
        kernel.step(x, 0.0, zero, dt_s)
        if k % 100 == 99:
            worst = max(worst, abs(energy(x) / e0 - 1.0))
    return {"integrator": "DOP853 rtol 1e-10" if reference else "RK4", "tip_deflection_m": tip_deflection_m, "tip_twist_deg": tip_twist_deg, "dt_s": dt_s, "periods": periods,
            "steps": steps, "E0_J": e0, "drift": energy(x) / e0 - 1.0, "max_abs_deviation": worst,
            "wall_s": time.perf_counter() - start}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=float, default=100.0)
    parser.add_argument("--dt", type=float, nargs="+", default=[1e-3, 5e-4, 2.5e-4])
    parser.add_argument("--reference", action="store_true", help="also DOP853 (rtol 1e-10) on the same RHS")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = [drift(d, t, dt, args.periods) for d, t in ((2.0, 10.0), (0.05, 7.0)) for dt in args.dt]
    if args.reference:
        rows += [drift(d, t, 1e-3, args.periods, reference=True) for d, t in ((2.0, 10.0), (0.05, 7.0))]
    if args.json:
        print(json.dumps(rows))
        return
    print(f"Conservative HALE beam P=Q=5, {args.periods:g} first-bending periods")
    print("  integrator         tip m  twist deg    dt s     steps      E0 J        drift    max|dE/E0|  wall s")
    for r in rows:
        dt = "adaptive" if r["integrator"] != "RK4" else f"{r['dt_s']:7.1e}"
        print(f"  {r['integrator']:17s}  {r['tip_deflection_m']:5.2f}  {r['tip_twist_deg']:8.1f}  {dt:>8s}  {r['steps']:7d}  "
              f"{r['E0_J']:10.4f}  {r['drift']:+.3e}  {r['max_abs_deviation']:.3e}  {r['wall_s']:6.1f}")


if __name__ == "__main__":
    main()
