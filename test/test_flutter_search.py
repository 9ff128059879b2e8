"""The automatic flutter/divergence search: it extends past 100 m/s until both are found, up to
Mach 0.6, and says what it searched (issue 17)."""
import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from wing_sim.analysis.flutter import SEARCH_LIMIT_MPS, flutter_analysis
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.wing import load_wing


def test_typical_section_divergence_beyond_100_mps_is_found_and_matches_the_static_formula():
    sec = load_wing("typical_section")
    result = flutter_analysis(build_model(sec), track=False)
    # quasi-steady divergence of a section: K_theta = 2 pi rho U^2 b^2 (1/2 + a); no plunge involved
    exact = math.sqrt(sec.pitch_stiffness_n_rad / (2 * math.pi * sec.air_density_kg_m3 * sec.semi_chord_m**2
                                                   * (0.5 + sec.elastic_axis_a)))
    assert exact == pytest.approx(135.18, abs=0.01)
    assert result.divergence_speed_mps == pytest.approx(exact, rel=1e-5)
    assert result.flutter_speed_mps == pytest.approx(95.765, abs=0.01)
    assert result.adaptive and result.searched_mps == (1.0, 150.0)


def test_a_stiffer_wing_flutters_above_100_mps_at_sqrt_of_the_stiffness_ratio():
    # EI and GJ x 12 with the same mass: every speed of the linear problem scales with sqrt(12)
    hale = load_wing("hale")
    stiff = replace(hale, gj_n_m2=12 * hale.gj_n_m2, ei_flap_n_m2=12 * hale.ei_flap_n_m2)
    base = flutter_analysis(build_model(hale, 3, 3), track=False, tol_mps=1e-7)
    result = flutter_analysis(build_model(stiff, 3, 3), track=False, tol_mps=1e-7)
    assert result.flutter_speed_mps > 100.0
    assert result.flutter_speed_mps == pytest.approx(math.sqrt(12) * base.flutter_speed_mps, rel=1e-6)
    assert result.divergence_speed_mps == pytest.approx(math.sqrt(12) * base.divergence_speed_mps, rel=1e-6)


def test_the_search_stops_at_mach_0_6_and_a_callers_grid_is_kept():
    hale = load_wing("hale")
    soft = replace(hale, gj_n_m2=100 * hale.gj_n_m2, ei_flap_n_m2=100 * hale.ei_flap_n_m2)  # flutter ~327 m/s
    seen = []
    result = flutter_analysis(build_model(soft, 1, 1), track=False, on_speed=seen.append)
    assert result.flutter_speed_mps is None and result.divergence_speed_mps is None
    assert result.searched_mps == (1.0, math.floor(SEARCH_LIMIT_MPS)) and len(seen) == math.floor(SEARCH_LIMIT_MPS)
    given = flutter_analysis(build_model(hale, 1, 1), np.arange(1.0, 30.5, 1.0), track=False)
    assert given.flutter_speed_mps is None and given.searched_mps == (1.0, 30.0) and not given.adaptive


def test_a_non_positive_tolerance_is_refused():
    with pytest.raises(ValueError, match="tol_mps"):
        flutter_analysis(build_model(load_wing("hale"), 1, 1), tol_mps=-1.0)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "wing_sim.cli.main", *args], capture_output=True, text=True, timeout=120)


def test_the_cli_names_the_searched_range_and_refuses_bad_options_before_computing(tmp_path):
    out = _cli("flutter", "--wing", "hale", "--modes", "2", "2", "--speeds", "1:30:1")
    assert out.returncode == 0
    assert "flutter speed      none in 1-30 m/s (the --speeds grid)" in out.stdout
    data = json.loads(_cli("flutter", "--wing", "typical_section", "--json").stdout)
    assert data["divergence_speed_mps"] == pytest.approx(135.18, abs=0.01) and data["searched_mps"] == [1.0, 150.0]
    for argv, message in ((("--tol", "-1"), "--tol: must be a positive"),
                          (("--plot", str(tmp_path / "missing" / "vg.png")), "--plot: folder")):
        bad = _cli("flutter", *argv)
        assert bad.returncode == 2 and message in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
