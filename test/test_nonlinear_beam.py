"""Nonlinear beam terms (wing_sim.structure.nonlinear) against independent quadrature of the field energies.

The reference energies are written here from the field expressions of the energies (docs/model.md, "Structure"),
    T4 = 1/2 int [ m u_t^2 + j3 v'^2 v_t'^2 ] ds,  u_t(s) = -int_0^s v' v_t' ds,
    V4 = 1/2 int [ D33 v'^2 v''^2 + (D22 - D33) phi^2 v''^2 ] ds,
on a uniform grid with (cumulative) Simpson rules and beam_modes shapes, not the module's tensors or
its Gauss stations. Lagrange's terms d/dt dT/d eta_d - dT/d eta + dV/d eta come from complex-step
first derivatives and a 5-point stencil for the d/dt part (exact for these polynomials).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson, simpson, solve_ivp

from wing_sim.structure.beam_modes import bending_shapes, torsion_shapes
from wing_sim.structure.galerkin import build_structure
from wing_sim.structure.modal_basis import wing_basis
from wing_sim.structure.nonlinear import NonlinearBeam, total_energy
from wing_sim.wing import TypicalSection, load_wing

HALE = load_wing("hale")
# a variant with rotary flap inertia and a different chord stiffness, so the j3 and D22 terms are exercised
HALE_J3 = dataclasses.replace(HALE, flap_rotary_inertia_kg_m=0.05, ei_chord_n_m2=1.0e5)


class FieldEnergies:
    """Exact 4th-order energies of v = Phi q, phi = Theta p on a uniform grid (complex-safe)."""

    def __init__(self, wing, P, Q, points=6001):
        self.P = P
        L = wing.semi_span_m
        self.s = np.linspace(0.0, L, points)
        self.d1 = bending_shapes(self.s, L, P, 1)
        self.d2 = bending_shapes(self.s, L, P, 2)
        self.th = torsion_shapes(self.s, L, Q, 0)
        self.m, self.j3 = wing.mass_per_length_kg_m, wing.flap_rotary_inertia_kg_m
        self.d33, self.d22 = wing.ei_flap_n_m2, wing.ei_chord_n_m2

    def _int(self, f, cumulative=False):
        if np.iscomplexobj(f):
            return self._int(f.real, cumulative) + 1j * self._int(f.imag, cumulative)
        if cumulative:
            return cumulative_simpson(f, x=self.s, initial=0.0)
        return simpson(f, x=self.s)

    def kinetic(self, eta, eta_d):
        q, qd = eta[: self.P], eta_d[: self.P]
        v1, v1d = self.d1 @ q, self.d1 @ qd
        u_t = -self._int(v1 * v1d, cumulative=True)
        return 0.5 * self._int(self.m * u_t**2 + self.j3 * v1**2 * v1d**2)

    def potential(self, eta):
        q, p = eta[: self.P], eta[self.P:]
        v1, v2, phi = self.d1 @ q, self.d2 @ q, self.th @ p
        return 0.5 * self._int(self.d33 * v1**2 * v2**2 + (self.d22 - self.d33) * phi**2 * v2**2)


def complex_gradient(f, x, h=1e-30):
    """Gradient of a real-analytic scalar function by complex step (no subtractive error)."""
    grad = np.empty(x.size)
    for k in range(x.size):
        xc = x.astype(complex)
        xc[k] += 1j * h
        grad[k] = f(xc).imag / h
    return grad


def stencil5(g, eps):
    """d/de g(e) at 0 by the 5-point central stencil (exact for polynomials of degree <= 4)."""
    return (-g(2 * eps) + 8 * g(eps) - 8 * g(-eps) + g(-2 * eps)) / (12 * eps)


def random_state(basis, rng, tip_deflection_m=2.0, tip_twist_rad=np.radians(10.0)):
    """eta, eta_d, eta_dd with tip deflection and twist of the given size, modes decaying like 1/k^2."""
    P, Q = basis.n_bending, basis.n_torsion
    k = np.arange(1, P + 1)
    q = rng.normal(size=P) / k**2
    q *= tip_deflection_m / abs(basis.tip_phi @ q)
    j = np.arange(1, Q + 1)
    p = rng.normal(size=Q) / j**2
    p *= tip_twist_rad / abs(basis.tip_theta @ p)
    eta = np.concatenate([q, p])
    omega = np.concatenate([2.2 * (2 * k - 1) ** 2, 31.0 * (2 * j - 1)])  # ~ modal frequencies, rad/s
    eta_d = omega * eta * rng.normal(size=P + Q)
    eta_dd = omega**2 * eta * rng.normal(size=P + Q)
    return eta, eta_d, eta_dd


def lagrange_terms(field, eta, eta_d, eta_dd):
    """(inertia part, stiffness part, mass matrix) of Lagrange's equations from the field energies."""
    n = eta.size
    dt_deta = complex_gradient(lambda x: field.kinetic(x, eta_d), eta)
    dt_detad = lambda e, ed: complex_gradient(lambda x: field.kinetic(e, x), ed)
    scale = 1e-3
    ddt = stencil5(lambda e: dt_detad(eta + e * eta_d, eta_d + e * eta_dd), scale)
    mass = np.column_stack([stencil5(lambda e: dt_detad(eta, eta_d + e * np.eye(n)[k]), scale) for k in range(n)])
    dv_deta = complex_gradient(field.potential, eta)
    return ddt - dt_deta, dv_deta, mass


def rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


@pytest.mark.parametrize("wing", [HALE, HALE_J3], ids=["hale", "hale_j3"])
@pytest.mark.parametrize("modes", [3, 5])
def test_forces_match_lagrange_equations_of_field_energies(wing, modes):
    basis = wing_basis(wing, modes, modes)
    field = FieldEnergies(wing, modes, modes)
    full = NonlinearBeam(wing, basis)
    inertia_only = NonlinearBeam(wing, basis, stiffness=False)
    stiffness_only = NonlinearBeam(wing, basis, inertia=False)
    rng = np.random.default_rng(modes)
    for _ in range(2):
        eta, eta_d, eta_dd = random_state(basis, rng)
        inertia_ref, stiffness_ref, mass_ref = lagrange_terms(field, eta, eta_d, eta_dd)
        # each group separately, so a small group cannot hide behind a large one
        assert rel(inertia_only.inertia_matrix(eta) @ eta_dd + inertia_only.forces(eta, eta_d), inertia_ref) < 1e-6
        assert rel(stiffness_only.forces(eta, eta_d), stiffness_ref) < 1e-6
        assert rel(full.inertia_matrix(eta), mass_ref) < 1e-6
        assert rel(full.inertia_matrix(eta) @ eta_dd + full.forces(eta, eta_d), inertia_ref + stiffness_ref) < 1e-6
        # the velocity-squared (nonlinear damping) part on its own: eta_dd = 0
        inertia_ref0, _, _ = lagrange_terms(field, eta, eta_d, np.zeros_like(eta))
        assert rel(inertia_only.forces(eta, eta_d), inertia_ref0) < 1e-6
        # energies themselves
        assert full.kinetic_energy(eta, eta_d) == pytest.approx(field.kinetic(eta, eta_d), rel=1e-8)
        assert full.potential_energy(eta) == pytest.approx(field.potential(eta), rel=1e-8)


def test_structure_symmetry_scaling_and_switches():
    basis = wing_basis(HALE_J3, 4, 3)
    full = NonlinearBeam(HALE_J3, basis)
    rng = np.random.default_rng(7)
    eta, eta_d, _ = random_state(basis, rng)
    mass = full.inertia_matrix(eta)
    assert np.max(np.abs(mass - mass.T)) < 1e-12 * np.max(np.abs(mass))
    assert np.all(np.linalg.eigvalsh(mass[:4, :4]) > -1e-12 * np.max(np.abs(mass)))  # T4 = 1/2 u_t^2 ... >= 0
    assert np.all(mass[4:, :] == 0.0) and np.all(mass[:, 4:] == 0.0)  # twist enters no inertia term
    c = 1.7
    t, v = full.kinetic_energy(eta, eta_d), full.potential_energy(eta)
    assert t > 0 and v > 0
    assert full.kinetic_energy(c * eta, eta_d) == pytest.approx(c**2 * t, rel=1e-12)
    assert full.kinetic_energy(c * eta, c * eta_d) == pytest.approx(c**4 * t, rel=1e-12)
    assert full.potential_energy(c * eta) == pytest.approx(c**4 * v, rel=1e-12)
    np.testing.assert_allclose(full.forces(c * eta, c * eta_d), c**3 * full.forces(eta, eta_d), rtol=1e-12, atol=0)

    no_stiff = NonlinearBeam(HALE_J3, basis, stiffness=False)
    no_inertia = NonlinearBeam(HALE_J3, basis, inertia=False)
    none = NonlinearBeam(HALE_J3, basis, stiffness=False, inertia=False)
    zero_v = np.zeros_like(eta)
    assert no_stiff.potential_energy(eta) == 0.0 and np.all(no_stiff.forces(eta, zero_v) == 0.0)
    assert no_inertia.kinetic_energy(eta, eta_d) == 0.0 and np.all(no_inertia.inertia_matrix(eta) == 0.0)
    np.testing.assert_array_equal(no_inertia.forces(eta, eta_d), no_inertia.forces(eta, zero_v))
    np.testing.assert_allclose(no_stiff.forces(eta, eta_d) + no_inertia.forces(eta, eta_d), full.forces(eta, eta_d),
                               rtol=1e-13, atol=1e-13 * np.max(np.abs(full.forces(eta, eta_d))))
    assert np.all(none.forces(eta, eta_d) == 0.0) and none.kinetic_energy(eta, eta_d) == 0.0
    assert np.all(no_stiff.forces(eta, zero_v) == 0.0)  # inertia forces are quadratic in eta_d


