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
