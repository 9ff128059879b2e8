"""The gust lift in the assembled model: Kuessner's step response, Sears' frequency response, 1-cos gusts,
the 25.341 amplitude rule, and the gust input through the kernel, the Simulator and the offline run."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.special import hankel2, jv

from wing_sim.aero.gust import KUSSNER_TWO_TERM, kussner
from wing_sim.disturbances.discrete import (
    OneMinusCosineGust,
    cs25_alleviation_factor,
    cs25_gust_amplitude,
    cs25_reference_velocity,
    parse_gust,
)
from wing_sim.disturbances.gust_input import GustInput
from wing_sim.disturbances.turbulence import TurbulenceSpec
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.dynamics.runs import simulate
from wing_sim.dynamics.simulator import Simulator
from wing_sim.wing import load_wing

U = 25.0
SEARS_K = (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0)


def sears(k):
    """Sears' function S(k) (gust referred to mid-chord), from Bessel and Hankel functions."""
    c = hankel2(1, k) / (hankel2(1, k) + 1j * hankel2(0, k))
    return (jv(0, k) - 1j * jv(1, k)) * c + 1j * jv(1, k)


def gust_block(model, airspeed):
    """(E, A, Bu) of the Kuessner states and the gust column at U."""
    a = model.aero_at(airspeed)
    return a.E[:, -2:], a.A[-2:, -2:], a.Bu[-2:, model.gust_input:model.gust_input + 1]


def test_gust_states_and_input_are_part_of_every_model(linear55):
    assert linear55.aero.state_labels[-2:] == ("kussner_1", "kussner_2")
    assert linear55.input_labels[-1] == "gust_velocity_mps" and linear55.n_inputs == 3 * linear55.n_flaps + 1
    E, A, Bu = gust_block(linear55, U)
    # not driven by the wing: no structural coupling into the gust states, no direct feed of w_g into the loads
    a = linear55.aero_at(U)
    assert not np.any(a.B0[-2:]) and not np.any(a.B1[-2:]) and not np.any(a.B2[-2:]) and not np.any(a.Fu[:, -1])
    assert not np.any(a.A[-2:, :-2]) and not np.any(a.A[:-2, -2:]) and not np.any(a.Bu[:-2, -1])
    for p, c in enumerate(linear55.aero.coefficients):  # everything linear in U
        assert p == 1 or (not np.any(c.E[:, -2:]) and not np.any(c.A[-2:, -2:]) and not np.any(c.Bu[:, -1]))


def test_step_gust_reproduces_kussner_exactly_in_the_linear_system(linear55):
    """Exact solution of the linear system for w_g = w0 from rest: sum A_j z_j = w0 psi(U t / b) to 1e-12."""
    ls = linear55.linear_system(U)
    b, w0 = linear55.structure.basis.semi_chord_m, 2.0
    n = ls.A.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n], aug[:n, n] = ls.A, ls.B[:, -1] * w0
    for t in (0.0, 0.01, 0.1, 0.5, 2.0, 10.0):
        x = expm(aug * t)[:n, n]
        z = x[-2:]
        assert sum(a * zj for (a, _), zj in zip(KUSSNER_TWO_TERM, z)) == pytest.approx(
            w0 * float(kussner(U * t / b)), abs=1e-12)


def test_step_gust_through_the_simulator_reproduces_kussner_to_1e8(hale):
    """The real stepping path (compiled RK4, 2 sub-steps of 0.5 ms) on the hale wing, 5 + 5 modes, nonlinear."""
    model = build_model(hale, 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True)
    sim = Simulator(model, min_substeps=2)
    b, w0 = hale.semi_chord_m, 1.0
    worst = 0.0
    for k in range(3000):
        sim.step(U, None, w0)
        z = sim.x[-2:]
        worst = max(worst, abs(0.5 * z[0] + 0.5 * z[1] - w0 * float(kussner(U * (k + 1) * sim.dt_s / b))))
    assert worst < 1e-8
    assert sim.tip()[0] > 0.1  # and the wing goes up


def test_rigid_section_gust_lift_is_the_two_term_sears_fit(tmp_path):
    """Typical section held rigid: L_g(i w) / (2 pi rho U b w_g) from the model's own matrices equals
    sum A_j beta_j / (beta_j + i k) (k = w b / U) to 1e-12, and lies within the tabulated distance of
    Sears' exact |S(k)| (docs/gusts.md): |fit| / |S| - 1 in [-9.5 %, +5.1 %] for k = 0.05..2."""
    section = load_wing("typical_section")
    model = build_model(section)
    E, A, Bu = gust_block(model, U)
    b, rho = section.semi_chord_m, section.air_density_kg_m3
    for k in SEARS_K:
        w = k * U / b
        response = (E @ np.linalg.solve(1j * w * np.eye(2) - A, Bu))[0, 0] / (2 * math.pi * rho * U * b)
        fit = sum(a * beta / (beta + 1j * k) for a, beta in KUSSNER_TWO_TERM)
        assert response == pytest.approx(fit, abs=1e-12)
        # moment about the elastic axis: lift at the quarter chord
        moment = (E @ np.linalg.solve(1j * w * np.eye(2) - A, Bu))[1, 0]
        assert moment == pytest.approx(b * (0.5 + section.elastic_axis_a) * response * 2 * math.pi * rho * U * b, rel=1e-12)
        ratio = abs(fit) / abs(sears(k)) - 1.0
        assert -0.095 < ratio < 0.051
    # at low frequency both tend to the quasi-steady lift
    assert abs(sears(1e-4)) == pytest.approx(1.0, abs=1e-3)


