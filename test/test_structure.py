"""Beam modes and Galerkin structure against analytic clamped-free frequencies."""
import numpy as np
import pytest

from wing_sim.cli.modes import frequencies
from wing_sim.structure.beam_modes import bending_frequencies_rad_s, bending_roots, torsion_frequencies_rad_s
from wing_sim.structure.galerkin import build_structure, natural_frequencies_rad_s
from wing_sim.wing import load_wing, wing_from_dict

# Roots of cos x cosh x = -1 as tabulated (Blevins, Formulas for Natural Frequency and Mode Shape)
TABULATED_ROOTS = [1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839, 17.27875953, 20.42035225, 23.56194490]


def test_bending_roots_match_tabulated_values():
    assert np.allclose(bending_roots(8), TABULATED_ROOTS, atol=2e-8)


@pytest.mark.parametrize("n", [1, 3, 5, 8])
def test_hale_galerkin_frequencies_match_analytic(n):
    hale = load_wing("hale")
    f = frequencies(build_structure(hale, n, n))
    L, m, j1 = hale.semi_span_m, hale.mass_per_length_kg_m, hale.torsional_inertia_kg_m
    # analytic values written out here, not taken from the module under test
    bend = np.array(TABULATED_ROOTS[:n]) ** 2 * np.sqrt(hale.ei_flap_n_m2 / (m * L**4))
    tors = (2 * np.arange(1, n + 1) - 1) * np.pi / (2 * L) * np.sqrt(hale.gj_n_m2 / j1)
    assert np.max(np.abs(f["bending_rad_s"] / bend - 1)) < 1e-3
    assert np.max(np.abs(f["torsion_rad_s"] / tors - 1)) < 1e-3
    assert np.allclose(np.sort(np.concatenate([bend, tors])), f["coupled_rad_s"], rtol=1e-3)


def test_hale_first_frequencies():
    f = frequencies(build_structure(load_wing("hale"), 1, 1))
    assert f["bending_rad_s"][0] == pytest.approx(2.243, abs=2e-3)
    assert f["torsion_rad_s"][0] == pytest.approx(31.05, abs=0.02)


def test_cg_offset_couples_bending_and_torsion_inertially():
    data = dict(name="offset", semi_span_m=16.0, semi_chord_m=0.5, mass_per_length_kg_m=0.75,
                torsional_inertia_kg_m=0.1, ei_flap_n_m2=2e4, ei_chord_n_m2=4e6, gj_n_m2=1e4,
                air_density_kg_m3=0.0889, cg_aft_of_ea_semichords=0.2)
    s = build_structure(wing_from_dict(data), 3, 3)
    assert np.abs(s.mass[:3, 3:]).max() > 0.1
    # CG aft of EA: a nose-up twist moves mass down, coupling term -m x_a b int Phi Theta
    w = natural_frequencies_rad_s(s)
    uncoupled = np.sort(np.concatenate([bending_frequencies_rad_s(16, 2e4, .75, 3), torsion_frequencies_rad_s(16, 1e4, .1, 3)]))
    assert not np.allclose(w, uncoupled, rtol=1e-3)
    # Rayleigh: inertial coupling with the same stiffness lowers the highest frequency's partner set;
    # the sum of 1/w^2 is the trace of K^-1 M which the coupling leaves unchanged
    assert np.sum(1 / w**2) == pytest.approx(np.sum(1 / uncoupled**2), rel=1e-6)


def test_modal_damping_ratio_applies_to_every_mode():
    s = build_structure(load_wing("hale"), 3, 3, damping_ratio=0.02)
    n = s.n_modes
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(s.mass, s.stiffness), -np.linalg.solve(s.mass, s.damping)]])
    ev = np.linalg.eigvals(A)
    ev = ev[ev.imag > 0]
    assert np.allclose(-ev.real / np.abs(ev), 0.02, atol=1e-9)
