"""Wagner state space against Theodorsen's closed-form frequency-domain loads."""
import numpy as np
import pytest

from wing_sim.aero.theodorsen import flap_t_functions, jones_wagner_c, theodorsen_c
from wing_sim.aero.wagner import wagner_model
from wing_sim.structure.galerkin import build_structure
from wing_sim.wing import load_wing, wing_from_dict

B, A_EA, RHO, C_HINGE = 0.9, -0.3, 1.2, 0.5


def section(flaps=()):
    return wing_from_dict(dict(kind="typical_section", semi_chord_m=B, mass_kg_m=10.0, inertia_cg_kg_m=1.0,
                               plunge_stiffness_n_m2=1e3, pitch_stiffness_n_rad=1e3, air_density_kg_m3=RHO,
                               elastic_axis_a=A_EA, flaps=list(flaps)))


def frequency_response(system, omega, eta_hat, u_hat):
    """Complex loads of the state-space model for harmonic motion e^{i omega t}."""
    s = 1j * omega
    xa = np.linalg.solve(s * np.eye(system.n_states) - system.A,
                         (system.B0 + s * system.B1 + s * s * system.B2) @ eta_hat + system.Bu @ u_hat)
    return (system.Kq + s * system.Cq + s * s * system.Mq) @ eta_hat + system.E @ xa + system.Fu @ u_hat


def theodorsen_loads(U, omega, h_up, theta, ck):
    """Theodorsen's lift (up) and moment about the EA (nose up), written out independently."""
    k = omega * B / U
    s = 1j * omega
    hd = -h_up  # Theodorsen's h is positive down
    lift_nc = RHO * np.pi * B**2 * (s * s * hd + U * s * theta - B * A_EA * s * s * theta)
    w34 = U * theta + s * hd + B * (0.5 - A_EA) * s * theta
    lift_c = 2 * np.pi * RHO * U * B * ck(k) * w34
    m_nc = -RHO * np.pi * B**2 * ((0.5 - A_EA) * U * B * s * theta + B**2 * (1 / 8 + A_EA**2) * s * s * theta
                                  - A_EA * B * s * s * hd)
    m_c = B * (0.5 + A_EA) * lift_c
    return np.array([lift_nc + lift_c, m_nc + m_c])


@pytest.mark.parametrize("k", [0.02, 0.1, 0.3, 0.8, 2.0])
@pytest.mark.parametrize("motion", [(1.0, 0.0), (0.0, 1.0), (0.3, -0.7)])
def test_section_state_space_equals_theodorsen_with_jones_ck(k, motion):
    sec = section()
    model = wagner_model(build_structure(sec), (), RHO)
    U = 40.0
    omega = k * U / B
    got = frequency_response(model.at(U), omega, np.array(motion, complex), np.zeros(0))
    want = theodorsen_loads(U, omega, *motion, jones_wagner_c)
    assert np.allclose(got, want, rtol=1e-10, atol=1e-9 * np.abs(want).max())
    exact = theodorsen_loads(U, omega, *motion, theodorsen_c)
    assert np.abs(got - exact).max() < 0.03 * np.abs(exact).max()  # Jones' fit of Wagner's function


def test_section_has_two_lag_states_and_wing_has_2p_plus_2q():
    assert wagner_model(build_structure(section()), (), RHO).n_states == 2
    hale = load_wing("hale")
    for p, q in [(1, 1), (3, 2), (5, 5)]:
        assert wagner_model(build_structure(hale, p, q), hale.flaps, 0.0889).n_states == 2 * (p + q + len(hale.flaps))


@pytest.mark.parametrize("c", [-0.2, 0.4, 0.6, 0.8])
def test_quasi_steady_flap_lift_is_thin_airfoil_theory(c):
    sec = section([dict(hinge_semichords=c)])
    U = 30.0
    system = wagner_model(build_structure(sec), sec.flaps, RHO).at(U)
    beta = 0.01
    u = np.array([beta, 0.0, 0.0])
    xa = -np.linalg.solve(system.A, system.Bu @ u)  # steady state of the lag states
    lift = (system.Fu @ u + system.E @ xa)[0]
    cl_per_rad = lift / (0.5 * RHO * U**2 * 2 * B) / beta
    t10 = np.sqrt(1 - c * c) + np.arccos(c)
    assert cl_per_rad == pytest.approx(2 * t10, rel=5e-3)
    assert flap_t_functions(c)["T10"] == pytest.approx(t10, rel=1e-14)


def test_wing_flap_lift_scales_with_flap_span():
    hale = load_wing("hale")
    s = build_structure(hale, 1, 1)
    system = wagner_model(s, hale.flaps, hale.air_density_kg_m3).at(20.0)
    u = np.zeros(3 * len(hale.flaps))
    u[0] = 0.01
    xa = -np.linalg.solve(system.A, system.Bu @ u)
    q_bend = (system.Fu @ u + system.E @ xa)[0]
    flap = hale.flaps[0]
    t10 = flap_t_functions(flap.hinge_semichords)["T10"]
    lift_per_span = 2 * t10 * 0.5 * hale.air_density_kg_m3 * 20.0**2 * 2 * hale.semi_chord_m * 0.01
    basis = s.basis
    inside = (basis.s_m > flap.span_start_m) & (basis.s_m < flap.span_end_m)
    expected = lift_per_span * np.sum(basis.weight_m[inside] * basis.phi[0][inside, 0])
    assert q_bend == pytest.approx(expected, rel=1e-9)
