"""`wing-sim simulate --gust/--turbulence` and `wing-sim gust`: JSON against the library, errors."""
import json
import math

import numpy as np
import pytest

from wing_sim.analysis.gust_response import frequency_response, psd_rms
from wing_sim.cli.main import main
from wing_sim.disturbances.discrete import OneMinusCosineGust
from wing_sim.disturbances.turbulence import TurbulenceSpec
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.dynamics.runs import simulate
from wing_sim.wing import load_wing


def run_json(capsys, *argv):
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_simulate_gust_json_has_the_peaks_of_the_library_run(capsys, tmp_path):
    out = run_json(capsys, "simulate", "--speed", "25", "--modes", "3", "3", "--duration", "6", "--kick", "0",
                   "--gust", "1cos:amplitude=1,gradient=10,start=2", "--json", "--output", str(tmp_path / "g.csv"))
    model = build_model(load_wing("hale"), 3, 3, nonlinear_stiffness=True, nonlinear_inertia=True)
    h = simulate(model, 6.0, 25.0, kick_tip_velocity_mps=0.0, gusts=(OneMinusCosineGust(1.0, 10.0, 2.0),))
    for name in ("tip_deflection_m", "tip_twist_rad", "root_bending_moment_nm"):
        y = getattr(h, name)
        assert out["peaks"][name]["max"] == pytest.approx(y.max(), rel=1e-12)
        assert out["peaks"][name]["t_max_s"] == pytest.approx(h.time_s[np.argmax(y)])
        assert out["peaks"][name]["min"] == pytest.approx(y.min(), rel=1e-12, abs=1e-15)
    assert out["peaks"]["tip_deflection_m"]["t_max_s"] > 2.0 and out["rms"]["root_bending_moment_nm"] > 0
    assert out["gusts"] == [{"amplitude_mps": 1.0, "gradient_m": 10.0, "start_s": 2.0}]
    data = np.genfromtxt(tmp_path / "g.csv", delimiter=",", names=True)
    assert data["gust_velocity_mps"].max() == pytest.approx(1.0, abs=1e-9)
    assert np.allclose(data["root_bending_moment_nm"], h.root_bending_moment_nm)


def test_bag_analyze_reports_the_gust_response_of_a_simulate_bag_run(capsys, tmp_path):
    """`bag analyze --json` on a bag written by `simulate --bag` with a 1-cos gust and turbulence: its
    gust_response peaks and RMS of tip deflection, twist, root bending moment (from ~/root_loads) and
    w_g (from ~/applied_inputs) are those of the offline run of the same case over the same ticks; `bag rrd`
    puts that w_g on the rerun series."""
    case = ["simulate", "--speed", "25", "--modes", "3", "3", "--duration", "3", "--kick", "0",
            "--gust", "1cos:amplitude=1,gradient=10,start=0.5", "--turbulence", "dryden:sigma=0.2,length=533.4,seed=5"]
    assert main(case + ["--bag", str(tmp_path / "bag")]) == 0
    capsys.readouterr()
    got = run_json(capsys, "bag", "analyze", str(tmp_path / "bag"), "--json")["gust_response"]
    model = build_model(load_wing("hale"), 3, 3, nonlinear_stiffness=True, nonlinear_inertia=True)
    h = simulate(model, 3.0, 25.0, kick_tip_velocity_mps=0.0, gusts=(OneMinusCosineGust(1.0, 10.0, 0.5),),
                 turbulence=TurbulenceSpec("dryden", 0.2, 533.4, 5), sample_dt_s=0.001)
    series = {"tip_deflection_m": h.tip_deflection_m, "tip_twist_rad": h.tip_twist_rad,
              "root_bending_moment_nm": h.root_bending_moment_nm, "gust_velocity_mps": h.gust_mps}
    for name, y in series.items():
        y, t = y[1:], h.time_s[1:]          # the bag holds the ticks after t = 0
        peaks = got["peaks"][name]
        assert peaks["max"] == pytest.approx(y.max(), rel=1e-9) and peaks["t_max_s"] == pytest.approx(t[np.argmax(y)])
        assert peaks["min"] == pytest.approx(y.min(), rel=1e-9) and peaks["t_min_s"] == pytest.approx(t[np.argmin(y)])
        assert got["rms"][name] == pytest.approx(math.sqrt(np.mean(y**2)), rel=1e-9)
    # `bag rrd`: the recorded w_g on the rerun series, read back with rerun's reader
    from test_rerun_stream import _scalars

    from wing_sim.viz.paths import GUST_VELOCITY
    assert main(["bag", "rrd", str(tmp_path / "bag"), "-o", str(tmp_path / "bag.rrd")]) == 0
    t, w = _scalars(tmp_path / "bag.rrd", GUST_VELOCITY)
    assert np.abs(t - h.time_s[1:]).max() < 2e-9, np.abs(t - h.time_s[1:]).max()   # ns stamps
    assert np.allclose(w[:, 0], h.gust_mps[1:], rtol=0, atol=1e-12)
    assert got["peaks"]["gust_velocity_mps"]["max"] > 0.5 and got["peaks"]["tip_deflection_m"]["max"] > 0.1


