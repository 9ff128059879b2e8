"""Simulator (the node's library object), the flap actuator and offline `simulate`.

Independent references: eigenvalues of the lead's linear_system (decay/growth rates), the exact
2nd-order step response, static cantilever solutions (q0 L, q0 L^2/2, t0 L), the lead's linear
steady state -A^-1 B u.
"""
import math

import numpy as np
import pytest

from wing_sim.analysis.lco import poincare_peaks
from wing_sim.dynamics.actuator import FlapActuator
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.dynamics.runs import simulate
from wing_sim.dynamics.simulator import SimState, Simulator, ValidityLimits
from wing_sim.wing import Flap


def flutter_root(model, U):
    lam = np.linalg.eigvals(model.linear_system(U).A)
    lam = lam[lam.imag > 5.0]
    return lam[np.argmax(lam.real)]


def test_api_and_exact_time():
    sim = Simulator.from_params(wing="hale", aero_model="wagner", bending_modes=3, torsion_modes=2,
                                nonlinear_stiffness=True, nonlinear_inertia=True, structural_damping=None, dt_s=0.001)
    assert sim.n_flaps == 1 and sim.flap_limits_rad.tolist() == [0.35]
    assert sim.mode_names == ("bending_1", "bending_2", "bending_3", "torsion_1", "torsion_2")
    for _ in range(1000):
        sim.step(20.0, np.array([0.0]))
    st = sim.state()
    assert isinstance(st, SimState)
    assert st.ticks == 1000 and st.time_s == 1000 * 0.001 == sim.time_s
    assert st.valid and st.reason == ""
    assert st.eta.shape == (5,) and st.x_a.shape == (sim.model.n_aero_states,)
    st.eta[:] = 1.0  # a copy: the simulator is untouched
    assert np.all(sim.state().eta == 0.0)
    s, v, phi = sim.shape(9)
    assert s[0] == 0.0 and s[-1] == 16.0 and v.shape == phi.shape == (9,)


def test_the_stepper_keeps_fewer_than_30_instance_attributes():
    """CPython 3.11 keeps an instance's attribute loads and stores on the fast shared-key path only while
    its class's instances have fewer than 30 attributes; Simulator.step reads or writes ~30 of them per tick
    (5ed2481 had 28 attributes, the gust input made 31). A count, not a timing: group new state instead."""
    sim = Simulator.from_params(wing="hale", bending_modes=2, torsion_modes=2)
    sim.step(20.0, np.zeros(sim.n_flaps), (0.1, 0.2))  # every cache a tick can fill
    sim.shape(9), sim.root_loads(), sim.state()
    assert len(vars(sim)) < 30, sorted(vars(sim))


def test_kick_gives_the_tip_velocity_and_shape_matches_tip(hale):
    sim = Simulator(build_model(hale, 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True))
    sim.kick(tip_velocity_mps=0.8)
    st = sim.state()
    assert st.tip_deflection_rate_mps == pytest.approx(0.8, rel=1e-14)
    assert st.tip_deflection_m == 0.0
    for _ in range(300):
        sim.step(30.0)
    s, v, phi = sim.shape(17)
    st = sim.state()
    assert v[-1] == pytest.approx(st.tip_deflection_m, rel=1e-12)
    assert phi[-1] == pytest.approx(st.tip_twist_rad, rel=1e-12)
    assert abs(v[0]) < 1e-15 and phi[0] == 0.0
    sim.reset()
    assert sim.state().ticks == 0 and np.all(sim.x == 0.0)


@pytest.mark.parametrize("U", [32.0, 35.0])
def test_linear_decay_and_growth_rates_match_the_flutter_eigenvalue(linear55, U):
    """Below the linear flutter speed (32.7 m/s) the kick decays, above it grows, at the eigenvalue's rate."""
    lam = flutter_root(linear55, U)
    h = simulate(linear55, 20.0 if U < 33 else 4.0, U, sample_dt_s=0.001)
    t, p = poincare_peaks(h.time_s, h.tip_twist_rad)
    tm, m = poincare_peaks(h.time_s, -h.tip_twist_rad)  # half peak-to-peak: cancels slow non-oscillatory roots
    j = min(t.size, tm.size)
    t, amp = 0.5 * (t[:j] + tm[:j]), 0.5 * (p[:j] + m[:j])
    k = (t > 8.0) & (t < 20.0) if U < 33 else (t > 1.0) & (t < 3.5)
    rate = np.polyfit(t[k], np.log(amp[k]), 1)[0]
    omega = 2 * np.pi / np.diff(t[k]).mean()
    assert np.sign(rate) == np.sign(lam.real) == (1 if U > 33 else -1)
    assert rate == pytest.approx(lam.real, rel=2e-3)  # measured 1.8e-4 (32 m/s), 8.8e-5 (35 m/s)
    assert omega == pytest.approx(lam.imag, rel=1e-4)  # measured 1e-8, 1.7e-5


