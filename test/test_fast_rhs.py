"""The compiled kernel computes exactly what the plain assembly computes."""
import numpy as np
import pytest

from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.dynamics.kernel import FastRHS
from wing_sim.wing import load_wing


def rk4_reference(model, x, U, u, dt, substeps):
    h = dt / substeps
    for _ in range(substeps):
        k1 = model.derivative(x, U, u)
        k2 = model.derivative(x + 0.5 * h * k1, U, u)
        k3 = model.derivative(x + 0.5 * h * k2, U, u)
        k4 = model.derivative(x + h * k3, U, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@pytest.mark.parametrize("modes, stiffness, inertia", [((1, 1), False, False), ((3, 2), True, False),
                                                      ((5, 5), False, True), ((5, 5), True, True)])
def test_kernel_matches_assembly(modes, stiffness, inertia):
    model = build_model(load_wing("hale"), *modes, nonlinear_stiffness=stiffness, nonlinear_inertia=inertia)
    fast = FastRHS(model)
    rng = np.random.default_rng(7)
    scale = np.concatenate([np.full(model.n_modes, 0.5), np.full(model.n_modes, 2.0), np.full(model.n_aero_states, 0.1)])
    for U in (0.0, 17.0, 35.5):
        x = rng.normal(size=model.n_states) * scale
        u = rng.normal(size=model.n_inputs) * 0.05
        want = model.derivative(x, U, u)
        assert np.allclose(fast.derivative(x, U, u), want, rtol=1e-11, atol=1e-11 * np.abs(want).max())
        stepped = x.copy()
        fast.step(stepped, U, u, 1e-3, 3)
        ref = rk4_reference(model, x, U, u, 1e-3, 3)
        assert np.allclose(stepped, ref, rtol=1e-11, atol=1e-12 * np.abs(ref).max())


def test_inputs_sampled_within_the_step_keep_fourth_order():
    """A flap and a gust moving as sin(w t): sampling u at start/middle/end gives RK4's h^4 error; holding it, h^1."""
    model = build_model(load_wing("hale"), 2, 2)
    fast = FastRHS(model)
    w, U, T = 20.0, 20.0, 0.2
    beta = lambda t: np.array([0.02 * np.sin(w * t), 0.02 * w * np.cos(w * t), -0.02 * w * w * np.sin(w * t),
                               0.5 * np.sin(w * t)])

    def run(substeps, sampled):
        x = np.zeros(model.n_states)
        h = T / substeps
        if sampled:
            inputs = np.array([beta(k * h + f * h) for k in range(substeps) for f in (0.0, 0.5, 1.0)])
            fast.step(x, U, inputs, T, substeps)
        else:
            for k in range(substeps):
                fast.step(x, U, beta(k * h), h, 1)
        return x

    ref = run(3200, True)  # asymptotic range: omega_max h = 91 rad/s * 1-2 ms
    e1, e2 = (np.abs(run(n, True) - ref).max() for n in (100, 200))
    h1, h2 = (np.abs(run(n, False) - ref).max() for n in (100, 200))
    assert 12.0 < e1 / e2 < 20.0  # ~2^4
    assert 1.6 < h1 / h2 < 2.5  # ~2^1: holding the input is first order


def test_aerodynamics_off_is_the_beam_in_vacuo(hale):
    """aerodynamics=False, damping=False: x_t from the structure and NonlinearBeam alone, aero states frozen."""
    model = build_model(hale, 4, 3, nonlinear_stiffness=True, nonlinear_inertia=True)
    s, beam, n = model.structure, model.nonlinear, model.n_modes
    rng = np.random.default_rng(11)
    for damping in (False, True):
        fast = FastRHS(model, aerodynamics=False, damping=damping)
        for U in (0.0, 30.0):  # the airspeed no longer matters
            x = rng.normal(size=model.n_states) * 0.3
            eta, eta_d = x[:n], x[n:2 * n]
            force = -s.stiffness @ eta - (s.damping @ eta_d if damping else 0.0) - beam.forces(eta, eta_d)
            eta_dd = np.linalg.solve(s.mass + beam.inertia_matrix(eta), force)
            got = fast.derivative(x, U)
            np.testing.assert_allclose(got[:n], eta_d, rtol=0, atol=0)
            np.testing.assert_allclose(got[n:2 * n], eta_dd, rtol=1e-11, atol=1e-11 * np.abs(eta_dd).max())
            assert np.all(got[2 * n:] == 0.0)


def test_the_input_count_comes_from_the_assembled_operator(hale):
    """The kernel takes as many inputs as the operator has Fu/Bu columns, and checks it: the 3F flap
    inputs and the gust velocity that the assembly appends (wing_sim.aero.gust), with no kernel change."""
    model = build_model(hale, 2, 2)
    fast = FastRHS(model)
    assert fast.n_inputs == model.n_inputs == model.aero.coefficients[0].Fu.shape[1] == 3 * model.n_flaps + 1
    with pytest.raises(ValueError, match="u: expected"):
        fast.derivative(np.zeros(model.n_states), 20.0, np.zeros(model.n_inputs + 1))