def test_simulate_turbulence_seed_gives_the_same_run(capsys):
    args = ("simulate", "--speed", "25", "--modes", "2", "2", "--duration", "3", "--kick", "0",
            "--turbulence", "dryden:sigma=1,length=533.4,seed=7", "--json")
    a, b = run_json(capsys, *args), run_json(capsys, *args)
    assert a["peaks"] == b["peaks"] and a["turbulence"]["seed"] == 7
    c = run_json(capsys, *args[:-2], "von_karman:sigma=1,length=533.4,seed=8", "--json")
    assert c["peaks"] != a["peaks"]


def test_gust_command_frequency_response_and_psd_rms(capsys, tmp_path):
    out = run_json(capsys, "gust", "--modes", "3", "3", "--speed", "25", "--omegas", "0,0.5,1,5",
                   "--turbulence", "dryden:sigma=2,length=300", "--json", "--plot", str(tmp_path / "g.png"))
    model = build_model(load_wing("hale"), 3, 3)
    G = frequency_response(model, 25.0, [0.0, 0.5, 1.0, 5.0])
    rows = out["frequency_response"]
    assert [r["omega_rad_s"] for r in rows] == [0.0, 0.5, 1.0, 5.0]
    for row, g in zip(rows, G):
        assert row["tip_deflection_m"]["magnitude"] == pytest.approx(abs(g[0]), rel=1e-10)
        assert row["root_bending_moment_nm"]["phase_deg"] == pytest.approx(math.degrees(np.angle(g[2])), abs=1e-8)
    ls = model.linear_system(25.0)  # static response: -C A^-1 B_w
    static = -ls.C @ np.linalg.solve(ls.A, ls.B[:, -1])
    assert rows[0]["tip_deflection_m"]["magnitude"] == pytest.approx(abs(static[0]), rel=1e-10)
    expected = psd_rms(model, 25.0, TurbulenceSpec("dryden", 2.0, 300.0)).rms
    assert out["rms"] == pytest.approx(expected, rel=1e-12)
    assert out["rms_lyapunov"]["tip_deflection_m"] == pytest.approx(expected["tip_deflection_m"], rel=1e-5)
    assert (tmp_path / "g.png").stat().st_size > 10_000


@pytest.mark.parametrize("argv, message", [
    (("simulate", "--gust", "1cos:amp=1"), "--gust: unknown key 'amp'"),
    (("simulate", "--turbulence", "dryden:sigma=x"), "--turbulence: sigma must be a number"),
    (("simulate", "--gust", "1cos:amplitude=1", "--integrator", "reference"), "--gust / --turbulence: need"),
    (("gust", "--omegas", "1,x"), "--omegas: expected comma-separated"),
    (("gust", "--speed", "40", "--modes", "2", "2"), "--speed: the linear wing is unstable at 40"),
])
def test_gust_options_are_refused_in_one_line(capsys, argv, message):
    assert main(list(argv)) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