def test_leaving_the_validity_range_holds_the_state(linear55):
    sim = Simulator(linear55)
    sim.kick(0.5)
    for _ in range(10000):
        if not sim.step(40.0):
            break
    st = sim.state()
    assert not st.valid and "tip twist" in st.reason and "30.0 deg" in st.reason
    assert abs(math.degrees(st.tip_twist_rad)) == pytest.approx(30.0, abs=0.5)
    x, ticks = sim.x.copy(), sim.ticks
    assert sim.step(40.0) is False
    sim.kick(1.0)
    assert sim.ticks == ticks and np.array_equal(sim.x, x)
    sim.reset()
    assert sim.state().valid and sim.step(40.0)


def test_deflection_limit_and_non_finite_state(hale):
    sim = Simulator(build_model(hale, 2, 2), limits=ValidityLimits(max_tip_deflection_fraction=0.1))
    sim.set_state(eta=[1.0, 0.0, 0.0, 0.0])  # tip deflection 2 m > 1.6 m
    assert not sim.valid and "tip deflection" in sim.reason and "1.60 m" in sim.reason
    sim.reset()
    sim.set_state(eta_d=[np.nan, 0, 0, 0])
    assert not sim.valid and "non-finite" in sim.reason


def test_bad_input_is_refused_without_touching_the_state(hale):
    sim = Simulator(build_model(hale, 2, 2))
    sim.kick(0.3)
    x = sim.x.copy()
    for args, match in (((math.nan,), "airspeed_mps"), ((-1.0,), "airspeed_mps"), (("fast",), "airspeed_mps"),
                        ((30.0, np.zeros(2)), "flap_command_rad"), ((30.0, [math.nan]), "flap_command_rad")):
        with pytest.raises(ValueError, match=match):
            sim.step(*args)
    assert np.array_equal(sim.x, x) and sim.ticks == 0
    with pytest.raises(ValueError, match="dt_s"):
        Simulator(build_model(hale, 2, 2), dt_s=0.0)
    with pytest.raises(ValueError, match="bending_modes"):
        Simulator.from_params(bending_modes=0)
    with pytest.raises(ValueError, match="n_points"):
        sim.shape(1)


def test_substeps_follow_the_step_size(linear55):
    """dt = 20 ms needs 4 RK4 sub-steps for the 276 rad/s torsion mode; it is then stable and accurate."""
    coarse = Simulator(linear55, dt_s=0.02)
    assert coarse.substeps == 4 and coarse.stability.limiting_ratio <= 0.5
    fine = Simulator(linear55, dt_s=0.001)
    assert fine.substeps == 1
    for sim in (coarse, fine):
        sim.kick(0.5)
    for _ in range(100):  # 2 s
        coarse.step(30.0)
        for _ in range(20):
            fine.step(30.0)
    assert coarse.time_s == pytest.approx(fine.time_s, abs=1e-12)
    assert coarse.state().tip_twist_rad == pytest.approx(fine.state().tip_twist_rad, rel=1e-3, abs=1e-7)
    # above the sized airspeed the count is re-sized, not silently unstable
    sim = Simulator(linear55, dt_s=0.02, max_airspeed_mps=10.0)
    sim.step(60.0)
    assert sim.stability.limiting_ratio <= 0.5


def test_root_loads_against_static_cantilever_solutions(hale):
    """Uniform load q0 and torque t0: shear q0 L, moment q0 L^2/2, torsion t0 L (modal truncation errors)."""
    q0, t0, L = 10.0, 2.0, hale.semi_span_m
    errors = {}
    for P in (2, 5):
        sim = Simulator(build_model(hale, P, P))
        s, b = sim.model.structure, sim.model.structure.basis
        F = np.concatenate([q0 * b.phi[0].T @ b.weight_m, t0 * b.theta[0].T @ b.weight_m])
        sim.set_state(eta=np.linalg.solve(s.stiffness, F))
        st = sim.state()
        errors[P] = (st.root_shear_n / (q0 * L) - 1, st.root_bending_moment_nm / (q0 * L * L / 2) - 1,
                     st.root_torsion_nm / (t0 * L) - 1)
        assert st.tip_deflection_m == pytest.approx(q0 * L**4 / (8 * hale.ei_flap_n_m2), rel=2e-3)
    shear5, moment5, torsion5 = errors[5]
    assert abs(moment5) < 0.006 and abs(shear5) < 0.09 and abs(torsion5) < 0.045  # -0.51 %, -8.1 %, -4.0 %
    # convergence rates: moment ~ P^-2, shear and torsion ~ P^-1
    assert errors[2][1] / moment5 == pytest.approx((5 / 2) ** 2, rel=0.25)
    assert errors[2][0] / shear5 == pytest.approx(5 / 2, rel=0.2)
    assert errors[2][2] / torsion5 == pytest.approx(5 / 2, rel=0.2)


