"""Integrators: RK4 stability limits and order of the compiled kernel, the reference integrator.

Independent references: the stability-boundary polynomial roots, the matrix exponential of the
linear system, the lead's `AeroelasticModel.derivative` / `linear_system`, and total energy of the
conservative beam from NonlinearBeam's energy functions.
"""
import math

import numpy as np
import pytest
from scipy.linalg import expm

from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.dynamics.integrators import (
    RK4_IMAG_AXIS_LIMIT,
    RK4_REAL_AXIS_LIMIT,
    integrate_reference,
    rk4_amplification,
    rk4_stability_radius,
    stable_substeps,
)
from wing_sim.dynamics.kernel import FastRHS
from wing_sim.structure.nonlinear import total_energy


@pytest.fixture(scope="module")
def nonlinear55(hale):
    return build_model(hale, 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True)


def test_rk4_stability_limits_against_the_boundary_polynomials():
    # negative real axis: R(-x) = 1 <=> x^3/24 - x^2/6 + x/2 - 1 = 0 (x > 0); imaginary axis: y^2 = 8
    real_root = max(r.real for r in np.roots([1 / 24, -1 / 6, 1 / 2, -1]) if abs(r.imag) < 1e-12)
    assert RK4_REAL_AXIS_LIMIT == pytest.approx(real_root, rel=1e-12)
    assert rk4_stability_radius(math.pi) == pytest.approx(real_root, rel=1e-9)
    assert rk4_stability_radius(math.pi / 2) == pytest.approx(math.sqrt(8.0), rel=1e-9)
    assert RK4_IMAG_AXIS_LIMIT == pytest.approx(math.sqrt(8.0), rel=1e-15)
    # a growing mode (right half-plane) gets the imaginary-axis limit
    assert rk4_stability_radius(0.3) == pytest.approx(math.sqrt(8.0), rel=1e-9)
    # on the boundary |R| = 1 at every angle
    for theta in np.linspace(math.pi / 2 + 0.05, math.pi, 7):
        r = rk4_stability_radius(theta)
        assert abs(rk4_amplification(r * np.exp(1j * theta))) == pytest.approx(1.0, abs=1e-9)


def test_substeps_keep_the_rk4_amplification_matrix_inside_the_unit_circle(linear55):
    """The chosen sub-step is stable for A(U) itself; a step 10 % beyond the limit is not."""
    A = linear55.linear_system(20.0).A  # below flutter: every eigenvalue decays
    lam = np.linalg.eigvals(A)
    assert lam.real.max() < 0
    for dt in (0.001, 0.005, 0.02):
        st = stable_substeps(lam, dt, margin=0.5)
        assert st.limiting_ratio <= 0.5 + 1e-12
        if st.substeps > 1:  # and the smallest count that does so
            assert stable_substeps(lam, dt * (st.substeps - 1) / st.substeps, margin=0.5).substeps == st.substeps - 1
        z = st.dt_sub_s * A
        R = np.eye(A.shape[0]) + z @ (np.eye(A.shape[0]) + z / 2 @ (np.eye(A.shape[0]) + z / 3 @ (np.eye(A.shape[0]) + z / 4)))
        assert np.abs(np.linalg.eigvals(R)).max() < 1.0
    st = stable_substeps(lam, 0.02, margin=1.0)
    h_unstable = 1.1 * st.dt_sub_s / st.limiting_ratio
    z = h_unstable * lam
    assert np.abs(rk4_amplification(z)).max() > 1.0
    # 5+5 hale at the node's 1 kHz: one RK4 step per tick, |lambda|max dt = 0.276
    st = stable_substeps(np.linalg.eigvals(linear55.linear_system(35.0).A), 0.001)
    assert st.substeps == 1
    assert st.lambda_max_abs == pytest.approx(275.66, abs=0.05)


def test_linear_system_is_the_linearisation_of_the_kernel(linear55, hale):
    """The one linearisation (`linear_system`) equals the Jacobian of the production kernel at rest.

    Also with the nonlinear terms on: they are of second and third order, so they do not enter it.
    """
    nonlinear = build_model(hale, 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True)
    for model in (linear55, nonlinear):
        kernel = FastRHS(model)
        for U in (5.0, 32.7, 40.0):
            A = model.linear_system(U).A
            eps = 1e-6
            jac = np.column_stack([(kernel.derivative(eps * e, U) - kernel.derivative(-eps * e, U)) / (2 * eps)
                                   for e in np.eye(model.n_states)])
            assert np.max(np.abs(jac - A)) < 1e-8 * np.abs(A).max()


def test_rk4_is_fourth_order_against_the_matrix_exponential(linear55):
    U = 35.0
    A = linear55.linear_system(U).A
    kernel = FastRHS(linear55)
    x0 = np.zeros(linear55.n_states)
    x0[linear55.n_modes] = 0.25  # bending-1 velocity
    x0[5] = 0.02                 # torsion-1 twist
    t_end = 1.0
    exact = expm(A * t_end) @ x0
    zero = np.zeros(kernel.n_inputs)
    errors = []
    for dt in (0.0025, 0.00125, 0.000625):
        x = x0.copy()
        for _ in range(int(round(t_end / dt))):
            kernel.step(x, U, zero, dt)
        errors.append(np.linalg.norm(x - exact) / np.linalg.norm(exact))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.25), orders  # 3.82, 3.93: the asymptotic rate
    assert errors[0] < 1e-4


