"""Peters-He 3D inflow: state enumeration (seed Table 1), closed forms against quadrature and classical
results, steady limit against the independent lifting line, and the modal model against the direct solver."""
import math

import numpy as np
import pytest
from scipy.special import factorial, lpmv

from wing_sim.aero import peters3d as p3
from wing_sim.aero.lifting_line import lifting_line, rectangular_wing
from wing_sim.structure.galerkin import build_structure
from wing_sim.wing import load_wing

# seed Table 1: radial shapes per harmonic m (columns) for highest power of x p (rows), and totals
TABLE1 = {0: [1, 1, 2, 2, 3, 3, 4, 4, 5], 1: [1, 1, 2, 2, 3, 3, 4, 4], 2: [1, 1, 2, 2, 3, 3, 4],
          3: [1, 1, 2, 2, 3, 3], 4: [1, 1, 2, 2, 3], 5: [1, 1, 2, 2], 6: [1, 1, 2], 7: [1, 1], 8: [1]}
TABLE1_TOTALS = [1, 3, 6, 10, 15, 21, 28, 36, 45]


def gauss01(n):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def test_state_enumeration_reproduces_seed_table_1():
    for p in range(9):
        states = p3.inflow_states(p, p + 1)
        for m, column in TABLE1.items():
            if m <= p:
                assert sum(1 for mm, _ in states if mm == m) == column[p - m]
        assert p3.state_count(p, p + 1) == TABLE1_TOTALS[p]
    assert p3.state_count(8, 9, sine=False) == 25