def test_actuator_step_response_is_the_exact_second_order_one():
    flap = Flap(0.0, 1.0, 0.6, limit_rad=0.35, rate_limit_rad_s=5.0, bandwidth_rad_s=60.0)
    act = FlapActuator((flap,))
    zeta, w = 0.7, 60.0
    wd = w * math.sqrt(1 - zeta**2)
    step = 0.01  # rad: peak rate 0.01 * 60 * 0.6 << 5 rad/s, no limit active
    dt = 0.0005
    for k in range(1, 201):
        act.advance(np.array([step]), dt)
        t = k * dt
        exact = step * (1 - math.exp(-zeta * w * t) * (math.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * math.sin(wd * t)))
        assert act.beta[0] == pytest.approx(exact, abs=1e-12)
    # rate limit: a 0.3 rad step moves no faster than 5 rad/s; saturation: 1 rad -> 0.35 rad
    act.reset()
    travel = []
    for _ in range(40):
        before = act.beta[0]
        act.advance(np.array([0.3]), 0.001)
        travel.append(act.beta[0] - before)
        assert abs(act.beta_t[0]) <= 5.0
    assert max(travel) == pytest.approx(0.005, rel=1e-9)
    act.reset()
    for _ in range(2000):
        act.advance(np.array([1.0]), 0.001)
    assert act.beta[0] == pytest.approx(0.35, abs=1e-9) and act.beta_t[0] == 0.0 and act.beta_tt[0] == 0.0
    u = act.inputs()
    assert u.tolist() == [act.beta[0], 0.0, 0.0]


def test_constant_flap_settles_on_the_linear_static_solution(hale):
    """At 20 m/s (stable), 0.05 rad of aileron: the response settles on x = -A^-1 B u of linear_system."""
    model = build_model(hale, 3, 3, damping_ratio=0.05)
    sim = Simulator(model)
    for _ in range(25000):
        sim.step(20.0, [0.05])
    ls = model.linear_system(20.0)
    u = np.array([0.05, 0.0, 0.0, 0.0])  # flap, its rate and acceleration, no gust
    x_ss = -np.linalg.solve(ls.A, ls.B @ u)
    st = sim.state()
    tip_ss = ls.C @ x_ss
    assert st.flap_rad[0] == pytest.approx(0.05, abs=1e-12)
    assert st.tip_twist_rad == pytest.approx(tip_ss[1], rel=1e-3)
    assert st.tip_deflection_m == pytest.approx(tip_ss[0], rel=1e-3)
    assert abs(tip_ss[1]) > 1e-3  # the aileron does twist the wing


@pytest.mark.parametrize("flap", [lambda t: [0.1 * math.sin(2 * math.pi * t)], lambda t: [0.3 if t > 0.2 else 0.0]],
                         ids=["sine", "rate-limited-step"])
def test_offline_fixed_and_reference_agree_with_flap_input_and_kicks(hale, flap):
    """Airspeed ramp, flap command, two kicks: the discrete path vs DOP853 on wing + continuous actuator law."""
    model = build_model(hale, 2, 2, nonlinear_stiffness=True, nonlinear_inertia=True)
    runs = [simulate(model, 1.0, lambda t: 30.0 + 2 * t, flap, kick_tip_velocity_mps=0.3, kicks=((0.5, 0.4),),
                     integrator=kind, sample_dt_s=0.01) for kind in ("fixed", "reference")]
    fixed, ref = runs
    assert fixed.time_s.size == ref.time_s.size == 101
    assert np.allclose(fixed.time_s, ref.time_s, atol=1e-12)
    scale = np.abs(ref.tip_twist_rad).max()
    assert scale > 0.02  # the flap more than doubles the twist of the kicks alone (0.011 rad)
    assert np.max(np.abs(fixed.tip_twist_rad - ref.tip_twist_rad)) < 5e-4 * scale  # measured 4.5e-5, 1.3e-4
    assert np.max(np.abs(fixed.tip_deflection_m - ref.tip_deflection_m)) < 5e-4 * np.abs(ref.tip_deflection_m).max()
    assert np.max(np.abs(fixed.flap_rad - ref.flap_rad)) < 1e-5
    assert fixed.airspeed_mps[-1] == pytest.approx(32.0, abs=2e-3) and ref.airspeed_mps[-1] == pytest.approx(32.0)
    assert fixed.info["integrator"] == "fixed" and ref.info["nfev"] > 0


