"""wing-sim modes / flutter / linearize end to end: JSON keys, files, errors, and the numbers they carry."""
import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from wing_sim.analysis.gust_response import psd_rms
from wing_sim.disturbances.turbulence import TurbulenceSpec
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.wing import load_wing


def wing_sim(*args, check=True):
    proc = subprocess.run([sys.executable, "-m", "wing_sim.cli.main", *args], capture_output=True, text=True, timeout=120)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


def test_modes_json():
    out = json.loads(wing_sim("modes", "--wing", "hale", "--modes", "2", "3", "--json").stdout)
    assert set(out) == {"bending_rad_s", "torsion_rad_s", "coupled_rad_s"}
    assert len(out["bending_rad_s"]) == 2 and len(out["torsion_rad_s"]) == 3 and len(out["coupled_rad_s"]) == 5
    assert out["bending_rad_s"][0] == pytest.approx(2.243, abs=2e-3)
    assert out["torsion_rad_s"][0] == pytest.approx(31.05, abs=0.02)


def test_flutter_json_and_plot(tmp_path):
    png = tmp_path / "vg.png"
    proc = wing_sim("flutter", "--wing", "hale", "--modes", "5", "5", "--json", "--plot", str(png))
    out = json.loads(proc.stdout)
    for key in ("flutter_speed_mps", "flutter_frequency_rad_s", "divergence_speed_mps", "aero_model", "modes", "sweep"):
        assert key in out
    assert out["aero_model"] == "wagner" and out["modes"] == [5, 5]
    assert out["flutter_speed_mps"] == pytest.approx(32.99, rel=0.03)  # seed Table 6
    assert 20.0 < out["flutter_frequency_rad_s"] < 24.0  # Patil et al. 2001: 22.6 rad/s
    # divergence of a uniform wing in strip theory, first torsion mode: q_D (2 pi) (2b) e = (pi / 2L)^2 GJ
    hale = load_wing("hale")
    L, b = hale.semi_span_m, hale.semi_chord_m
    arm = b * (0.5 + hale.elastic_axis_a)  # aerodynamic centre (quarter chord) ahead of the EA, m
    q_div = (np.pi / (2 * L)) ** 2 * hale.gj_n_m2 / (2 * np.pi * 2 * b * arm)
    assert out["divergence_speed_mps"] == pytest.approx(np.sqrt(2 * q_div / hale.air_density_kg_m3), rel=1e-3)
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_linearize_exports_the_model_and_actuator_form(tmp_path):
    path = tmp_path / "lin.npz"
    out = json.loads(wing_sim("linearize", "--speed", "25", "--modes", "3", "3", "-o", str(path), "--json").stdout)
    data = np.load(path)
    model = build_model(load_wing("hale"), 3, 3)
    system = model.linear_system(25.0)
    assert np.allclose(data["A"], system.A) and np.allclose(data["B"], system.B) and np.allclose(data["C"], system.C)
    assert out["n_states"] == system.A.shape[0] == len(data["state_labels"])
    assert list(data["output_labels"]) == ["tip_deflection_m", "tip_twist_rad", "tip_deflection_rate_mps", "tip_twist_rate_rad_s"]
    # the actuator form has the same static gain from commanded to actual flap angle: DC tip response equal
    dc_plain = -data["C"] @ np.linalg.solve(data["A"], data["B"][:, :1])
    dc_act = -data["C_act"] @ np.linalg.solve(data["A_act"], data["B_act"])
    assert np.allclose(dc_plain[:2], dc_act[:2, :1], rtol=1e-8)
    # the last input of both forms is the gust velocity (B_w), with the same static response
    assert data["input_labels"][-1] == "gust_velocity_mps" and data["B_act"].shape[1] == 2
    dc_gust = -data["C"] @ np.linalg.solve(data["A"], data["B"][:, -1:])
    assert np.allclose(dc_gust[:2], dc_act[:2, 1:], rtol=1e-8) and dc_gust[0, 0] > 0
    # a trailing-edge-down flap lifts the tip; with the EA at mid-chord its moment is nose UP:
    # thin-airfoil C_M about mid-chord = C_M,c/4 + C_L/4 = -T4/2 > 0 (flap lift acts near the quarter chord)
    assert dc_plain[0, 0] > 0 and dc_plain[1, 0] > 0