@pytest.mark.parametrize("m, j", [(0, 1), (0, 7), (1, 2), (2, 5), (3, 8), (8, 9), (5, 30), (20, 41)])
def test_radial_shapes_are_normalised_associated_legendre_functions(m, j):
    # independent construction: scipy's P_j^m (Condon-Shortley phase) normalised, divided by nu
    x = np.linspace(0.0, 0.98, 23)
    nu = np.sqrt(1.0 - x**2)
    norm = np.sqrt((2 * j + 1) * factorial(j - m, exact=True) / factorial(j + m, exact=True))
    expected = (-1) ** m * norm * lpmv(m, j, nu) / nu
    np.testing.assert_allclose(p3.radial_shape(m, j, x), expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_pressure_shapes_are_orthonormal_in_nu():
    nu, w = gauss01(80)
    x = np.sqrt(1.0 - nu**2)
    for m in (0, 3):
        js = range(m + 1, m + 12, 2)
        pbar = np.array([p3.radial_shape(m, j, x) * nu for j in js])
        np.testing.assert_allclose(pbar @ (w[:, None] * pbar.T), np.eye(len(js)), atol=1e-12)


def test_axial_flow_gain_is_the_pressure_weighted_projection():
    """chi = 0: the exact axial-flow inflow of a pressure mode Pbar_n^m cos m psi is tau/2 Pbar_n^m (momentum
    on each streamline), so L_{jn}^{mm} = int_0^1 Pbar_j^m Pbar_n^m nu dnu and harmonics do not couple."""
    op = p3.inflow_operator(6, 9, skew_rad=0.0)
    nu, w = gauss01(60)
    x = np.sqrt(1.0 - nu**2)
    for states, gain in ((op.cosine_states, op.gain_cos), (op.sine_states, op.gain_sin)):
        pbar = np.array([p3.radial_shape(m, j, x) * nu for m, j in states])
        mm = np.array([m for m, _ in states])
        expected = (pbar * (w * nu)[None, :]) @ pbar.T * (mm[:, None] == mm[None, :])
        np.testing.assert_allclose(gain, expected, atol=1e-12)
    assert op.gain_cos[0, 0] == pytest.approx(0.75)


def test_apparent_mass_of_the_first_mode_is_lambs_disk():
    """A disk of radius R accelerating at a_z has added mass 8/3 rho R^3 and the pressure p0 sqrt(1 - r^2),
    p0 = 4 rho R a_z / pi. In the (0, 1) mode (Delta P = tau sqrt(3) nu) the high-frequency limit
    K alpha' = tau/2 must give an induced acceleration lambda' = sqrt(3) alpha' equal to a_z."""
    op = p3.inflow_operator(0, 1)
    a_z = 1.0
    p0 = (8.0 / 3.0) * a_z / (2.0 * np.pi / 3.0)  # force / int nu dA, rho = R = 1
    assert p0 == pytest.approx(4.0 / np.pi)
    tau = p0 / math.sqrt(3.0)
    alpha_rate = 0.5 * tau / op.mass_cos[0]
    assert math.sqrt(3.0) * alpha_rate == pytest.approx(a_z)


def full_wing_lift(aspect_ratio, harmonics, radial, chord_average, reflection=True, incidence=lambda x: x):
    x, w = gauss01(160)
    wing = p3.fixed_wing_inflow(x, w, 1.0 / aspect_ratio, harmonics, radial, reflection, chord_average)
    res = p3.harmonic_response(wing, 0.0, incidence(x).astype(complex))
    return x, w, res


@pytest.mark.parametrize("aspect_ratio", [6.0, 32.0])
@pytest.mark.parametrize("chord_average", [True, False])
def test_steady_limit_matches_lifting_line_within_3_percent(aspect_ratio, chord_average):
    """Pitch theta = x, full wing (root on a symmetry plane), the seed's M = 8, N = 9."""
    x, w, res = full_wing_lift(aspect_ratio, 8, 9, chord_average)
    cl_3d = float(np.sum(w * res.circulatory_lift.real))  # C_L = int_0^1 c_l dx
    cl_ll = rectangular_wing(aspect_ratio, lambda eta: np.abs(eta), terms=120).lift_coefficient
    assert abs(cl_3d / cl_ll - 1.0) < 0.03
    assert np.all(np.abs(res.circulatory_lift.imag) < 1e-12)


def test_point_load_model_converges_to_the_lifting_line():
    ll = rectangular_wing(6.0, lambda eta: np.abs(eta), terms=160)
    errors = []
    for M in (8, 16, 32):
        x, w, res = full_wing_lift(6.0, M, M + 1, chord_average=False)
        errors.append(abs(np.sum(w * res.circulatory_lift.real) / ll.lift_coefficient - 1.0))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 2e-3
    # the distribution too (mean absolute difference, inboard of the tip singularity of the rectangle)
    x, w, res = full_wing_lift(6.0, 32, 33, chord_average=False)
    c_ll = ll.lift_per_dynamic_pressure_m(x) / (2.0 / 6.0)  # c_l = l/(rho U^2 b) = (l/q) / chord
    inner = x < 0.9
    assert np.mean(np.abs(res.circulatory_lift.real - c_ll)[inner]) / np.max(c_ll) < 0.03


@pytest.mark.parametrize("aspect_ratio", [6.0, 32.0])
def test_single_blade_matches_lifting_line_of_a_wing_spanning_the_radius(aspect_ratio):
    """reflection=False: one blade, all 45 states (sine and odd harmonics active) = a free wing of span L."""
    x, w, res = full_wing_lift(aspect_ratio, 8, 9, chord_average=False, reflection=False)
    assert res.states.size == 45
    b = 1.0 / aspect_ratio
    ll = lifting_line(0.5, 2.0 * b, lambda eta: 0.5 * (np.asarray(eta) + 1.0), terms=120, symmetric=False)
    lift_ll = ll.lift_per_dynamic_pressure_m2 * 0.5          # L / (rho U^2), R = 1
    lift_3d = float(np.sum(w * res.circulatory_lift.real)) * b  # int c_l b dx
    assert abs(lift_3d / lift_ll - 1.0) < 0.03


def test_harmonic_response_tends_to_the_steady_solution():
    x, w = gauss01(64)
    wing = p3.fixed_wing_inflow(x, w, 1.0 / 6.0)
    steady = p3.harmonic_response(wing, 0.0, x.astype(complex))
    slow = p3.harmonic_response(wing, 1e-6, x.astype(complex))
    np.testing.assert_allclose(slow.circulatory_lift, steady.circulatory_lift, atol=1e-5)
    assert slow.disk_frequency == pytest.approx(6e-6)


@pytest.fixture(scope="module")
def hale():
    wing = load_wing("hale")
    structure = build_structure(wing, 2, 2)
    return wing, structure


def test_modal_model_matches_the_direct_frequency_solver(hale):
    """Generalized force of the first torsion mode from the state space (A, B, E, ...) equals the one built
    from `harmonic_response` at the same stations plus the strip apparent-mass loads."""
    wing, structure = hale
    basis = structure.basis
    rho, U, omega = wing.air_density_kg_m3, 30.0, 20.0
    b, a, L = basis.semi_chord_m, basis.elastic_axis_a, basis.length_m
    model = p3.peters3d_model(structure, wing.flaps, rho)
    assert model.n_states == 25 and len(model.state_labels) == 25
    s = model.at(U)
    eta = np.zeros(basis.n_modes)
    eta[basis.n_bending] = 1.0  # torsion_1
    iw = 1j * omega
    xa = np.linalg.solve(iw * np.eye(s.n_states) - s.A, (s.B0 + iw * s.B1 - omega**2 * s.B2) @ eta)
    q_state = (-(omega**2) * s.Mq + iw * s.Cq + s.Kq) @ eta + s.E @ xa

    theta = basis.theta[0][:, 0]
    k = omega * b / U
    inflow = p3.fixed_wing_inflow(basis.s_m / L, basis.weight_m / L, b / L)
    res = p3.harmonic_response(inflow, k, theta * (1.0 + 1j * k * (0.5 - a)))
    lc = rho * U**2 * b * res.circulatory_lift
    lnc = rho * np.pi * b**2 * (U * iw * theta + b * a * omega**2 * theta)
    mnc = rho * np.pi * b**3 * ((a - 0.5) * U * iw * theta + b * (a * a + 0.125) * omega**2 * theta)
    q_direct = basis.heave.T @ (basis.weight_m * (lc + lnc)) + basis.pitch.T @ (basis.weight_m * (b * (0.5 + a) * lc + mnc))
    np.testing.assert_allclose(q_state, q_direct, rtol=1e-9, atol=1e-9 * np.abs(q_direct).max())


def test_modal_model_steady_force_matches_lifting_line(hale):
    """Steady twist theta = Theta_1(s) = sin(pi s / 2L): generalized lift on bending_1 from the state space
    at zero frequency (K_q - E A^-1 B0) against the independent lifting line (AR 32)."""
    wing, structure = hale
    basis = structure.basis
    rho, U = wing.air_density_kg_m3, 25.0
    model = p3.peters3d_model(structure, wing.flaps, rho)
    s = model.at(U)
    eta = np.zeros(basis.n_modes)
    eta[basis.n_bending] = 1.0
    q = (s.Kq - s.E @ np.linalg.solve(s.A, s.B0)) @ eta
    L, c = basis.length_m, 2.0 * basis.semi_chord_m
    ll = lifting_line(L, c, lambda eta_: np.sin(0.5 * np.pi * np.abs(eta_)), terms=120)
    lift = 0.5 * rho * U**2 * ll.lift_per_dynamic_pressure_m(basis.s_m / L)
    q_ll = basis.phi[0].T @ (basis.weight_m * lift)
    np.testing.assert_allclose(q[: basis.n_bending], q_ll, rtol=0.03)


def test_single_blade_model_carries_all_table_1_states(hale):
    wing, structure = hale
    model = p3.peters3d_model(structure, wing.flaps, wing.air_density_kg_m3, reflection=False)
    assert model.n_states == 45
    assert sum(label.startswith("peters3d_beta") for label in model.state_labels) == 20


def test_coefficients_are_polynomials_of_degree_two(hale):
    wing, structure = hale
    model = p3.peters3d_model(structure, wing.flaps, wing.air_density_kg_m3)
    c0, c1, c2 = model.coefficients
    assert not np.any(c0.A) and not np.any(c2.A) and np.any(c1.A)
    assert not np.any(c0.E) and not np.any(c1.E) and np.any(c2.E)
    assert np.any(c0.B1) and np.any(c1.B0) and not np.any(c0.B0)
    U = 17.0
    ev = np.linalg.eigvals(model.at(U).A)
    assert np.all(ev.real < 0.0)  # inflow states alone are stable
    assert np.max(ev.real) == pytest.approx(np.max(np.linalg.eigvals(c1.A).real) * U)


@pytest.mark.parametrize("call, name", [
    (lambda: p3.inflow_states(-1, 3), "harmonics"),
    (lambda: p3.inflow_states(2, 0), "radial"),
    (lambda: p3.inflow_states(2.5, 3), "harmonics"),
    (lambda: p3.inflow_operator(4, 5, skew_rad=2.0), "skew_rad"),
    (lambda: p3.radial_shape(2, 4, 0.5), "radial_shape"),
    (lambda: p3.fixed_wing_inflow(np.array([0.5]), np.array([1.0]), 2.0), "chord_ratio"),
    (lambda: p3.fixed_wing_inflow(np.array([1.5]), np.array([1.0]), 0.1), "x"),
])
def test_bad_input_names_the_parameter(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_typical_section_is_refused():
    section = load_wing("typical_section")
    structure = build_structure(section)
    with pytest.raises(ValueError, match="typical section"):
        p3.peters3d_model(structure, section.flaps, section.air_density_kg_m3)


def test_reversing_the_flow_only_flips_odd_harmonics():
    """X -> -X is the flow reversed: L(-X) = S L(X) S with S = diag((-1)^m), so the inflow on the wing's line
    (even cosine / odd sine harmonics, one parity per block) is the same for either flow direction."""
    op = p3.inflow_operator(8, 9)
    for states, gain, sine in ((op.cosine_states, op.gain_cos, False), (op.sine_states, op.gain_sin, True)):
        arr = np.array(states)
        flip = np.diag((-1.0) ** arr[:, 0])
        reversed_gain = p3._gamma_matrix(arr, arr) * p3._skew_factors(arr[:, 0], arr[:, 0], -1.0, sine)
        np.testing.assert_allclose(reversed_gain, flip @ gain @ flip, atol=1e-14)
