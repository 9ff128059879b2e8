"""`wing-sim simulate` and `wing-sim sweep`: JSON keys, files, errors (short runs, small models)."""
import json
import math

import numpy as np
import pytest

from wing_sim.analysis.lco import analyze
from wing_sim.cli.main import main
from wing_sim.cli.simulate import parse_schedule


def run_json(capsys, *argv):
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_simulate_below_flutter_decays(capsys):
    out = run_json(capsys, "simulate", "--speed", "30", "--modes", "3", "3", "--duration", "12", "--json")
    assert out["lco"] is None and out["decayed"] is True
    assert out["final_time_s"] == pytest.approx(12.0, abs=1e-9)
    assert out["window_s"] == pytest.approx([2.0, 12.0], abs=1e-9)  # >= 10 s window
    assert out["valid"] and out["integrator"] == "fixed" and out["substeps"] == 1
    assert out["nonlinear_stiffness"] and out["nonlinear_inertia"]
    assert out["growth_ratio"]["tip_twist"] < 0.9


def test_simulate_lco_json_matches_its_own_time_history(capsys, tmp_path):
    csv_path, png = tmp_path / "run.csv", tmp_path / "run.png"
    out = run_json(capsys, "simulate", "--speed", "35", "--modes", "2", "2", "--duration", "30",
                   "--json", "--output", str(csv_path), "--plot", str(png))
    lco = out["lco"]
    assert lco is not None and set(lco) >= {"tip_deflection_amplitude_m", "tip_twist_amplitude_deg", "frequency_hz",
                                            "periodic"}
    assert out["decayed"] is False and lco["periodic"] is True
    assert 0 < lco["tip_twist_amplitude_deg"] < 8.0  # the seed's bound at 35 m/s (it used 5 modes)
    data = np.genfromtxt(csv_path, delimiter=",", names=True)
    assert set(data.dtype.names) >= {"time_s", "tip_deflection_m", "tip_twist_rad", "bending_1_m", "torsion_2_rad",
                                     "torsion_2_rate_rad_s", "bending_1_rate_mps", "flap_1_rad", "airspeed_mps"}
    again = analyze(data["time_s"], data["tip_twist_rad"])
    assert math.degrees(again.amplitude) == pytest.approx(lco["tip_twist_amplitude_deg"], rel=1e-9)
    assert data["time_s"][1] - data["time_s"][0] == pytest.approx(0.005)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_simulate_linear_run_leaves_the_validity_range_and_npz(capsys, tmp_path):
    path = tmp_path / "run.npz"
    out = run_json(capsys, "simulate", "--speed", "40", "--modes", "2", "2", "--duration", "20",
                   "--no-nonlinear-stiffness", "--no-nonlinear-inertia", "--json", "--output", str(path))
    assert out["valid"] is False and "tip twist" in out["reason"] and out["final_time_s"] < 20.0
    assert out["lco"] is None and not out["nonlinear_stiffness"] and not out["nonlinear_inertia"]
    data = np.load(path)
    assert data["time_s"][-1] == pytest.approx(out["final_time_s"], abs=0.006)
    assert data["x_a"].shape[0] == data["time_s"].size


def test_simulate_reference_integrator_and_schedules(capsys):
    out = run_json(capsys, "simulate", "--speed", "0:20,1:25", "--flap", "0:0,0.5:0.1", "--modes", "1", "1",
                   "--duration", "1", "--integrator", "reference", "--json")
    assert out["integrator"] == "reference" and out["speed_mps"] == pytest.approx(25.0)
    f = parse_schedule("0:30,10:40", "--speed")
    assert f(5.0) == 35.0 and f(20.0) == 40.0 and f(-1.0) == 30.0
    assert parse_schedule("35", "--speed") == 35.0


@pytest.mark.parametrize("argv, message", [
    (["--output", "run.txt"], "--output"),
    (["--speed", "0:30,0:40"], "--speed"),
    (["--duration", "-1"], "--duration"),
    (["--modes", "0", "2"], "--modes"),
    (["--wing", "no_such_wing"], "no_such_wing"),
])
def test_simulate_errors_name_the_option(capsys, argv, message):
    assert main(["simulate", "--duration", "0.1", *argv]) == 2
    assert message in capsys.readouterr().err


def test_sweep_json_and_plot(capsys, tmp_path):
    png = tmp_path / "sweep.png"
    out = run_json(capsys, "sweep", "--speeds", "30,35", "--modes", "2", "2", "--duration", "30",
                   "--jobs", "2", "--json", "--plot", str(png))
    assert out["speeds_mps"] == [30.0, 35.0]
    assert out["decayed"] == [True, False] and out["lco"] == [False, True]
    assert out["rms_tip_twist_deg"][0] < 1e-3 < out["rms_tip_twist_deg"][1]
    assert len(out["peaks_tip_twist_deg"][0]) < len(out["peaks_tip_twist_deg"][1])
    assert max(out["peaks_tip_twist_deg"][1]) == pytest.approx(out["amplitude_tip_twist_deg"][1], rel=0.01)
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert main(["sweep", "--speeds", "40:30:1"]) == 2
    assert "--speeds" in capsys.readouterr().err


def test_simulate_validity_and_substep_options(capsys):
    out = run_json(capsys, "simulate", "--speed", "40", "--modes", "1", "1", "--duration", "3",
                   "--no-nonlinear-stiffness", "--no-nonlinear-inertia", "--max-twist-deg", "10", "--substeps", "2",
                   "--json")
    assert out["substeps"] == 2 and out["valid"] is False and "10.0 deg" in out["reason"]
    assert main(["simulate", "--duration", "0.1", "--max-twist-deg", "0"]) == 2
    assert "--max-twist-deg" in capsys.readouterr().err