def test_min_substeps_refines_the_step(linear55):
    sim = Simulator(linear55, dt_s=0.001, min_substeps=4)
    assert sim.substeps == 4 and sim.stability.dt_sub_s == pytest.approx(0.00025)
    assert sim.stability.h_lambda_max == pytest.approx(0.276411 / 4, rel=1e-4)
    with pytest.raises(ValueError, match="min_substeps"):
        Simulator(linear55, min_substeps=0)


def test_batched_fixed_run_equals_tick_by_tick():
    """simulate() batches ticks at constant inputs into one compiled call: same numbers as stepping."""
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.dynamics.runs import simulate
    from wing_sim.dynamics.simulator import Simulator
    from wing_sim.wing import load_wing

    model = build_model(load_wing("hale"), 3, 3, nonlinear_stiffness=True, nonlinear_inertia=True)
    batched = simulate(model, 2.0, 35.0, kicks=((0.7, 0.3),), sample_dt_s=0.005)
    sim = Simulator(model, dt_s=0.001)
    sim.kick(0.5)
    rows = []
    for k in range(2000):
        if k == 700:
            sim.kick(0.3)
        sim.step(35.0, None)
        if sim.ticks % 5 == 0:
            rows.append(sim.x[:model.n_modes].copy())
    assert np.allclose(batched.eta[1:], np.array(rows), rtol=1e-12, atol=1e-14)


def test_batched_run_is_held_where_tick_by_tick_is():
    """A linear model above flutter leaves the validity range: the batched run stops at the same sample."""
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.dynamics.runs import simulate
    from wing_sim.dynamics.simulator import Simulator
    from wing_sim.wing import load_wing

    model = build_model(load_wing("hale"), 2, 2)
    batched = simulate(model, 30.0, 36.0, sample_dt_s=0.005)
    sim = Simulator(model, dt_s=0.001)
    sim.kick(0.5)
    while sim.step(36.0, None):
        pass
    assert not batched.valid and "tip twist" in batched.reason
    # tick by tick stops at the first invalid tick; the batched run at the sample (5 ticks) holding it
    assert 0.0 <= batched.time_s[-1] - sim.time_s < 0.005 + 1e-12
    assert abs(batched.tip_twist_rad[-1]) > sim.limits.max_tip_twist_rad


def test_warm_up_changes_neither_the_state_nor_later_steps(hale):
    """Simulator.warm_up (called by the node before its real-time loop) is a zero-length step on a
    copy: bit-identical results to a simulator that was not warmed."""
    model = build_model(hale, 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True)
    warmed, cold = Simulator(model), Simulator(model)
    for sim in (warmed, cold):
        sim.kick(0.5)
        sim.step(36.0, [0.0])
    before = warmed.x.copy()
    warmed.warm_up()
    np.testing.assert_array_equal(warmed.x, before)
    assert warmed.ticks == cold.ticks == 1
    for k in range(300):
        flap = [0.02 * math.sin(0.05 * k)]
        warmed.step(36.0 + 0.01 * k, flap)
        cold.step(36.0 + 0.01 * k, flap)
    np.testing.assert_array_equal(warmed.x, cold.x)


def test_lco_at_36_mps_equals_the_run_before_the_one_kernel_refactor():
    """hale 5+5 nonlinear, 36 m/s from a 0.5 m/s kick, 60 s at 1 ms (`wing-sim simulate --speed 36`):
    the LCO measured before the numpy right-hand side was removed (main at 6119917) and now, to 1e-9.
    Every recorded column agreed to 1.1e-13 when the kernel took over (issue 13)."""
    from wing_sim.analysis.lco import lco_summary
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.dynamics.runs import simulate
    from wing_sim.wing import load_wing

    model = build_model(load_wing("hale"), 5, 5, nonlinear_stiffness=True, nonlinear_inertia=True)
    history = simulate(model, 60.0, 36.0)
    lco = lco_summary(history.time_s, history.tip_deflection_m, history.tip_twist_rad, history.valid)["lco"]
    assert abs(lco["tip_twist_amplitude_deg"] - 7.86671336498001) < 1e-9
    assert abs(lco["tip_deflection_amplitude_m"] - 0.06311205670417284) < 1e-9
    assert abs(lco["frequency_hz"] - 3.4893636509859314) < 1e-9