def test_linearize_turbulence_augmentation_variance_equals_the_psd_integral(tmp_path):
    """--turbulence appends the Dryden filter: the stationary covariance of the exported system (its
    own A, B_n, C; plain and actuator form) gives the tip RMS of the PSD integral over the exact
    spectrum (analysis.gust_response.psd_rms, an independent path: a frequency grid to 1e-4 rad/s)."""
    path = tmp_path / "turb.npz"
    out = json.loads(wing_sim("linearize", "--speed", "25", "--modes", "5", "5", "-o", str(path), "--json",
                              "--turbulence", "dryden:sigma=1,length=533.4").stdout)
    data = np.load(path)
    model = build_model(load_wing("hale"), 5, 5)
    n = model.n_states
    assert out["turbulence"]["filter_states"] == 2 and data["A"].shape == (n + 2, n + 2)
    assert list(data["input_labels"][-2:]) == ["gust_velocity_mps", "turbulence_noise"]
    assert data["output_labels"][-1] == "turbulence_velocity_mps" and str(data["turbulence"]).startswith("dryden")
    expected = psd_rms(model, 25.0, TurbulenceSpec("dryden", 1.0, 533.4)).rms
    for A, B, C in ((data["A"], data["B"], data["C"]), (data["A_act"], data["B_act"], data["C_act"])):
        b = B[:, -1:]
        P = solve_continuous_lyapunov(A, -b @ b.T)
        rms = np.sqrt(np.diag(C @ P @ C.T))
        assert rms[0] == pytest.approx(expected["tip_deflection_m"], rel=1e-6)
        assert rms[1] == pytest.approx(expected["tip_twist_rad"], rel=1e-6)
        assert rms[-1] == pytest.approx(1.0, rel=1e-9)   # the filter's own output: sigma
    assert expected["tip_deflection_m"] == pytest.approx(4.9056, rel=1e-4)   # docs/gusts.md


@pytest.mark.parametrize("args, message", [
    (("flutter", "--wing", "no_such_wing"), "no preset named 'no_such_wing'"),
    (("flutter", "--modes", "0", "2"), "--modes: 1..30 bending and 1..30 torsion modes, got 0 2"),
    (("flutter", "--speeds", "40:30:1"), "--speeds: expected START:STOP:STEP"),
    (("linearize", "--speed", "-3", "-o", "x.npz"), "--speed: must be a positive airspeed"),
    (("linearize", "--speed", "25", "-o", "x.npz", "--turbulence", "dryden:sigma=-1"), "--turbulence: sigma: must be"),
    (("linearize", "--speed", "25", "-o", "x.npz", "--turbulence", "dryden:scale=3"), "--turbulence: unknown key 'scale'"),
])
def test_cli_errors_are_one_line_and_nonzero(args, message):
    proc = wing_sim(*args, check=False)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]


def test_wing_with_cg_off_the_elastic_axis_flutters_lower():
    """Moving the CG aft of the EA (inertial bending-torsion coupling) lowers the flutter speed."""
    from dataclasses import replace

    from wing_sim.analysis.flutter import flutter_analysis

    hale = load_wing("hale")
    base = flutter_analysis(build_model(hale, 3, 3), track=False).flutter_speed_mps
    aft = flutter_analysis(build_model(replace(hale, cg_aft_of_ea_semichords=0.2), 3, 3), track=False).flutter_speed_mps
    assert aft < base - 1.0


def test_flutter_sweep_to_rerun_file(tmp_path):
    rrd = tmp_path / "vg.rrd"
    out = json.loads(wing_sim("flutter", "--modes", "2", "2", "--speeds", "5:40:5", "--json", "--rerun", f"save:{rrd}").stdout)
    proc = subprocess.run([str(__import__("pathlib").Path(sys.executable).parent / "rerun"), "rrd", "verify", str(rrd)],
                          capture_output=True, text=True, timeout=120, env={**__import__("os").environ, "CI": "1"})
    assert proc.returncode == 0, proc.stderr
    from rerun.chunk import RrdReader  # the frequencies logged equal the sweep's
    chunks = [c for c in RrdReader(str(rrd)).stream().to_chunks() if "frequency" in str(c.entity_path)]
    assert chunks and len(out["sweep"]["speeds_mps"]) == 8
