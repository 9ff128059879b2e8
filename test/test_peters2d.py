"""Peters 2D finite-state inflow against hand values, Theodorsen, independent quadrature and the seed."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from wing_sim.aero.peters2d import breakpoints_m, inflow_matrices, lift_deficiency, peters2d_model
from wing_sim.aero.strip import noncirculatory_loads, quasi_steady_loads, strip_geometry
from wing_sim.aero.theodorsen import flap_t_functions, jones_wagner_c, theodorsen_c
from wing_sim.aero.wagner import wagner_model
from wing_sim.analysis.flutter import flutter_analysis
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.structure.beam_modes import bending_shapes, torsion_shapes
from wing_sim.structure.galerkin import build_structure
from wing_sim.wing import load_wing, wing_from_dict

LBF_N, FT_M = 4.4482216152605, 0.3048
K_GRID = np.geomspace(0.01, 2.0, 300)


def seed_section(flaps=()):
    """Seed Table 2, springs from the imperial column (1891 ft lbf/rad, 134.47 lbf/ft), per unit span."""
    return wing_from_dict(dict(kind="typical_section", semi_chord_m=0.915, mass_kg_m=19.62, inertia_cg_kg_m=4.1021,
                               plunge_stiffness_n_m2=134.47 * LBF_N / FT_M, pitch_stiffness_n_rad=1891.0 * LBF_N * FT_M,
                               air_density_kg_m3=0.0889, elastic_axis_a=-0.2, cg_aft_of_ea_semichords=0.1,
                               flaps=list(flaps)))


def frequency_response(system, omega, eta_hat, u_hat):
    """Complex generalized loads of a state-space aero model for harmonic motion e^{i omega t}."""
    s = 1j * omega
    xa = np.linalg.solve(s * np.eye(system.n_states) - system.A,
                         (system.B0 + s * system.B1 + s * s * system.B2) @ eta_hat + system.Bu @ u_hat)
    return (system.Kq + s * system.Cq + s * s * system.Mq) @ eta_hat + system.E @ xa + system.Fu @ u_hat


# --- the inflow coefficients -------------------------------------------------------------------------------

def test_inflow_matrices_equal_hand_evaluation_of_the_formulas():
    A, b, c = inflow_matrices(1)
    assert A == pytest.approx(np.array([[2.5]]), abs=1e-15) and b.tolist() == [1.0] and c.tolist() == [2.0]
    # N = 2: b = (2!/0!, -1), c = (2, 1), D = [[0, -1/2], [1/4, 0]], d = (1/2, 0)
    A, b, c = inflow_matrices(2)
    assert b.tolist() == [2.0, -1.0] and c.tolist() == [2.0, 1.0]
    assert np.array_equal(A, np.array([[4.0, -2.0], [1.75, -0.5]]))
    # N = 12: b_1 = N (N - 1), b_11 = (2N - 2)! / ((N - 1)!)^2 = C(22, 11), b_12 = -1, exact integers
    _, b, _ = inflow_matrices(12)
    assert b[0] == 132.0 and b[10] == float(math.comb(22, 11)) == 705432.0 and b[11] == -1.0
    assert np.all(np.sign(b[:11]) == [(-1) ** n for n in range(11)])


def test_lift_deficiency_has_theodorsen_limits():
    for N in range(2, 13):
        assert lift_deficiency(1e-7, N)[0] == pytest.approx(1.0, abs=1e-5)  # steady flow: no deficiency
    for N in (8, 10, 12):
        assert lift_deficiency(1e6, N)[0] == pytest.approx(0.5, abs=1e-4)   # Theodorsen C(inf) = 1/2


def test_lift_deficiency_converges_to_theodorsen_as_states_grow():
    exact = theodorsen_c(K_GRID)
    err = {N: np.abs(lift_deficiency(K_GRID, N) - exact).max() for N in range(2, 13)}
    assert err[2] < 0.15
    assert all(err[N] < 0.04 for N in (4, 5, 6, 7))
    assert all(err[N] < 0.013 for N in (8, 9, 10))
    assert err[10] < err[6] < err[4] < err[2]
    # the truncated expansion degrades again past N = 10 (seed: "more than 10 states should be avoided")
    assert err[12] > 2 * err[10]


# --- frequency response of the assembled model -------------------------------------------------------------

def theodorsen_section_loads(section, U, omega, h_up, theta, ck):
    """Theodorsen's lift (up) and moment about the EA (nose up), no flap, written out independently."""
    b, a, rho = section.semi_chord_m, section.elastic_axis_a, section.air_density_kg_m3
    s, hd, k = 1j * omega, -h_up, omega * b / U
    lift_nc = rho * np.pi * b**2 * (s * s * hd + U * s * theta - b * a * s * s * theta)
    lift_c = 2 * np.pi * rho * U * b * ck(k) * (U * theta + s * hd + b * (0.5 - a) * s * theta)
    m_nc = -rho * np.pi * b**2 * ((0.5 - a) * U * b * s * theta + b**2 * (1 / 8 + a**2) * s * s * theta
                                  - a * b * s * s * hd)
    return np.array([lift_nc + lift_c, m_nc + b * (0.5 + a) * lift_c])