def test_bad_input_is_refused():
    basis = wing_basis(HALE, 3, 2)
    beam = NonlinearBeam(HALE, basis)
    with pytest.raises(ValueError, match="eta"):
        beam.forces(np.zeros(4), np.zeros(5))
    with pytest.raises(ValueError, match="eta_d"):
        beam.forces(np.zeros(5), np.zeros(6))
    with pytest.raises(ValueError, match="basis"):
        NonlinearBeam(dataclasses.replace(HALE, semi_span_m=20.0), basis)
    with pytest.raises(ValueError, match="wing"):
        NonlinearBeam(TypicalSection("ts", 0.915, 19.62, 4.1, 1962.0, 26.1, 0.0889), basis)


def test_free_vibration_conserves_energy_over_ten_periods():
    """No aero, no damping, tip 2 m / 10 deg from rest, P = Q = 5: DOP853 keeps E to 1e-6 (10 periods)."""
    P = Q = 5
    structure = build_structure(HALE, P, Q, damping_ratio=0.0)
    beam = NonlinearBeam(HALE, structure.basis)
    m0, k0, n = structure.mass, structure.stiffness, P + Q
    eta0 = np.zeros(n)
    eta0[0] = 2.0 / structure.basis.tip_phi[0]
    eta0[P] = np.radians(10.0) / structure.basis.tip_theta[0]

    def rhs(t, y):
        eta, eta_d = y[:n], y[n:]
        return np.concatenate([eta_d, np.linalg.solve(m0 + beam.inertia_matrix(eta), -k0 @ eta - beam.forces(eta, eta_d))])

    energy = lambda y: total_energy(structure, beam, y[:n], y[n:])

    duration = 10 * 2 * np.pi / 2.243
    sol = solve_ivp(rhs, (0.0, duration), np.concatenate([eta0, np.zeros(n)]), method="DOP853", rtol=1e-12,
                    atol=1e-14, t_eval=np.linspace(0.0, duration, 201))
    assert sol.success
    e = np.array([energy(y) for y in sol.y.T])
    nonlinear = beam.potential_energy(eta0)
    assert nonlinear > 0.1 * e[0]  # the nonlinear terms carry a real share of the energy
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-6
    # and energy really moves between the modes (the test is not a linear one in disguise)
    assert np.max(np.abs(sol.y[1:P, :])) > 1e-3 * abs(eta0[0])


