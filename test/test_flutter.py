"""Wagner state-space flutter against the exact Theodorsen solver, and the seed's numbers."""
import numpy as np
import pytest

from wing_sim.analysis.flutter import critical_damping, eigen_sweep, flutter_analysis
from wing_sim.analysis.theodorsen_flutter import flutter_speed as exact_flutter
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.structure.galerkin import build_structure
from wing_sim.wing import load_wing

SEED_HALE_WAGNER_MPS = 32.99  # seed Table 6 (P = Q = 1 per §3.7)
SEED_SECTION_WAGNER_MPS = 50.07  # seed §3.5


@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_hale_wagner_within_one_percent_of_exact_strip_theory(n):
    hale = load_wing("hale")
    wagner = flutter_analysis(build_model(hale, n, n), track=False)
    exact = exact_flutter(build_structure(hale, n, n), hale.air_density_kg_m3, (20.0, 45.0), 50)
    assert abs(wagner.flutter_speed_mps / exact.speed_mps - 1) < 0.01
    assert abs(wagner.flutter_frequency_rad_s / exact.frequency_rad_s - 1) < 0.02
    # and within 3 % of the seed's Wagner value (the difference is in the seed: docs/flutter.md)
    assert abs(wagner.flutter_speed_mps / SEED_HALE_WAGNER_MPS - 1) < 0.03


@pytest.mark.parametrize("reading", ["typical_section", "typical_section_kgf", "typical_section_mixed_kh_lbf"])
def test_section_wagner_within_one_percent_of_exact_theodorsen(reading):
    sec = load_wing(reading)
    wagner = flutter_analysis(build_model(sec), np.arange(1.0, 200.0, 1.0), track=False)
    exact = exact_flutter(build_structure(sec), sec.air_density_kg_m3)
    assert abs(wagner.flutter_speed_mps / exact.speed_mps - 1) < 0.01
    assert abs(wagner.flutter_frequency_rad_s / exact.frequency_rad_s - 1) < 0.02
    # no reading of Table 2 gives the seed's 50.07 m/s: the printed data do not reproduce it
    assert abs(wagner.flutter_speed_mps / SEED_SECTION_WAGNER_MPS - 1) > 0.08


def test_flutter_point_is_neutral_and_the_tracked_branch_crosses_there():
    model = build_model(load_wing("hale"), 3, 3)
    result = flutter_analysis(model, tol_mps=1e-7)
    growth, omega = critical_damping(model, result.flutter_speed_mps)
    assert abs(growth) < 1e-6 and omega == pytest.approx(result.flutter_frequency_rad_s)
    below, _ = critical_damping(model, result.flutter_speed_mps - 0.5)
    above, _ = critical_damping(model, result.flutter_speed_mps + 0.5)
    assert below < 0 < above
    sweep = eigen_sweep(model, [result.flutter_speed_mps - 0.5, result.flutter_speed_mps + 0.5])
    crossing = np.flatnonzero((sweep.damping_ratio[0] > 0) & (sweep.damping_ratio[1] < 0))
    assert len(crossing) == 1 and "torsion_1" in sweep.branch_labels[crossing[0]]


def test_structural_damping_raises_the_flutter_speed():
    hale = load_wing("hale")
    bare = flutter_analysis(build_model(hale, 3, 3), track=False).flutter_speed_mps
    damped = flutter_analysis(build_model(hale, 3, 3, damping_ratio=0.02), track=False).flutter_speed_mps
    assert damped > bare + 0.1


def test_a_static_pair_splitting_unstable_is_not_reported_as_flutter():
    # Peters-He M = 8 on hale: the torsion branch is unstable from 1 m/s and never re-crosses; past
    # divergence (40.2 m/s) two positive real roots merge at 89.8 m/s into a pair at 0.004 rad/s that is
    # born with a positive real part. That jump is neither a zero crossing nor an oscillation.
    model = build_model(load_wing("hale"), 1, 1, aero_model="peters3d")
    result = flutter_analysis(model, track=False)
    assert result.unstable_at_lowest_speed
    assert result.flutter_speed_mps is None and result.flutter_frequency_rad_s is None
    assert result.divergence_speed_mps == pytest.approx(40.22, abs=0.01)
    low = critical_damping(model, 89.0)
    assert np.isfinite(low[0]) and low[1] > 0.01 * 2.2428  # only oscillatory roots count


def test_a_noisy_but_real_crossing_is_kept():
    # Peters 2D with 14 states (cond(A) ~ 1e11): round-off makes the critical damping jitter by
    # ~0.05 1/s around its crossing; it is still an oscillatory mode going unstable, not a jump.
    model = build_model(load_wing("typical_section"), aero_model="peters2d", states=14)
    result = flutter_analysis(model, np.arange(1.0, 131.0, 1.0), track=False)
    U = result.flutter_speed_mps
    assert U is not None and result.flutter_frequency_rad_s > 10.0
    assert critical_damping(model, U - 2.0)[0] < 0.0 < critical_damping(model, U + 2.0)[0]
