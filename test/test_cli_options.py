"""Bad values of wing-sim's options are refused before any computing, in one line naming the option
as the user wrote it; a flap command past its limit is warned about (issue 17)."""
import pytest

from wing_sim.cli.main import main


@pytest.mark.parametrize("argv, message", [
    (["flutter", "--damping", "2"], "--damping: a modal damping ratio in [0, 1), got 2.0"),
    (["modes", "--damping", "-0.5"], "--damping: a modal damping ratio in [0, 1), got -0.5"),
    (["flutter", "--tol", "-1"], "--tol: must be a positive speed tolerance in m/s, got -1.0"),
    (["flutter", "--modes", "50", "50"], "--modes: 1..30 bending and 1..30 torsion modes, got 50 50"),
    (["sweep", "--jobs", "0"], "--jobs: at least 1 worker process, got 0"),
    (["sweep", "--kick", "-1"], "--kick: a tip-velocity magnitude >= 0 m/s"),
    (["simulate", "--kick", "-1"], "--kick: a tip-velocity magnitude >= 0 m/s"),
    (["simulate", "--sample-dt", "0.0015"], "--sample-dt: must be a multiple of --dt (0.001 s), got 0.0015"),
    (["simulate", "--speed", "0:10,1:-5"], "--speed: airspeeds must be non-negative"),
    (["simulate", "--output", "/nonexistent/run.csv"], "--output: folder '/nonexistent' does not exist"),
    (["simulate", "--plot", "/nonexistent/tip.png"], "--plot: folder '/nonexistent' does not exist"),
    (["flutter", "--plot", "/nonexistent/vg.png"], "--plot: folder '/nonexistent' does not exist"),
    (["flutter", "--wing", "no_such_wing"], "--wing: no preset named 'no_such_wing'"),
    (["flutter", "--aero", "peters2d", "--states", "0"], "--states: expected an integer"),
])
def test_a_bad_option_is_one_line_naming_it(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err


def test_a_saturated_flap_command_is_warned_about(capsys):
    assert main(["simulate", "--modes", "1", "1", "--duration", "0.05", "--flap", "5", "--json"]) == 0
    err = capsys.readouterr().err
    assert "--flap 5 exceeds flap 1's limit_rad +-0.35 rad (hale); the actuator saturates it" in err


def test_version_and_help_name_every_command(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.startswith("wing-sim 0.")
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "recover" in out and "--version" in out
    with pytest.raises(SystemExit):
        main(["flutter", "--help"])
    assert "unsteady aerodynamics: wagner" in capsys.readouterr().out


def test_the_bifurcation_plot_keeps_invalid_runs_apart_and_decayed_runs_have_no_frequency(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from wing_sim.cli.sweep import _frequency, _no_frequency_when_decayed, plot_sweep

    ok = {"valid": True, "rms_tip_twist_deg": 5.0, "rms_tip_deflection_m": 0.04, "peaks_tip_twist_deg": [7.0],
          "decayed": False, "lco": True, "frequency_hz": 3.5}
    runs = [{**ok, "speed_mps": 31.0, "decayed": True, "lco": False, "frequency_hz": 0.06, "rms_tip_twist_deg": 0.0},
            {**ok, "speed_mps": 35.0},
            {**ok, "speed_mps": 42.0, "valid": False, "reason": "tip twist 31.5 deg beyond ... at t = 3 s",
             "peaks_tip_twist_deg": [18.0, 8.0]}]
    _no_frequency_when_decayed(runs)
    assert [_frequency(r) for r in runs] == ["-", "3.5000", "3.5000"]
    plot_sweep(runs, str(tmp_path / "b.png"), "t")
    assert (tmp_path / "b.png").stat().st_size > 10_000


@pytest.mark.parametrize("speed", [35.0, lambda t: 30.0 + t])
def test_progress_reports_do_not_change_the_run(speed):
    """simulate(on_progress=...) splits the compiled stretches at about 1 s of simulated time: the
    history is the same to the last bit, and the reports climb to the end."""
    import numpy as np

    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.dynamics.runs import simulate
    from wing_sim.wing import load_wing

    model = build_model(load_wing("hale"), 2, 2)
    plain = simulate(model, 4.0, speed)
    seen = []
    reported = simulate(model, 4.0, speed, on_progress=seen.append)
    assert np.array_equal(plain.eta, reported.eta) and np.array_equal(plain.time_s, reported.time_s)
    assert seen == sorted(seen) and seen[0] == 0.0 and 2.9 <= seen[-1] < 4.0 and len(seen) >= 4
