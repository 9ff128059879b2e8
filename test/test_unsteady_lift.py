"""Prescribed harmonic motion of a cantilever wing (seed §3.6): 2D strip vs Peters-He 3D, and `wing-sim lift`."""
import json

import numpy as np
import pytest

from wing_sim.aero.lifting_line import rectangular_wing
from wing_sim.analysis.unsteady_lift import MOTIONS, unsteady_lift
from wing_sim.cli.main import main

# Theodorsen's C(k) = F + iG at k = 0.5, tabulated (NACA Report 496; Bisplinghoff, Ashley & Halfman Table 5-1)
F_05, G_05 = 0.5979, -0.1507


def test_two_d_strip_is_theodorsen_for_pitch_and_heave():
    k, a, h = 0.5, -0.5, 0.7
    r = unsteady_lift(32.0, k, "pitch+heave", pitch_axis_a=a, heave_amplitude=h)
    theta = 0.5 * (3.0 * r.x - r.x**3)
    heave = h * (15.0 * r.x**2 - 5.0 * r.x**4 + r.x**6) / 11.0
    c = F_05 + 1j * G_05
    w = theta * (1.0 + 1j * k * (0.5 - a)) - 1j * k * heave
    expected = np.pi * (k * k * heave + 1j * k * theta + a * k * k * theta) + 2.0 * np.pi * c * w
    np.testing.assert_allclose(r.lift_2d, expected, rtol=3e-4, atol=1e-4)
    np.testing.assert_allclose(r.inflow_2d, (1.0 - c) * w, rtol=5e-4, atol=1e-4)


@pytest.mark.parametrize("aspect_ratio", [6.0, 32.0])
def test_zero_frequency_lift_matches_lifting_line(aspect_ratio):
    r = unsteady_lift(aspect_ratio, 0.0, "pitch")
    ll = rectangular_wing(aspect_ratio, lambda eta: np.abs(eta), terms=120)
    assert abs(r.lift_coefficient_3d.real / ll.lift_coefficient - 1.0) < 0.03
    assert r.lift_coefficient_2d.real == pytest.approx(np.pi)  # 2 pi * mean of theta = x
    for motion in MOTIONS:
        steady = unsteady_lift(aspect_ratio, 0.0, motion)
        assert np.all(np.abs(steady.lift_3d.imag) < 1e-12)


def test_three_d_effects_fade_with_aspect_ratio_in_steady_pitch():
    """Seed Figs 4, 5, 7: AR 32 follows strip theory inboard, AR 6 does not (steady limit, theta = x)."""
    diffs = [unsteady_lift(ar, 0.0, "pitch").relative_difference(0.8) for ar in (6.0, 10.0, 15.0, 20.0, 32.0)]
    assert all(d1 > d2 for d1, d2 in zip(diffs, diffs[1:]))
    assert diffs[0] > 0.3 and diffs[-1] < 0.1
    r32 = unsteady_lift(32.0, 0.0, "pitch")
    tip = np.argmin(np.abs(r32.x - 0.95))
    assert abs(r32.lift_3d[tip] / r32.lift_2d[tip] - 1.0) > 0.3  # the tip still loses lift


def test_seed_harmonics_do_not_resolve_k_AR_16():
    """At k = 0.5 on AR 32 the states see omega L / U = 16; M = 8 is far from the converged inflow."""
    lift = {M: unsteady_lift(32.0, 0.5, "pitch", harmonics=M, radial=M + 1, stations=64).lift_3d for M in (8, 48, 64)}
    scale = np.max(np.abs(lift[64]))
    assert np.max(np.abs(lift[48] - lift[64])) / scale < 0.05
    assert np.max(np.abs(lift[8] - lift[64])) / scale > 0.3


def test_bad_input_names_the_parameter():
    for kwargs, name in ((dict(aspect_ratio=0.5, reduced_frequency=0.1), "aspect_ratio"),
                         (dict(aspect_ratio=6.0, reduced_frequency=-1.0), "reduced_frequency"),
                         (dict(aspect_ratio=6.0, reduced_frequency=0.1, motion="plunge"), "motion"),
                         (dict(aspect_ratio=6.0, reduced_frequency=0.1, pitch_axis_a=3.0), "pitch_axis_a"),
                         (dict(aspect_ratio=6.0, reduced_frequency=0.1, stations=2), "stations")):
        with pytest.raises(ValueError, match=name):
            unsteady_lift(**kwargs)


def test_cli_lift_json_and_plot(capsys, tmp_path):
    plot = tmp_path / "lift.png"
    assert main(["lift", "--ar", "6", "--k", "0.5", "--motion", "pitch", "--stations", "32", "--json",
                 "--plot", str(plot)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["aspect_ratio"] == 6.0 and out["reduced_frequency"] == 0.5 and out["motion"] == "pitch"
    assert out["aero_states"] == 25 and out["disk_frequency"] == pytest.approx(3.0)
    assert len(out["x"]) == 32 and len(out["lift_3d"]["imag"]) == 32
    direct = unsteady_lift(6.0, 0.5, "pitch", stations=32)
    assert out["lift_coefficient_3d"] == pytest.approx([direct.lift_coefficient_3d.real, direct.lift_coefficient_3d.imag])
    assert plot.stat().st_size > 10_000


def test_cli_lift_refuses_bad_values(capsys):
    assert main(["lift", "--ar", "0.5"]) == 2
    assert "aspect_ratio" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["lift", "--motion", "plunge"])
