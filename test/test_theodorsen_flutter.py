"""Exact Theodorsen C(k) flutter (wing_sim.analysis.theodorsen_flutter): literature, cross-method, Wagner.

What validates the solver (none of these expected values comes from the code under test):
- published typical-section flutter points (Perry, NASA/TP-2015-218765; Kaiser & Quero 2022) and an
  exact continuous (no modal truncation) Goland-wing solution computed by another code;
- closed-form divergence speeds;
- three solution methods that share only the load operator (p-k, V-g, determinant) agree;
- with Jones' C(k) the neutral point equals the lead's Wagner state-space eigenvalue flutter speed
  (independent time-domain code).
The recorded values of docs/typical_section.md (every Table 2 reading, hale P = Q = 1..5) are pinned
last; they are what the state-space models are held to.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wing_sim.analysis.flutter import flutter_analysis
from wing_sim.analysis.theodorsen_flutter import (
    divergence_speed,
    flutter_determinant,
    flutter_matrix,
    flutter_pk,
    flutter_speed,
    flutter_vg,
    jones_wagner_c,
    strip_aero,
    theodorsen_c,
)
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.structure.galerkin import build_structure
from wing_sim.wing import PRESETS_DIR, TypicalSection, Wing, load_wing

READINGS = ("imperial", "kgf", "mixed_kh_kgf", "mixed_kh_lbf", "si_literal")


def reading(label: str) -> TypicalSection:
    return load_wing("typical_section" if label == "imperial" else f"typical_section_{label}")


def nondimensional_section(mu, a, x_alpha, r2_ea, omega_h, omega_theta, b=1.0, rho=1.0) -> TypicalSection:
    """Section from the classical parameters (mass ratio, r_alpha^2 about the EA, frequencies rad/s)."""
    m = mu * np.pi * rho * b * b
    i_ea = r2_ea * m * b * b
    return TypicalSection("case", b, m, i_ea - m * (x_alpha * b) ** 2, m * omega_h**2, i_ea * omega_theta**2,
                          rho, a, x_alpha)


# ------------------------------------------------------------------------------- literature
def test_perry_nasa_standard_case():
    """Perry, NASA/TP-2015-218765, App. C, Table C1 (as tabulated in flavioluiz/ContourRoots,
    examples/models/aeroelastic_section.m): mu = 10, a = -0.4, x_alpha = 0.2, r^2 = 0.25,
    omega_h = 50, omega_alpha = 100 rad/s, b = 1 ft: U_F = 173.26 ft/s, k_F = 0.4355."""
    sec = nondimensional_section(10.0, -0.4, 0.2, 0.25, 50.0, 100.0)
    f = flutter_speed(build_structure(sec), 1.0, (5.0, 300.0), 60)
    assert abs(f.speed_mps - 173.26) <= 0.005
    assert abs(f.reduced_frequency - 0.4355) <= 0.00005
    # ContourRoots' own exact solution (contour integration, Hankel form): 173.262350488, 75.4620174044 rad/s
    assert f.speed_mps == pytest.approx(173.262350488, rel=1e-9)
    assert f.frequency_rad_s == pytest.approx(75.4620174044, rel=1e-9)
    # and its Jones-approximation error, -0.234 %
    fj = flutter_speed(build_structure(sec), 1.0, (5.0, 300.0), 60, ck=jones_wagner_c)
    assert 100 * (fj.speed_mps / f.speed_mps - 1) == pytest.approx(-0.234, abs=0.0005)


def test_kaiser_quero_section():
    """Kaiser & Quero, Aerospace 9 (2022), Table 1: flutter at 212.2 m/s (SI data, b = 1 m)."""
    m, s, i_ea = 292.4823, 73.1206, 113.482
    x = s / m
    sec = TypicalSection("kq", 1.0, m, i_ea - m * x * x, 9.1396e5, 4.1965e5, 1.225, -0.15, x)
    f = flutter_speed(build_structure(sec), 1.225, (5.0, 300.0), 60)
    assert abs(f.speed_mps - 212.2) <= 0.05
    assert f.speed_mps == pytest.approx(212.172922162, rel=1e-9)  # ContourRoots' exact value
    assert f.frequency_rad_s == pytest.approx(58.4376826161, rel=1e-9)
    fj = flutter_speed(build_structure(sec), 1.225, (5.0, 300.0), 60, ck=jones_wagner_c)
    assert 100 * (fj.speed_mps / f.speed_mps - 1) == pytest.approx(-0.560, abs=0.0005)


GOLAND = Wing(name="goland", semi_span_m=6.096, semi_chord_m=0.9144, mass_per_length_kg_m=35.717,
              torsional_inertia_kg_m=8.642, ei_flap_n_m2=9.773e6, ei_chord_n_m2=1e9, gj_n_m2=9.876e5,
              air_density_kg_m3=1.225, elastic_axis_a=-0.34, cg_aft_of_ea_semichords=0.183 / 0.9144)


def test_goland_wing_strip_theory_converges_to_the_exact_continuous_solution():
    """Goland wing (data of flavioluiz/ContourRoots examples/models/wing_model.m, after Goland 1945):
    exact transfer-matrix solution with Theodorsen strips, no modal truncation (its VALIDATION.md):
    U_F = 136.983977449 m/s, omega_F = 70.033012953 rad/s. Literature quotes 137.2 m/s, 70.7 rad/s."""
    errors = []
    for n in (1, 2, 4, 6):
        f = flutter_speed(build_structure(GOLAND, n, n), 1.225, (100.0, 170.0), 8)
        errors.append(abs(f.speed_mps / 136.983977449 - 1))
    assert errors[-1] < 1e-7
    assert f.frequency_rad_s == pytest.approx(70.033012953, rel=1e-6)
    assert errors == sorted(errors, reverse=True)  # modal convergence
    assert errors[0] > 1e-4  # one mode each is visibly not converged (0.1 %)


def test_divergence_matches_closed_form():
    """Section: U_D^2 = K_theta / (2 pi rho b^2 (1/2 + a)). Uniform wing: the first torsion mode is
    exact, U_D = (pi / 2L) sqrt(GJ / (2 pi rho b^2 (1/2 + a)))."""
    sec = reading("imperial")
    want = np.sqrt(sec.pitch_stiffness_n_rad / (2 * np.pi * sec.air_density_kg_m3 * sec.semi_chord_m**2
                                                * (0.5 + sec.elastic_axis_a)))
    assert divergence_speed(build_structure(sec), sec.air_density_kg_m3) == pytest.approx(want, rel=1e-12)
    hale = load_wing("hale")
    want = np.pi / (2 * hale.semi_span_m) * np.sqrt(
        hale.gj_n_m2 / (2 * np.pi * hale.air_density_kg_m3 * hale.semi_chord_m**2 * (0.5 + hale.elastic_axis_a)))
    for n in (1, 3):
        assert divergence_speed(build_structure(hale, n, n), hale.air_density_kg_m3) == pytest.approx(want, rel=1e-9)
    assert want == pytest.approx(37.1539, abs=1e-4)


# ------------------------------------------------------------------------- cross-method checks
@pytest.mark.parametrize("label", READINGS)
@pytest.mark.parametrize("ck", [theodorsen_c, jones_wagner_c], ids=["theodorsen", "jones"])
def test_pk_vg_and_determinant_agree_for_every_reading(label, ck):
    sec = reading(label)
    st, rho = build_structure(sec), sec.air_density_kg_m3
    pk = flutter_speed(st, rho, (0.5, 200.0), 80, ck=ck, method="pk")
    vg = flutter_speed(st, rho, (0.5, 200.0), 80, ck=ck, method="vg")
    det = flutter_determinant(st, rho, 1.02 * pk.speed_mps, 0.97 * pk.frequency_rad_s, ck=ck)
    for other in (vg, det):
        assert other.speed_mps == pytest.approx(pk.speed_mps, rel=1e-9)
        assert other.frequency_rad_s == pytest.approx(pk.frequency_rad_s, rel=1e-9)
    # the flutter eigenvector exists: D(i omega, U) is singular there
    d = flutter_matrix(st, strip_aero(st, rho), pk.frequency_rad_s, pk.speed_mps, ck)
    sv = np.linalg.svd(d, compute_uv=False)
    assert sv[-1] / sv[0] < 1e-10


def test_wing_methods_agree_and_results_do_not_depend_on_the_grid():
    hale = load_wing("hale")
    st, rho = build_structure(hale, 3, 3), hale.air_density_kg_m3
    coarse = flutter_speed(st, rho, (20.0, 45.0), 6)
    fine = flutter_speed(st, rho, (20.0, 45.0), 101)
    wide = flutter_speed(st, rho, (1.0, 60.0), 60)
    vg_coarse = flutter_speed(st, rho, (1.0, 60.0), 60, method="vg")
    vg_fine = flutter_speed(st, rho, (1.0, 60.0), 600, method="vg")
    for other in (fine, wide, vg_coarse, vg_fine):
        assert other.speed_mps == pytest.approx(coarse.speed_mps, rel=1e-10)
        assert other.frequency_rad_s == pytest.approx(coarse.frequency_rad_s, rel=1e-10)


def test_section_grid_independence_pk_and_k_method():
    sec = reading("imperial")
    st, rho = build_structure(sec), sec.air_density_kg_m3
    ref = flutter_speed(st, rho, (1.0, 150.0), 12)
    for f in (flutter_speed(st, rho, (1.0, 150.0), 300), flutter_speed(st, rho, (50.0, 120.0), 3),
              flutter_speed(st, rho, (1.0, 150.0), 30, method="vg"),
              flutter_speed(st, rho, (1.0, 150.0), 900, method="vg")):
        assert f.speed_mps == pytest.approx(ref.speed_mps, rel=1e-10)


def test_pk_sweep_is_neutral_at_the_flutter_point_and_damped_below():
    sec = reading("imperial")
    st, rho = build_structure(sec), sec.air_density_kg_m3
    f = flutter_speed(st, rho, (1.0, 150.0), 40)
    sweep = flutter_pk(st, rho, [0.5 * f.speed_mps, 0.9 * f.speed_mps, f.speed_mps, 1.05 * f.speed_mps])
    assert np.all(sweep.damping_ratio[:2] > 0)
    assert abs(sweep.roots[2, f.mode].real) < 1e-8 * abs(sweep.roots[2, f.mode])
    assert sweep.damping_ratio[3, f.mode] < 0
    assert sweep.frequency_rad_s[2, f.mode] == pytest.approx(f.frequency_rad_s, rel=1e-8)
    assert sweep.reduced_frequency[2, f.mode] == pytest.approx(f.reduced_frequency, rel=1e-8)
    # V-g branch through the same point: g changes sign there
    vg = flutter_vg(st, rho, [1.01 * f.reduced_frequency, 0.99 * f.reduced_frequency])
    assert vg.g[0, f.mode] < 0 < vg.g[1, f.mode]


def test_viscous_structural_damping_raises_the_flutter_speed_and_methods_still_agree():
    sec = reading("imperial")
    rho = sec.air_density_kg_m3
    bare = flutter_speed(build_structure(sec), rho, (1.0, 150.0), 40)
    damped_structure = build_structure(sec, damping_ratio=0.02)
    damped = flutter_speed(damped_structure, rho, (1.0, 150.0), 40)
    assert damped.speed_mps > 1.01 * bare.speed_mps
    det = flutter_determinant(damped_structure, rho, damped.speed_mps * 1.01, damped.frequency_rad_s * 1.01)
    assert det.speed_mps == pytest.approx(damped.speed_mps, rel=1e-9)
    with pytest.raises(ValueError, match="structure"):
        flutter_speed(damped_structure, rho, method="vg")


# ------------------------------------------------------------------- Jones = Wagner state space
@pytest.mark.parametrize("label", READINGS)
def test_jones_ck_equals_the_wagner_state_space_flutter_of_every_reading(label):
    sec = reading(label)
    mine = flutter_speed(build_structure(sec), sec.air_density_kg_m3, (0.5, 200.0), 80, ck=jones_wagner_c)
    lead = flutter_analysis(build_model(sec), np.arange(1.0, 200.5, 2.0), tol_mps=1e-10, track=False)
    assert lead.flutter_speed_mps == pytest.approx(mine.speed_mps, rel=1e-7)
    assert lead.flutter_frequency_rad_s == pytest.approx(mine.frequency_rad_s, rel=1e-7)


def test_jones_ck_equals_the_wagner_state_space_flutter_of_hale():
    hale = load_wing("hale")
    for n in (1, 2, 3):
        mine = flutter_speed(build_structure(hale, n, n), hale.air_density_kg_m3, (20.0, 45.0), 26, ck=jones_wagner_c)
        lead = flutter_analysis(build_model(hale, n, n), np.arange(20.0, 45.5, 1.0), tol_mps=1e-10, track=False)
        assert lead.flutter_speed_mps == pytest.approx(mine.speed_mps, rel=1e-7)
        assert lead.flutter_frequency_rad_s == pytest.approx(mine.frequency_rad_s, rel=1e-7)


def test_section_flap_does_not_change_flutter():
    sec = reading("imperial")
    assert [f.hinge_semichords for f in sec.flaps] == [0.6]
    speeds = np.arange(60.0, 120.5, 2.0)
    with_flap = flutter_analysis(build_model(sec), speeds, tol_mps=1e-10, track=False)
    without = flutter_analysis(build_model(dataclasses.replace(sec, flaps=())), speeds, tol_mps=1e-10, track=False)
    assert with_flap.flutter_speed_mps == pytest.approx(without.flutter_speed_mps, rel=1e-12)


# ---------------------------------------------------------------------------- recorded values
# docs/typical_section.md: (U_f exact m/s, w_f exact rad/s, U_f Jones, w_f Jones, U_divergence m/s)
RECORDED = {
    "imperial": (96.1990, 14.7502, 95.7650, 14.9533, 135.184),
    "kgf": (44.8529, 9.3176, 44.7051, 9.3127, 42.738),
    "mixed_kh_kgf": (96.2075, 14.7485, 95.7736, 14.9516, 135.184),
    "mixed_kh_lbf": (44.9230, 9.3192, 44.7707, 9.3144, 42.738),
    "si_literal": (14.3229, 2.9754, 14.2757, 2.9738, 13.647),
}
SEED_FLUTTER_MPS = 50.07


@pytest.mark.parametrize("label", READINGS)
def test_recorded_section_flutter_of_every_reading(label):
    sec = reading(label)
    assert sec.spring_reading == label
    st, rho = build_structure(sec), sec.air_density_kg_m3
    u, w, uj, wj, ud = RECORDED[label]
    exact = flutter_speed(st, rho, (0.5, 200.0), 80)
    jones = flutter_speed(st, rho, (0.5, 200.0), 80, ck=jones_wagner_c)
    assert exact.speed_mps == pytest.approx(u, abs=6e-5) and exact.frequency_rad_s == pytest.approx(w, abs=6e-5)
    assert jones.speed_mps == pytest.approx(uj, abs=6e-5) and jones.frequency_rad_s == pytest.approx(wj, abs=6e-5)
    assert divergence_speed(st, rho) == pytest.approx(ud, abs=6e-4)
    # the state-space (Jones) model is within the 1 % / 2 % of the exact solution
    assert abs(uj / u - 1) < 0.01 and abs(wj / w - 1) < 0.02
    # no reading reproduces the seed's 50.07 m/s (docs/typical_section.md)
    assert abs(u / SEED_FLUTTER_MPS - 1) > 0.10


def test_every_section_file_is_a_tested_reading():
    files = {p.stem for p in PRESETS_DIR.glob("typical_section*.yaml")}
    assert files == {"typical_section"} | {f"typical_section_{r}" for r in READINGS if r != "imperial"}


# hale, exact Theodorsen strip theory: the lead's Wagner results must match these within 1 %
HALE_EXACT = {1: (33.5446, 21.4564), 2: (32.4902, 22.3852), 3: (32.5105, 22.3741), 4: (32.5125, 22.3729),
              5: (32.5126, 22.3728)}


def test_recorded_hale_strip_theory_flutter_for_p_q_1_to_5():
    hale = load_wing("hale")
    got = {}
    for n, (u, w) in HALE_EXACT.items():
        f = flutter_speed(build_structure(hale, n, n), hale.air_density_kg_m3, (20.0, 45.0), 11)
        got[n] = f.speed_mps
        assert f.speed_mps == pytest.approx(u, abs=6e-5)
        assert f.frequency_rad_s == pytest.approx(w, abs=6e-5)
    assert abs(got[5] / got[4] - 1) < 1e-5  # converged in the number of modes
    # next to the literature: Patil et al. 2001 32.21 m/s (22.6 rad/s), Tang & Dowell 32.5 m/s
    assert abs(got[5] / 32.21 - 1) < 0.01 and abs(got[5] / 32.5 - 1) < 0.001


# ------------------------------------------------------------------------------------ errors
def test_bad_input_is_refused_with_the_parameter_named():
    st = build_structure(reading("imperial"))
    with pytest.raises(ValueError, match="density_kg_m3"):
        strip_aero(st, 0.0)
    with pytest.raises(ValueError, match="speeds_mps"):
        flutter_pk(st, 0.0889, [10.0, 5.0])
    with pytest.raises(ValueError, match="speeds_mps"):
        flutter_pk(st, 0.0889, [0.0, 5.0])
    with pytest.raises(ValueError, match="speed_range_mps"):
        flutter_speed(st, 0.0889, (50.0, 10.0))
    with pytest.raises(ValueError, match="method"):
        flutter_speed(st, 0.0889, method="k")
    with pytest.raises(ValueError, match="reduced_frequencies"):
        flutter_vg(st, 0.0889, [0.1, -0.2])
    with pytest.raises(ValueError, match="n_points"):
        flutter_speed(st, 0.0889, n_points=1)


def test_no_flutter_in_range_returns_none():
    sec = reading("imperial")
    assert flutter_speed(build_structure(sec), sec.air_density_kg_m3, (1.0, 80.0), 20) is None
