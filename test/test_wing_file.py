"""Wing files: every kind of fault is refused with a message naming the key."""
import pytest
import yaml

from wing_sim.wing import Wing, WingFileError, load_wing, preset_path, wing_from_dict


def hale_dict():
    return yaml.safe_load(preset_path("hale").read_text())


def test_presets_load():
    hale = load_wing("hale")
    assert isinstance(hale, Wing) and hale.semi_span_m == 16.0 and hale.ei_flap_n_m2 == 2e4
    assert hale.ei_chord_n_m2 == 4e6 and len(hale.flaps) == 1


@pytest.mark.parametrize("mutate, key", [
    (lambda d: d.pop("gj_n_m2"), "gj_n_m2: missing"),
    (lambda d: d.update(gj_nm2=1e4), "gj_nm2: unknown key"),
    (lambda d: d.update(semi_span_m="sixteen"), "semi_span_m: expected a number"),
    (lambda d: d.update(semi_span_m=True), "semi_span_m: expected a number"),
    (lambda d: d.update(mass_per_length_kg_m=0.0), "mass_per_length_kg_m: must be positive"),
    (lambda d: d.update(ei_flap_n_m2=-2e4), "ei_flap_n_m2: must be positive"),
    (lambda d: d.update(air_density_kg_m3=float("nan")), "air_density_kg_m3: must be finite"),
    (lambda d: d.update(semi_span_ft=52.5), "semi_span_ft: unit not accepted, give it in SI as 'semi_span_m'"),
    (lambda d: d.update(elastic_axis_a=1.5), "elastic_axis_a: a chordwise position"),
    (lambda d: d.update(structural_damping_ratio=1.2), "structural_damping_ratio: a damping ratio"),
    (lambda d: d["flaps"][0].update(span_end_m=20.0), "flaps[0].span_end_m: 20.0 m lies beyond semi_span_m"),
    (lambda d: d["flaps"][0].update(span_end_m=10.0), "flaps[0].span_end_m: must exceed span_start_m"),
    (lambda d: d["flaps"][0].update(limit_rad=20.0), "flaps[0].limit_rad: 20.0 exceeds pi/2; is it in degrees?"),
    (lambda d: d["flaps"][0].pop("hinge_semichords"), "flaps[0].hinge_semichords: missing"),
    (lambda d: d["flaps"][0].update(hinge_in=3.0), "flaps[0].hinge_in: unknown key"),
    (lambda d: d.update(kind="rotor"), "kind: unknown kind"),
])
def test_bad_wing_is_refused_naming_the_key(mutate, key):
    data = hale_dict()
    mutate(data)
    with pytest.raises(WingFileError) as err:
        wing_from_dict(data)
    assert str(err.value).startswith(key)


def test_bad_files(tmp_path):
    with pytest.raises(WingFileError, match="no preset named 'nope'"):
        load_wing("nope")
    bad = tmp_path / "bad.yaml"
    bad.write_text("semi_span_m: [1, 2\n")
    with pytest.raises(WingFileError, match="not valid YAML"):
        load_wing(bad)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(WingFileError, match="expected a mapping"):
        load_wing(bad)
    with pytest.raises(WingFileError, match="cannot read"):
        load_wing(tmp_path / "missing.yaml")


def test_numeric_string_without_exponent_sign_is_a_number():
    data = hale_dict()
    data["gj_n_m2"] = "1.0e4"  # what YAML 1.1 makes of 1.0e4
    assert wing_from_dict(data).gj_n_m2 == 1e4


# issue 12: hostile and absurd wing files, each refused in one line naming the key
@pytest.mark.parametrize("mutate, start", [
    (lambda d: d.update(cg_aft_of_ea_semichords=1e6), "cg_aft_of_ea_semichords: 1e+06 puts the centre of gravity"),
    (lambda d: d.update(semi_span_m=1e300), "semi_span_m: 1e+300 is outside the accepted range [0.1, 200]"),
    (lambda d: d.update(semi_span_m=1e6), "semi_span_m: 1e+06 is outside the accepted range"),
    (lambda d: d.update(semi_span_m=1.5), "semi_span_m: 1.5 m is less than 2 chords"),
    (lambda d: d.update(gj_n_m2=1e12), "gj_n_m2: 1e+12 is outside the accepted range"),
    (lambda d: d.update(gj_n_m2=1e9), "gj_n_m2: first torsion frequency"),
    (lambda d: d.update(ei_flap_n_m2=1e9), "ei_flap_n_m2: first bending frequency"),
    (lambda d: d.update(semi_span_m=10 ** 400), "semi_span_m: must be finite"),
    (lambda d: d.update(air_density_kg_m3=1000.0), "air_density_kg_m3: 1000 is outside the accepted range [1e-05, 5]"),
    (lambda d: d.update(cg_aft_of_ea_semichords=0.9, torsional_inertia_kg_m=0.1),
     "torsional_inertia_kg_m: 0.1 must exceed mass_per_length_kg_m x (cg offset)^2"),
    (lambda d: d.update(flaps=[dict(d["flaps"][0]) for _ in range(500)]), "flaps: 500 flaps, at most 8"),
    (lambda d: d.update(flaps=[dict(d["flaps"][0]), dict(d["flaps"][0])]), "flaps[1].span_start_m: 12.0 m overlaps flaps[0]"),
    (lambda d: d["flaps"][0].update(bandwidth_rad_s=1e6), "flaps[0].bandwidth_rad_s: 1e+06 is outside"),
    (lambda d: d.update({5: 3.0}), "5: keys must be names"),
    (lambda d: d["flaps"][0].update({(1, 2): 3.0}), "flaps[0].(1, 2): keys must be names"),
])
def test_absurd_wing_is_refused_naming_the_key(mutate, start):
    data = hale_dict()
    mutate(data)
    with pytest.raises(WingFileError) as err:
        wing_from_dict(data)
    assert str(err.value).startswith(start) and "\n" not in str(err.value)


def test_hostile_files_are_refused_fast(tmp_path):
    """Alias bomb (9^9 strings), 50 MB list, integer key, 400-digit integer: one line each, at once."""
    import time

    base = preset_path("hale").read_text()
    bomb = "".join(f"l{i}: &l{i} [{','.join([f'*l{i - 1}'] * 9) if i else ','.join(['lol'] * 9)}]\n"
                   for i in range(9))
    cases = {
        "bomb.yaml": (bomb + base.replace("semi_span_m: 16.0", "semi_span_m: *l8"), "l0 (line 1): YAML anchors"),
        "big.yaml": (base + "description: [" + ",".join(["1"] * 25_000_000) + "]\n", "larger than 65536 bytes"),
        "intkey.yaml": (base + "5: 3\n", "5 (line 18): keys must be names"),
        "hugeint.yaml": (base.replace("semi_span_m: 16.0", "semi_span_m: 1" + "0" * 400),
                         "semi_span_m (line 4): integer with more than 30 digits"),
    }
    for name, (text, part) in cases.items():
        path = tmp_path / name
        path.write_text(text)
        t0 = time.perf_counter()
        with pytest.raises(WingFileError) as err:
            load_wing(path)
        assert time.perf_counter() - t0 < 2.0
        assert str(err.value).startswith(f"wing: {path}") and part in str(err.value), str(err.value)


def test_every_preset_is_inside_the_ranges():
    for path in preset_path("hale").parent.glob("*.yaml"):
        load_wing(path)