def test_reference_integrator_against_the_matrix_exponential(linear55):
    U = 30.0
    A = linear55.linear_system(U).A
    x0 = np.zeros(linear55.n_states)
    x0[linear55.n_modes] = 0.5
    t_eval = np.linspace(0.0, 2.0, 5)
    t, X, stats = integrate_reference(lambda t, x: A @ x, (0.0, 2.0), x0, t_eval=t_eval)
    exact = np.array([expm(A * tk) @ x0 for tk in t_eval])
    assert np.max(np.abs(X - exact)) < 1e-9 * np.abs(exact).max()
    assert stats["nfev"] > 0
    with pytest.raises(ValueError, match="method"):
        integrate_reference(lambda t, x: A @ x, (0.0, 1.0), x0, method="Euler")


def test_fixed_step_matches_reference_on_the_nonlinear_growth(nonlinear55):
    """35 m/s from a kick, 2 s of growth into the nonlinear range: the kernel's RK4 at 1 ms vs DOP853 at
    rtol 1e-10 on the plain statement of the equations (`AeroelasticModel.derivative`)."""
    kernel = FastRHS(nonlinear55)
    x0 = np.zeros(nonlinear55.n_states)
    x0[nonlinear55.n_modes] = 3.0 / nonlinear55.structure.basis.tip_phi[0]  # 3 m/s tip velocity
    zero = np.zeros(kernel.n_inputs)
    x = x0.copy()
    for _ in range(2000):
        kernel.step(x, 35.0, zero, 0.001)
    _, X, _ = integrate_reference(lambda t, y: nonlinear55.derivative(y, 35.0), (0.0, 2.0), x0,
                                  t_eval=[2.0], rtol=1e-10)
    ref = X[-1]
    twist = nonlinear55.structure.basis.tip_theta @ ref[5:10]
    assert abs(math.degrees(twist)) > 1.0  # amplitudes where the cubic terms act
    assert np.max(np.abs(x - ref)) < 2e-5 * np.max(np.abs(ref))  # measured 7.2e-6


def test_energy_of_the_conservative_beam(hale):
    """No aero, no damping, tip 2 m / 10 deg: RK4 drift at 1 ms and 0.5 ms over two first-bending periods.

    RK4 is dissipative on the imaginary axis (|R(iy)|^2 = 1 - y^6/72 + ...: a loss ~ omega^6 dt^5 per unit
    time); measured -1.87e-3 at 1 ms, -5.6e-5 at 0.5 ms (x33). studies/nonlinear_energy_drift.py gives
    the 100-period numbers.
    """
    model = build_model(hale, 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True, damping_ratio=0.0)
    s, beam, n = model.structure, model.nonlinear, model.n_modes
    kernel = FastRHS(model, aerodynamics=False, damping=False)

    energy = lambda x: total_energy(s, beam, x[:n], x[n:2 * n])

    x0 = np.zeros(model.n_states)
    x0[0] = 2.0 / s.basis.tip_phi[0]
    x0[5] = math.radians(10.0)
    e0 = energy(x0)
    assert e0 == pytest.approx(65.897, abs=1e-3)
    zero = np.zeros(kernel.n_inputs)
    drifts = []
    for dt in (0.001, 0.0005):
        x = x0.copy()
        for _ in range(int(round(5.6 / dt))):
            kernel.step(x, 0.0, zero, dt)
        drifts.append(energy(x) / e0 - 1.0)
        assert np.all(x[2 * n:] == 0.0)  # no aerodynamic state is driven
    assert -2.5e-3 < drifts[0] < -1.0e-3  # dissipative: -1.87e-3 over 2 periods at the default step
    assert drifts[0] / drifts[1] > 16  # at least 4th order in dt (measured 33: the dt^5 dissipation law)


def test_default_step_stays_stable_across_the_validity_range(nonlinear55):
    """Tangent (Jacobian) eigenvalues at the corners of the Simulator's validity range, 45 m/s.

    The cubic terms stiffen the wing (|lambda|max 276 -> 667 rad/s at tip 6.4 m / twist 30 deg); the
    1 ms step sized on the linear A(U) with margin 0.5 still keeps dt |lambda| within half the RK4
    stability radius there.
    """
    kernel = FastRHS(nonlinear55)
    basis = nonlinear55.structure.basis
    worst = 0.0
    for deflection_m, twist_deg in ((6.4, 30.0), (0.2, 30.0), (6.4, 0.0)):
        x = np.zeros(nonlinear55.n_states)
        x[0] = deflection_m / basis.tip_phi[0]
        x[5] = math.radians(twist_deg)
        eps = 1e-7
        jac = np.column_stack([(kernel.derivative(x + eps * e, 45.0) - kernel.derivative(x - eps * e, 45.0)) / (2 * eps)
                               for e in np.eye(x.size)])
        st = stable_substeps(np.linalg.eigvals(jac), 0.001, margin=0.5)
        assert st.substeps == 1
        worst = max(worst, st.limiting_ratio)
    assert 0.2 < worst < 0.3  # measured 0.240 (0.097 for the linearisation at rest)
