"""Flutter suppression: sensors, LQG design, linear analysis and the nonlinear closed loop (wing_sim.control).

Checked against what the design did not produce: python-control's closed-loop poles against the
matrix assembled here; the accelerometer against a central difference of the tip rate; the
nonlinear closed loop at a tiny kick against the linear discrete prediction.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from wing_sim.control.analysis import analyze_speed, closed_loop_matrix, python_control_poles
from wing_sim.control.closed_loop import run_closed_loop
from wing_sim.control.controller import DiscreteController, load_controller
from wing_sim.control.design import design_lqg, design_plant
from wing_sim.control.sensors import SensorModel, SensorNoise
from wing_sim.dynamics.simulator import Simulator

DT = 1e-3


@pytest.fixture(scope="module")
def sim_factory():
    return lambda dt=DT: Simulator.from_params("hale", dt_s=dt)


@pytest.fixture(scope="module")
def controller(sim_factory):
    return design_lqg(sim_factory().model, 36.0, DT, schedule="dynamic_pressure")


def test_poles_python_control_equal_the_hand_assembled_closed_loop(sim_factory, controller):
    model = sim_factory().model
    for U in (20.0, 36.0):
        plant = design_plant(model, U, DT)
        ours = np.sort(np.abs(np.linalg.eigvals(closed_loop_matrix(plant, controller))))
        theirs = np.sort(np.abs(python_control_poles(plant, controller)))
        assert ours.shape == theirs.shape
        assert np.max(np.abs(ours - theirs)) < 1e-9


def test_design_stabilises_past_divergence_with_margins(sim_factory, controller):
    model = sim_factory().model
    for U, growth_ol_min in ((36.0, 1.0), (37.6, 1.0)):
        p = analyze_speed(model, controller, U, effort=(U == 36.0))
        assert p.open_loop_growth_1_s > growth_ol_min           # the open loop flutters here
        assert p.closed_loop_growth_1_s < -0.05                 # the closed loop decays
        assert p.gain_margin_db >= 6.0 and p.phase_margin_deg >= 45.0
        assert p.disk_gain_margin_db <= p.gain_margin_db + 1e-6   # a disk margin is a lower bound
    p = analyze_speed(model, controller, 36.0)
    assert p.peak_flap_rad < 0.35 and p.peak_flap_rate_rad_s < 5.0   # inside the actuator limits


def test_accelerometer_is_the_derivative_of_the_tip_rate(sim_factory):
    sim = sim_factory(1e-4)
    sensors = SensorModel(sim.model)
    sim.kick(0.5)
    for _ in range(1500):
        sim.step(36.0)
    before = sim.tip()[2]
    sim.step(36.0)
    phi = sim.tip()[1]
    acc = sensors.measure(sim).linear_acceleration_mps2
    sim.step(36.0)
    central = (sim.tip()[2] - before) / 2e-4
    assert acc[2] / math.cos(phi) == pytest.approx(central, rel=2e-4)
    assert acc[0] == pytest.approx(math.tan(phi) * acc[2], rel=1e-12)


def test_noise_is_seeded_and_white(sim_factory):
    sim = sim_factory()
    noise = SensorNoise(acceleration_mps2=0.1, angular_rate_rad_s=0.01, root_moment_nm=2.0, seed=7)
    a, b = SensorModel(sim.model, noise), SensorModel(sim.model, noise)
    ra = np.array([a.measure(sim).vector() for _ in range(2000)])
    rb = np.array([b.measure(sim).vector() for _ in range(2000)])
    assert np.array_equal(ra, rb)
    assert np.std(ra, axis=0) == pytest.approx([0.1, 0.01, 0.01, 2.0], rel=0.08)
    with pytest.raises(ValueError, match="acceleration_mps2"):
        SensorNoise(acceleration_mps2=-1.0)


def test_nonlinear_loop_at_a_tiny_kick_follows_the_linear_prediction(sim_factory, controller):
    sim = sim_factory()
    v, n_ticks = 1e-3, 2000
    history = run_closed_loop(sim, controller, n_ticks * DT, 36.0, kicks=((0.0, v),))
    plant = design_plant(sim.model, 36.0, DT)
    Acl = closed_loop_matrix(plant, controller)
    basis = sim.model.structure.basis
    z = np.zeros(Acl.shape[0])
    z[:plant.A.shape[0]] = plant.A @ plant.kick_state(basis.tip_phi[0], v)   # tick 1: no command yet
    twist = []
    for _ in range(n_ticks):
        twist.append(basis.tip_theta @ z[basis.n_bending:basis.n_modes])
        z = Acl @ z
    twist = np.array(twist)
    assert np.max(np.abs(twist - history.tip_twist_rad)) < 2e-3 * np.max(np.abs(twist))


def test_controller_file_round_trip_and_errors(tmp_path, controller):
    path = tmp_path / "c.npz"
    controller.save(str(path))
    loaded = load_controller(str(path))
    assert np.array_equal(loaded.A, controller.A) and loaded.input_names == controller.input_names
    assert loaded.schedule == "dynamic_pressure" and loaded.weights == controller.weights
    y = np.array([0.1, 0.01, -0.02, 3.0])
    controller.reset()
    assert np.array_equal(loaded.step(y, 30.0), controller.step(y, 30.0))
    assert loaded.gain(0.0) == 0.0 and loaded.gain(72.0) == 1.0
    with pytest.raises(ValueError, match="schedule"):
        DiscreteController(np.eye(1), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)), 1e-3, ("a",), ("b",), 1.0,
                           schedule="bogus")
    np.savez(tmp_path / "bad.npz", A=np.eye(1))
    with pytest.raises(ValueError, match="missing B"):
        load_controller(str(tmp_path / "bad.npz"))


def test_36_mps_kick_decays_closed_loop_inside_the_limits(sim_factory, controller):
    """The kick that grows into the 7.9 deg LCO open loop: < 1 % of that amplitude within 10 s."""
    sim = sim_factory()
    history = run_closed_loop(sim, controller, 10.0, 36.0, kicks=((0.0, 0.5),))
    assert history.valid
    last = history.time_s > 9.0
    assert np.degrees(np.abs(history.tip_twist_rad[last])).max() < 0.01 * 7.9
    assert np.abs(history.flap_rad).max() < 0.35 and np.abs(history.flap_rate_rad_s).max() < 5.0


def test_simulate_cli_with_the_shipped_controller(capsys):
    """`wing-sim simulate --controller`: the shipped file in the loop, JSON with the flap peaks; bad use refused."""
    import json

    from wing_sim.cli.main import main

    controller = str(Path(__file__).resolve().parent.parent / "config" / "controllers" / "flutter_lqg_36.npz")
    assert main(["simulate", "--speed", "36", "--duration", "0.5", "--controller", controller, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["valid"] and 0 < out["peak_flap_rad"][0] < 0.35 and out["ticks_at_deflection_limit"] == 0
    assert out["rms_root_bending_moment_nm"] > 0
    assert main(["simulate", "--controller", controller, "--flap", "0.1"]) == 2
    assert "--controller" in capsys.readouterr().err