@pytest.mark.parametrize("N", [2, 6, 10])
@pytest.mark.parametrize("k", [0.03, 0.2, 1.5])
def test_section_frequency_response_is_theodorsen_with_the_model_lift_deficiency(N, k):
    sec = seed_section()
    U = 60.0
    omega = k * U / sec.semi_chord_m
    system = peters2d_model(build_structure(sec), (), sec.air_density_kg_m3, states=N).at(U)
    motion = np.array([0.3, -0.7], complex)
    got = frequency_response(system, omega, motion, np.zeros(0))
    want = theodorsen_section_loads(sec, U, omega, *motion, lambda kk: lift_deficiency(kk, N)[0])
    # two paths through A (cond 5e7 at N = 10): explicit A^-1 in the state space, a solve in C_N(k)
    assert np.allclose(got, want, rtol=1e-7, atol=1e-7 * np.abs(want).max())
    if N == 10:
        exact = theodorsen_section_loads(sec, U, omega, *motion, theodorsen_c)
        assert np.abs(got - exact).max() < 0.01 * np.abs(exact).max()


def test_flap_drives_the_inflow_through_its_downwash_rate():
    """Peters minus Wagner (same apparent mass) = 2 pi rho U b (C_N - C_Jones) w, w with the flap terms."""
    c_hinge = 0.6
    sec = seed_section([dict(hinge_semichords=c_hinge)])
    b, a, rho = sec.semi_chord_m, sec.elastic_axis_a, sec.air_density_kg_m3
    st = build_structure(sec)
    U, k, N = 50.0, 0.4, 6
    omega = k * U / b
    s = 1j * omega
    eta, beta = np.array([0.02, -0.01], complex), 0.05
    u = np.array([beta, s * beta, s * s * beta])
    peters = frequency_response(peters2d_model(st, sec.flaps, rho, states=N).at(U), omega, eta, u)
    wagner = frequency_response(wagner_model(st, sec.flaps, rho).at(U), omega, eta, u)
    t = flap_t_functions(c_hinge)
    w = (-s * eta[0] + U * eta[1] + b * (0.5 - a) * s * eta[1] + t["T10"] / np.pi * U * beta
         + b * t["T11"] / (2 * np.pi) * s * beta)
    lift = 2 * np.pi * rho * U * b * (lift_deficiency(k, N)[0] - jones_wagner_c(k)) * w
    assert np.allclose(peters - wagner, [lift, b * (0.5 + a) * lift], rtol=1e-9, atol=1e-12)


