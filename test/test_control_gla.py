"""Gust-load alleviation and gain scheduling (wing_sim.control.gla, design with turbulence,
ScheduledController), checked on the linear model.

The RMS of the closed loop in Dryden turbulence comes from two paths that share no computation
beyond the plant matrices: the discrete Lyapunov equation of the loop with the shaping filter inside
(its noise covariance from Van Loan), and the PSD integral of the exact Dryden spectrum through the
closed-loop frequency response, from 1e-4 rad/s. The open loop also matches the continuous-time
Lyapunov figure of analysis.gust_response (1481.6 N m, docs/gusts.md). The long time-domain and
nonlinear runs are in studies/control_gla.py (results in studies/results/), not here.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wing_sim.analysis.gust_response import lyapunov_rms
from wing_sim.control import gla
from wing_sim.control.analysis import closed_loop_matrix, loop_margins
from wing_sim.control.closed_loop import run_closed_loop
from wing_sim.control.controller import ScheduledController, load_controller
from wing_sim.control.design import design_plant
from wing_sim.disturbances.turbulence import TurbulenceSpec
from wing_sim.dynamics.simulator import Simulator

DT, U_GLA = 1e-3, 25.0
CONTROLLERS = Path(__file__).resolve().parent.parent / "config" / "controllers"
SPEC = TurbulenceSpec("dryden", 1.0, 533.4, 1)


@pytest.fixture(scope="module")
def model():
    return Simulator.from_params("hale", dt_s=DT).model


@pytest.fixture(scope="module")
def gla_controller():
    return load_controller(str(CONTROLLERS / "gla_lqg_25.npz"))


def test_open_loop_covariance_equals_the_continuous_lyapunov_and_the_psd(model):
    cov = gla.covariance_rms(model, None, SPEC, U_GLA, DT)
    psd = gla.psd_rms(model, None, SPEC, U_GLA, DT)
    cont = lyapunov_rms(model, U_GLA, SPEC)
    assert cov["root_bending_moment_nm"] == pytest.approx(cont["root_bending_moment_nm"], rel=1e-9)
    assert cov["tip_deflection_m"] == pytest.approx(cont["tip_deflection_m"], rel=1e-9)
    assert psd["root_bending_moment_nm"] == pytest.approx(cov["root_bending_moment_nm"], rel=1e-6)
    assert cov["root_bending_moment_nm"] == pytest.approx(1481.6, abs=0.1)
    assert cov["flap_rad"] == 0.0


def test_gla_design_lowers_the_rms_root_moment_by_40_percent_inside_the_flap_limits(model, gla_controller):
    cov = gla.covariance_rms(model, gla_controller, SPEC, U_GLA, DT)
    psd = gla.psd_rms(model, gla_controller, SPEC, U_GLA, DT)
    for name in gla.GLA_OUTPUTS:
        assert psd[name] == pytest.approx(cov[name], rel=1e-4)
    assert cov["root_bending_moment_nm"] == pytest.approx(890.6, abs=0.5)      # 1481.6 open loop: -39.9 %
    assert 1.0 - cov["root_bending_moment_nm"] / 1481.6 >= 0.30
    # flap RMS 0.102 rad and 0.106 rad/s: the 0.35 rad and 5 rad/s limits are 3.4 and 47 sigma away
    assert cov["flap_rad"] == pytest.approx(0.1019, abs=5e-4) and cov["flap_rad"] < 0.35 / 3
    assert cov["flap_rate_rad_s"] == pytest.approx(0.1063, abs=5e-4) and cov["flap_rate_rad_s"] < 5.0 / 3
    assert psd["fraction_below_0p1_rad_s"]["root_bending_moment_nm"] == pytest.approx(0.693, abs=0.002)


def test_flutter_controller_alone_at_25_mps_needs_more_flap_than_the_limits_allow_at_1_mps(model):
    cov = gla.covariance_rms(model, load_controller(str(CONTROLLERS / "flutter_lqg_36.npz")), SPEC, U_GLA, DT)
    assert cov["root_bending_moment_nm"] == pytest.approx(247.8, abs=0.2)    # -83 %
    assert cov["flap_rad"] == pytest.approx(0.2243, abs=5e-4)                # 0.64 of the 0.35 rad limit


def test_gla_design_keeps_the_loop_stable_with_margins_at_its_speed(model, gla_controller):
    plant = design_plant(model, U_GLA, DT)
    rho = np.abs(np.linalg.eigvals(closed_loop_matrix(plant, gla_controller))).max()
    assert rho < 1.0
    upper, lower, phase = loop_margins(plant, gla_controller)
    assert min(upper, lower) >= 6.0 and phase >= 45.0


def test_scheduled_file_interpolates_its_designs_and_steps_like_the_frozen_controller(tmp_path):
    sched = load_controller(str(CONTROLLERS / "flutter_lqg_scheduled.npz"))
    assert isinstance(sched, ScheduledController) and sched.design_airspeed_mps == (30.0, 34.0, 36.0, 38.0, 40.0)
    d = sched.designs
    assert np.array_equal(sched.at(36.0).A, d[2].A) and np.array_equal(sched.at(45.0).D, d[4].D)
    assert np.allclose(sched.at(35.0).C, 0.5 * (d[1].C + d[2].C), rtol=0, atol=1e-12 * np.abs(d[1].C).max())
    assert np.allclose(sched.at(15.0).D, 0.25 * d[0].D) and not np.any(sched.at(0.0).D)
    path = tmp_path / "s.npz"
    sched.save(str(path))
    again = load_controller(str(path))
    y = np.array([0.1, 0.01, -0.02, 3.0])
    frozen = sched.at(37.0)
    frozen.reset()
    again.reset()
    for _ in range(3):
        assert np.array_equal(again.step(y, 37.0), frozen.step(y))
    with pytest.raises(ValueError, match="at least two"):
        ScheduledController(d[:1])


def test_scheduled_controller_holds_the_loop_past_the_single_designs_flutter_speed(model):
    single = load_controller(str(CONTROLLERS / "flutter_lqg_36.npz"))
    sched = load_controller(str(CONTROLLERS / "flutter_lqg_scheduled.npz"))
    plant = design_plant(model, 41.0, DT)
    growth = lambda c: np.log(np.abs(np.linalg.eigvals(closed_loop_matrix(plant, c))).max()) / DT
    assert growth(single) > 0.0 > growth(sched)                      # single: closed-loop flutter at 40.99 m/s
    plant = design_plant(model, 40.0, DT)
    upper, lower, phase = loop_margins(plant, sched)
    assert min(upper, lower) >= 6.0 and phase >= 45.0


def test_run_closed_loop_records_every_nth_tick(model):
    ctrl = load_controller(str(CONTROLLERS / "flutter_lqg_36.npz"))
    full = run_closed_loop(Simulator(model, dt_s=DT), ctrl, 0.05, 36.0, kicks=((0.0, 0.1),))
    sparse = run_closed_loop(Simulator(model, dt_s=DT), ctrl, 0.05, 36.0, kicks=((0.0, 0.1),), record_every=10)
    assert np.array_equal(sparse.tip_twist_rad, full.tip_twist_rad[9::10]) and sparse.info["ticks"] == 50
    with pytest.raises(ValueError, match="record_every"):
        run_closed_loop(Simulator(model, dt_s=DT), ctrl, 0.01, 36.0, record_every=0)


def test_design_speed_option_refuses_bad_lists():
    from wing_sim.cli.control import _speeds

    assert _speeds("40,30") == [30.0, 40.0]
    for bad in ("30,x", "30,30", "-5", "nan"):
        with pytest.raises(ValueError, match="--speed"):
            _speeds(bad)