class StrongForm:
    """Terms of the seed's Eqs. (1)-(2) as fields, projected on the modes: int Phi_i F ds, int Theta_a F ds."""

    def __init__(self, wing, P, Q, points=6001):
        L = wing.semi_span_m
        self.P, self.s = P, np.linspace(0.0, L, points)
        self.phi = [bending_shapes(self.s, L, P, d) for d in range(5)]
        self.th = [torsion_shapes(self.s, L, Q, d) for d in range(3)]
        self.wing = wing

    def terms(self, eta, eta_d, eta_dd):
        """Left-hand-side nonlinear terms (moved from the seed's right-hand side), each projected, (n,)."""
        w, P = self.wing, self.P
        q, p = eta[:P], eta[P:]
        v = [f @ q for f in self.phi]
        vd1, vdd1 = self.phi[1] @ eta_d[:P], self.phi[1] @ eta_dd[:P]
        ph = [f @ p for f in self.th]
        h = cumulative_simpson(vd1**2 + v[1] * vdd1, x=self.s, initial=0.0)  # int_0^s (v_t'^2 + v' v_tt')
        h_tail = simpson(h, x=self.s) - cumulative_simpson(h, x=self.s, initial=0.0)  # int_s^L int_0^sigma
        m, d33, d22 = w.mass_per_length_kg_m, w.ei_flap_n_m2, w.ei_chord_n_m2
        bend = lambda f: simpson(self.phi[0] * f[:, None], x=self.s, axis=0)
        twist = lambda f: simpson(self.th[0] * f[:, None], x=self.s, axis=0)
        zq, zp = np.zeros(P), np.zeros(eta.size - P)
        join = lambda a, b: np.concatenate([a, b])
        return {
            # Eq. (1), nonlinear inertia: m v'' [int_L^s int_0^s (...)] + m v' int_0^s (...) on the left
            "inertia_double": join(bend(-m * v[2] * h_tail), zp),
            "inertia_single": join(bend(m * v[1] * h), zp),
            "d33_v": join(bend(d33 * (4 * v[1] * v[2] * v[3] + v[1] ** 2 * v[4] + v[2] ** 3)), zp),
            "dd_phi2_v4": join(bend((d22 - d33) * ph[0] ** 2 * v[4]), zp),
            "dd_phi_phi1_v3": join(bend((d22 - d33) * 4 * ph[0] * ph[1] * v[3]), zp),
            "dd_phi_phi1_v2_printed": join(bend((d22 - d33) * 4 * ph[0] * ph[1] * v[2]), zp),
            "dd_phi1sq_v2": join(bend((d22 - d33) * 2 * ph[1] ** 2 * v[2]), zp),
            "dd_phi_phi2_v2": join(bend((d22 - d33) * 2 * ph[0] * ph[2] * v[2]), zp),
            # Eq. (2): (D22 - D33) v''^2 phi on the left; Eq. (A.22) prints v'^2
            "torsion_v2sq": join(zq, twist((d22 - d33) * v[2] ** 2 * ph[0])),
            "torsion_v1sq_printed_A22": join(zq, twist((d22 - d33) * v[1] ** 2 * ph[0])),
        }


def test_seed_printed_terms_against_the_derivation():
    """Eqs. (1)-(2) agree with the Lagrangian except 4 phi phi' v'' (-> v''') and A.22's v'^2 (-> v''^2)."""
    P = Q = 4
    basis = wing_basis(HALE, P, Q)
    beam = NonlinearBeam(HALE, basis)
    inertia_only = NonlinearBeam(HALE, basis, stiffness=False)
    strong = StrongForm(HALE, P, Q)
    eta, eta_d, eta_dd = random_state(basis, np.random.default_rng(11))
    t = strong.terms(eta, eta_d, eta_dd)
    inertia = inertia_only.inertia_matrix(eta) @ eta_dd + inertia_only.forces(eta, eta_d)
    stiffness = beam.forces(eta, np.zeros_like(eta_d))
    derived_stiffness = (t["d33_v"] + t["dd_phi2_v4"] + t["dd_phi_phi1_v3"] + t["dd_phi1sq_v2"]
                         + t["dd_phi_phi2_v2"] + t["torsion_v2sq"])
    assert rel(t["inertia_double"] + t["inertia_single"], inertia) < 1e-6
    assert rel(derived_stiffness, stiffness) < 1e-6
    # the printed forms are not the derivative of any energy: they miss by far more than quadrature error
    printed_eq1 = derived_stiffness - t["dd_phi_phi1_v3"] + t["dd_phi_phi1_v2_printed"]
    printed_a22 = derived_stiffness - t["torsion_v2sq"] + t["torsion_v1sq_printed_A22"]
    assert rel(printed_eq1, stiffness) > 1e-2
    assert rel(printed_a22[P:], stiffness[P:]) > 1e-1
    # the double integral with the outer limits the other way round (int_s^L for int_L^s) flips its sign
    assert rel(-t["inertia_double"] + t["inertia_single"], inertia) > 1e-1
