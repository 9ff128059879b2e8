"""Energy conservation of the conservative nonlinear beam (no aero, no damping), issue 3.

Free vibration of the HALE wing from rest at tip deflection 2 m (first bending mode) and tip twist
10 deg (first torsion mode), P = Q = 5, with the linear M0, K0 of wing_sim.structure.galerkin plus the
nonlinear terms of wing_sim.structure.nonlinear. Reports the relative drift of the total energy
E = 1/2 eta_d^T (M0 + M4(eta)) eta_d + 1/2 eta^T K0 eta + T4-free V4(eta) for
  - scipy solve_ivp DOP853 (rtol 1e-12, atol 1e-14 m), the reference integrator, and
  - classical RK4 at a fixed step (default 1 ms), the real-time integrator's family.

Usage: PYTHONPATH=. .venv/bin/python studies/energy_conservation.py [--periods 100] [--dt 1e-3]
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from wing_sim.structure.galerkin import build_structure, natural_frequencies_rad_s
from wing_sim.structure.nonlinear import NonlinearBeam, total_energy
from wing_sim.wing import load_wing


def free_beam(wing_name="hale", n_bending=5, n_torsion=5, tip_deflection_m=2.0, tip_twist_rad=np.radians(10.0),
              stiffness=True, inertia=True):
    """Structure, NonlinearBeam, initial state y0 = [eta, eta_d] and right-hand side of the free beam."""
    wing = load_wing(wing_name)
    structure = build_structure(wing, n_bending, n_torsion, damping_ratio=0.0)
    beam = NonlinearBeam(wing, structure.basis, stiffness=stiffness, inertia=inertia)
    n, P = structure.n_modes, n_bending
    m0, k0 = structure.mass, structure.stiffness
    eta0 = np.zeros(n)
    eta0[0] = tip_deflection_m / structure.basis.tip_phi[0]
    eta0[P] = tip_twist_rad / structure.basis.tip_theta[0]
    y0 = np.concatenate([eta0, np.zeros(n)])

    def rhs(t, y):
        eta, eta_d = y[:n], y[n:]
        acc = np.linalg.solve(m0 + beam.inertia_matrix(eta), -(k0 @ eta) - beam.forces(eta, eta_d))
        return np.concatenate([eta_d, acc])

    energy = lambda y: total_energy(structure, beam, y[:n], y[n:])

    return structure, beam, y0, rhs, energy


def tangent_frequencies_rad_s(structure, beam, eta, step=1e-6):
    """sqrt of the eigenvalues of K0 + d forces/d eta against M0 + M4(eta), rad/s (negative: sign kept)."""
    n = structure.n_modes
    zero = np.zeros(n)
    jac = np.column_stack([(beam.forces(eta + step * e, zero) - beam.forces(eta - step * e, zero)) / (2 * step)
                           for e in np.eye(n)])
    w2 = np.linalg.eigvals(np.linalg.solve(structure.mass + beam.inertia_matrix(eta), structure.stiffness + jac)).real
    return np.sort(np.sign(w2) * np.sqrt(np.abs(w2)))


def rk4(rhs, y0, dt, steps, every=1):
    """Classical 4th-order Runge-Kutta at a fixed step dt (s); returns states every `every` steps."""
    y = np.array(y0, dtype=float)
    out = [y.copy()]
    for i in range(1, steps + 1):
        k1 = rhs(0.0, y)
        k2 = rhs(0.0, y + 0.5 * dt * k1)
        k3 = rhs(0.0, y + 0.5 * dt * k2)
        k4 = rhs(0.0, y + dt * k3)
        y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if i % every == 0:
            out.append(y.copy())
    return np.array(out)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=float, default=100.0, help="first-bending periods")
    parser.add_argument("--dt", type=float, nargs="+", default=[1e-3], help="RK4 step(s), s")
    parser.add_argument("--rtol", type=float, default=1e-12)
    parser.add_argument("--modes", type=int, nargs=2, default=(5, 5), metavar=("P", "Q"))
    parser.add_argument("--skip-rk4", action="store_true")
    args = parser.parse_args(argv)

    structure, beam, y0, rhs, energy = free_beam(n_bending=args.modes[0], n_torsion=args.modes[1])
    omega = natural_frequencies_rad_s(structure)
    duration = args.periods * 2 * np.pi / 2.243
    e0 = energy(y0)
    print(f"P, Q = {args.modes}; frequencies {np.round(omega, 3)} rad/s; duration {duration:.1f} s")
    print(f"E0 = {e0:.9e} J (nonlinear part {beam.kinetic_energy(y0[:structure.n_modes], y0[structure.n_modes:]) + beam.potential_energy(y0[:structure.n_modes]):.6e} J)")

    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, duration), y0, method="DOP853", rtol=args.rtol, atol=1e-14, dense_output=False,
                    t_eval=np.linspace(0.0, duration, 2001))
    wall = time.perf_counter() - t0
    drift = np.array([energy(y) for y in sol.y.T]) / e0 - 1.0
    print(f"DOP853 rtol {args.rtol:g}: {sol.t.size} samples, {sol.nfev} evaluations, {wall:.1f} s wall; "
          f"max |E/E0 - 1| = {np.max(np.abs(drift)):.3e}, final {drift[-1]:+.3e}")

    n = structure.n_modes
    top = max(tangent_frequencies_rad_s(structure, beam, y[:n])[-1] for y in sol.y.T[::10])
    print(f"highest tangent (instantaneous linearised) frequency along the orbit: {top:.1f} rad/s")
    for dt in [] if args.skip_rk4 else args.dt:
        steps = int(round(duration / dt))
        every = max(1, steps // 2000)
        t0 = time.perf_counter()
        ys = rk4(rhs, y0, dt, steps, every)
        wall = time.perf_counter() - t0
        drift = np.array([energy(y) for y in ys]) / e0 - 1.0
        print(f"RK4 dt {dt:g} s (omega_max dt = {top * dt:.3f}): {steps} steps, {wall:.1f} s wall; "
              f"max |E/E0 - 1| = {np.max(np.abs(drift)):.3e}, final {drift[-1]:+.3e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