def test_wing_elements_take_their_inflow_from_the_mid_point_motion():
    """Generalized loads on hale against an independent Gauss quadrature of the element construction."""
    hale = load_wing("hale")
    P, Q, N, Z = 2, 2, 6, 3
    st = build_structure(hale, P, Q, breakpoints_m=breakpoints_m(hale, elements=Z))
    rho, b, a, L = hale.air_density_kg_m3, hale.semi_chord_m, hale.elastic_axis_a, hale.semi_span_m
    U, k = 30.0, 0.3
    omega = k * U / b
    s = 1j * omega
    rng = np.random.default_rng(4)
    eta = rng.normal(size=P + Q) + 1j * rng.normal(size=P + Q)
    beta = 0.03 - 0.02j
    u = np.array([beta, s * beta, s * s * beta])
    peters = frequency_response(peters2d_model(st, hale.flaps, rho, states=N, elements=Z).at(U), omega, eta, u)
    wagner = frequency_response(wagner_model(st, hale.flaps, rho).at(U), omega, eta, u)

    flap = hale.flaps[0]
    t = flap_t_functions(flap.hinge_semichords)

    def downwash(x):  # 3/4-chord downwash amplitude at span stations x
        v = bending_shapes(x, L, P) @ eta[:P]
        phi = torsion_shapes(x, L, Q) @ eta[P:]
        chi = ((x > flap.span_start_m) & (x < flap.span_end_m)).astype(float)
        return -s * v + U * phi + b * (0.5 - a) * s * phi + chi * (t["T10"] / np.pi * U + b * t["T11"] / (2 * np.pi) * s) * beta

    edges = np.linspace(0.0, L, Z + 1)
    pieces = np.unique(np.concatenate([edges, [flap.span_start_m, flap.span_end_m]]))
    xg, wg = np.polynomial.legendre.leggauss(40)
    want = np.zeros(P + Q, complex)
    for lo, hi in zip(pieces[:-1], pieces[1:]):
        x = 0.5 * (lo + hi) + 0.5 * (hi - lo) * xg
        wx = 0.5 * (hi - lo) * wg
        e = np.searchsorted(edges, 0.5 * (lo + hi)) - 1
        lam0 = (1.0 - lift_deficiency(k, N)[0]) * downwash(np.array([0.5 * (edges[e] + edges[e + 1])]))[0]
        extra = 2 * np.pi * rho * U * b * ((1.0 - jones_wagner_c(k)) * downwash(x) - lam0)  # lift per span
        shape = np.hstack([bending_shapes(x, L, P), b * (0.5 + a) * torsion_shapes(x, L, Q)])
        want += shape.T @ (wx * extra)
    assert np.allclose(peters - wagner, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


def test_steady_flap_lift_on_the_wing_is_thin_airfoil_theory():
    hale = load_wing("hale")
    st = build_structure(hale, 1, 1, breakpoints_m=breakpoints_m(hale, elements=5))
    U = 20.0
    system = peters2d_model(st, hale.flaps, hale.air_density_kg_m3, states=8, elements=5).at(U)
    u = np.array([0.01, 0.0, 0.0])
    xa = -np.linalg.solve(system.A, system.Bu @ u)  # steady states: zero, the inflow follows w_t
    assert np.abs(xa).max() < 1e-14
    q_bend = (system.Fu @ u + system.E @ xa)[0]
    flap = hale.flaps[0]
    t10 = flap_t_functions(flap.hinge_semichords)["T10"]
    lift_per_span = 2 * t10 * 0.5 * hale.air_density_kg_m3 * U**2 * 2 * hale.semi_chord_m * 0.01
    x, w = np.polynomial.legendre.leggauss(30)
    x = 0.5 * (flap.span_start_m + flap.span_end_m) + 0.5 * (flap.span_end_m - flap.span_start_m) * x
    expected = lift_per_span * np.sum(0.5 * (flap.span_end_m - flap.span_start_m) * w
                                      * bending_shapes(x, hale.semi_span_m, 1)[:, 0])
    assert q_bend == pytest.approx(expected, rel=1e-10)


# --- flutter -----------------------------------------------------------------------------------------------

def theodorsen_flutter(section, guess):
    """(U m/s, omega rad/s) where det of the section's flutter matrix with exact C(k) vanishes."""
    st = build_structure(section)
    g = strip_geometry(st.basis, (), section.air_density_kg_m3)
    Mq, Cnc, Knc, _ = noncirculatory_loads(g, ())
    poly = lambda M, U: M[0] + U * M[1] + U * U * M[2]

    def residual(x):
        U, w = x
        Cqs, Kqs, _ = quasi_steady_loads(g, theodorsen_c(w * section.semi_chord_m / U))
        d = np.linalg.det(-w * w * (st.mass - poly(Mq, U)) + 1j * w * (-poly(Cnc, U) - poly(Cqs, U))
                          + st.stiffness - poly(Knc, U) - poly(Kqs, U))
        return [d.real, d.imag]

    return fsolve(residual, guess, xtol=1e-12)


def test_section_flutter_converges_with_states():
    sec = seed_section()
    speeds = np.arange(80.0, 110.0, 1.0)
    wagner = flutter_analysis(build_model(sec, aero_model="wagner"), speeds, track=False).flutter_speed_mps
    exact, _ = theodorsen_flutter(sec, [wagner, 15.0])
    assert wagner == pytest.approx(exact, rel=0.01)  # Jones' fit, lead's check
    peters = {N: flutter_analysis(build_model(sec, aero_model="peters2d", states=N), speeds,
                                  track=False).flutter_speed_mps for N in range(5, 13)}
    assert all(abs(peters[N] / wagner - 1) < 0.01 for N in (6, 7, 8, 9, 10))
    assert all(abs(peters[N] / exact - 1) < 0.005 for N in (8, 9, 10, 11, 12))
    # N = 5 misses Wagner by > 2 %: its C_5(k) is 0.035 off Theodorsen at the flutter k = 0.14
    assert 0.015 < peters[5] / exact - 1 < 0.03


@pytest.mark.parametrize("N, Z, seed", [(2, 1, 30.40), (5, 3, 32.98), (8, 1, 31.46), (8, 5, 33.49), (3, 6, 36.52)])
def test_hale_flutter_reproduces_seed_table5(N, Z, seed):
    hale = load_wing("hale")
    model = build_model(hale, 1, 1, aero_model="peters2d", states=N, elements=Z)
    speed = flutter_analysis(model, np.arange(28.0, 40.0, 1.0), track=False).flutter_speed_mps
    assert speed == pytest.approx(seed, abs=0.015)


def test_hale_converged_corner_is_within_1p5_percent_of_wagner():
    hale = load_wing("hale")
    speeds = np.arange(28.0, 40.0, 1.0)
    wagner = flutter_analysis(build_model(hale, 1, 1, aero_model="wagner"), speeds, track=False).flutter_speed_mps
    peters = flutter_analysis(build_model(hale, 1, 1, aero_model="peters2d", states=8, elements=5), speeds,
                              track=False).flutter_speed_mps
    assert abs(peters / wagner - 1) < 0.015


@pytest.mark.parametrize("Z", [1, 3])
def test_hale_divergence_is_the_steady_strip_value_for_any_element_count(Z):
    """Steady flow leaves no inflow (lambda follows w_t), so divergence is quasi-steady strip theory:
    GJ (pi / 2L)^2 = 2 pi rho U^2 b e (L/2)/(L/2), e = b (1/2 + a) (torsion alone; a = 0, x_a = 0)."""
    hale = load_wing("hale")
    b, e = hale.semi_chord_m, hale.semi_chord_m * (0.5 + hale.elastic_axis_a)
    analytic = np.sqrt(hale.gj_n_m2 * (np.pi / (2 * hale.semi_span_m)) ** 2 / (2 * np.pi * hale.air_density_kg_m3 * b * e))
    model = build_model(hale, 1, 1, aero_model="peters2d", states=4, elements=Z)
    result = flutter_analysis(model, np.arange(30.0, 45.0, 1.0), track=False)
    assert result.divergence_speed_mps == pytest.approx(analytic, rel=1e-6)


def test_one_element_mid_point_drive_destabilises_the_third_torsion_mode():
    """At k -> inf, lambda_0 = (1 - C(inf)) w(L/2) spread over the span gives torsion mode 3 an effective
    C = 1 - 1/2 Theta_3(L/2) int Theta_3 / int Theta_3^2 = 1.09 > 1: net pitch damping reverses (a = 0)."""
    hale = load_wing("hale")
    U = 1.0
    ev = np.linalg.eigvals(build_model(hale, 1, 3, aero_model="peters2d", states=2, elements=1).linear_system(U).A)
    mode3 = ev[np.argmin(np.abs(ev - 153.5j))]
    rho, b, L, j1 = hale.air_density_kg_m3, hale.semi_chord_m, hale.semi_span_m, hale.torsional_inertia_kg_m
    ratio = np.sin(5 * np.pi / 4) * (2 * L / (5 * np.pi)) / (L / 2)
    c_eff = 1.0 - 0.5 * ratio
    growth = np.pi * rho * b**3 * U * (c_eff - 1.0) / (4.0 * (j1 + np.pi * rho * b**4 / 8.0))
    assert mode3.real == pytest.approx(growth, rel=0.01)
    ev2 = np.linalg.eigvals(build_model(hale, 1, 3, aero_model="peters2d", states=2, elements=2).linear_system(U).A)
    assert ev2[np.argmin(np.abs(ev2 - 153.5j))].real < 0


# --- states, time marching, errors -------------------------------------------------------------------------

def test_state_counts_follow_seed_table7():
    """Peters' own states as in the seed, then the two Kuessner gust states every model carries."""
    assert build_model(seed_section(), aero_model="peters2d", states=7).n_aero_states == 7 + 2
    model = build_model(load_wing("hale"), 1, 1, aero_model="peters2d", states=8, elements=5)
    assert model.n_aero_states == 40 + 2 and len(set(model.aero.state_labels)) == 42
    assert model.aero.state_labels[-2:] == ("kussner_1", "kussner_2")


def test_inflow_eigenvalues_are_stable_and_scale_with_airspeed():
    model = build_model(load_wing("hale"), 1, 1, aero_model="peters2d", states=8, elements=5)
    e20 = np.linalg.eigvals(model.aero_at(20.0).A)
    e40 = np.linalg.eigvals(model.aero_at(40.0).A)
    assert np.all(e40.real < 0)
    assert np.abs(e40).max() == pytest.approx(2 * np.abs(e20).max(), rel=1e-10)


def test_time_marching_grows_above_flutter_and_decays_below():
    sec = seed_section()
    model = build_model(sec, aero_model="peters2d", states=8)
    speed = flutter_analysis(model, np.arange(90.0, 100.0, 1.0), track=False).flutter_speed_mps
    x0 = np.zeros(model.n_states)
    x0[1] = 0.01  # pitch, rad
    rng = np.random.default_rng(1)
    x = rng.normal(size=model.n_states)
    assert np.allclose(model.derivative(x, 70.0), model.linear_system(70.0).A @ x, rtol=1e-12, atol=1e-9)
    peaks = []
    for U in (0.95 * speed, 1.05 * speed):
        sol = solve_ivp(lambda t, y: model.derivative(y, U), (0.0, 8.0), x0, rtol=1e-8, atol=1e-11, max_step=0.01)
        pitch = np.abs(sol.y[1])
        peaks.append((pitch[sol.t < 1.0].max(), pitch[sol.t > 7.0].max()))
    assert peaks[0][1] < 0.9 * peaks[0][0] and peaks[1][1] > 1.1 * peaks[1][0]


def test_breakpoints_are_the_element_edges():
    assert breakpoints_m(load_wing("hale"), elements=4, states=8) == (0.0, 4.0, 8.0, 12.0, 16.0)


def test_bad_options_raise_value_errors_naming_them():
    sec, hale = seed_section(), load_wing("hale")
    st = build_structure(sec)
    for bad in (dict(states=0), dict(states=15), dict(states=2.5), dict(states=True)):
        with pytest.raises(ValueError, match="states"):
            peters2d_model(st, (), 0.0889, **bad)
    with pytest.raises(ValueError, match="elements"):
        peters2d_model(st, (), 0.0889, elements=2)
    with pytest.raises(ValueError, match="loads"):
        peters2d_model(st, (), 0.0889, loads="exact")
    with pytest.raises(ValueError, match="elements"):
        build_model(hale, aero_model="peters2d", elements=0)
    with pytest.raises(ValueError, match="structure"):  # quadrature built without the element edges
        peters2d_model(build_structure(hale, 1, 1), hale.flaps, 0.0889, elements=3)