def test_one_minus_cosine_shape_and_the_cs25_rule():
    g = OneMinusCosineGust(amplitude_mps=2.0, gradient_m=10.0, start_s=1.0)
    t_peak = 1.0 + 10.0 / U
    assert float(g.velocity(t_peak, U)) == pytest.approx(2.0, abs=1e-12)
    assert float(g.velocity(0.999, U)) == 0.0 and float(g.velocity(1.0 + 2 * 10.0 / U + 1e-9, U)) == 0.0
    assert float(g.velocity(1.0 + 5.0 / U, U)) == pytest.approx(1.0, abs=1e-12)  # half way up at H/2
    assert g.duration_s(U) == pytest.approx(0.8)
    # CS-25.341(a)(4)-(6): U_ref F_g at H = 107 m, (9/107)^(1/6) of it at H = 9 m
    assert cs25_reference_velocity(0.0) == 17.07 and cs25_reference_velocity(4572.0) == pytest.approx(13.41)
    assert cs25_reference_velocity(18288.0) == pytest.approx(6.36)
    assert cs25_gust_amplitude(107.0, 17.07) == pytest.approx(17.07)
    assert cs25_gust_amplitude(9.0, 17.07, 0.8) == pytest.approx(17.07 * 0.8 * (9 / 107) ** (1 / 6))
    assert cs25_alleviation_factor(0.0, 1.0, 1.0) == pytest.approx(1.0)  # F_gz = 1, F_gm = sqrt(tan(pi/4))
    with pytest.raises(ValueError, match="gradient_m"):
        cs25_gust_amplitude(120.0, 17.07)


def test_gust_option_parsing_names_the_bad_key():
    g = parse_gust("1cos:amplitude=1,gradient=10,start=2")
    assert (g.amplitude_mps, g.gradient_m, g.start_s) == (1.0, 10.0, 2.0)
    with pytest.raises(ValueError, match=r"--gust: unknown key 'amp'"):
        parse_gust("1cos:amp=1")
    with pytest.raises(ValueError, match=r"--gust: gradient must be a number"):
        parse_gust("1cos:gradient=ten")
    with pytest.raises(ValueError, match=r"--gust: gust gradient: must be a positive"):
        parse_gust("1cos:gradient=-1")
    with pytest.raises(ValueError, match=r"--gust: the gust shape must be 1cos"):
        parse_gust("sharp:amplitude=1")


def test_simulator_refuses_a_bad_gust_and_keeps_its_state(linear55):
    sim = Simulator(linear55)
    sim.step(U, None, 0.5)
    before = sim.x.copy()
    for bad in (math.nan, (0.0, math.inf), (1.0, 2.0, 3.0), "up"):
        with pytest.raises(ValueError, match="gust_mps"):
            sim.step(U, None, bad)
    assert np.array_equal(sim.x, before)


def test_compiled_gust_record_equals_tick_by_tick_steps(linear55):
    """record_gust (offline) and step((w_k, w_k+1)) (the node) apply the same numbers the same way."""
    spec = TurbulenceSpec("dryden", 1.0, 50.0, 3)
    gusts = (OneMinusCosineGust(1.0, 10.0, 0.05),)
    a, b = Simulator(linear55), Simulator(linear55)
    ga, gb = GustInput(a.dt_s, spec, gusts), GustInput(b.dt_s, spec, gusts)
    rows = a.record_gust(ga.series(400, U), 10, U)
    for k in range(400):
        b.step(U, None, gb.pair(U))
        if (k + 1) % 10 == 0:
            assert np.allclose(rows[(k + 1) // 10 - 1], b.x, rtol=0, atol=1e-13 * max(1.0, np.abs(b.x).max()))
    assert a.gust_mps == b.gust_mps and np.abs(rows).max() > 0


def test_offline_one_minus_cosine_run_peaks_after_the_gust(linear55):
    h = simulate(linear55, 6.0, U, kick_tip_velocity_mps=0.0, gusts=(OneMinusCosineGust(1.0, 10.0, 1.0),))
    assert h.gust_mps.max() == pytest.approx(1.0, abs=1e-9) and h.gust_mps[h.time_s < 1.0].max() == 0.0
    assert h.time_s[np.argmax(h.gust_mps)] == pytest.approx(1.4, abs=0.006)
    assert h.tip_deflection_m.max() > 0.1 and h.root_bending_moment_nm.max() > 0
    with pytest.raises(ValueError, match="fixed-step"):
        simulate(linear55, 1.0, U, integrator="reference", gusts=(OneMinusCosineGust(),))
