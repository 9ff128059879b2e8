"""Wing and typical-section descriptions: YAML in, validated plain data out (SI units).

A wing file describes a uniform cantilever wing (docs/wing_files.md; presets in config/wings/); a file with
`kind: typical_section` describes a 2-DOF section per unit span (seed Table 2). Loading refuses
a missing, unknown, non-numeric, non-positive or unit-inconsistent value, a value outside the
physical range the model is meant for (`PHYSICAL_RANGES`, cross-checks in `_check_wing_physics`),
and a file beyond the reader's limits (size, aliases, nesting: `wing_sim.bounded_yaml`) with a
one-line `WingFileError` whose message names the key (docs/wing_files.md).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from wing_sim.bounded_yaml import YamlLimitError, load_bounded
from wing_sim.presets import wings_dir

__all__ = ["Flap", "Wing", "TypicalSection", "WingFileError", "load_wing", "read_wing_data", "wing_keys", "wing_from_dict",
           "preset_path", "PRESETS_DIR", "PHYSICAL_RANGES", "MAX_FLAPS", "MAX_FIRST_BENDING_RAD_S",
           "MAX_FIRST_TORSION_RAD_S", "MIN_SPAN_PER_CHORD"]

PRESETS_DIR = wings_dir()   # config/wings of a checkout or the installed package data (wing_sim.config)


class WingFileError(ValueError):
    """A wing description is invalid; the message names the offending key."""


@dataclass(frozen=True)
class Flap:
    """Trailing-edge flap over [span_start_m, span_end_m], hinge at hinge_semichords aft of mid-chord.

    limit_rad: deflection saturation; rate_limit_rad_s: actuator slew limit;
    bandwidth_rad_s: natural frequency of the 2nd-order actuator (damping ratio 0.7).
    """

    span_start_m: float
    span_end_m: float
    hinge_semichords: float
    limit_rad: float = 0.35
    rate_limit_rad_s: float = 5.0
    bandwidth_rad_s: float = 60.0


@dataclass(frozen=True)
class Wing:
    """Uniform high-aspect-ratio cantilever wing (seed Table 3), SI units."""

    name: str
    semi_span_m: float
    semi_chord_m: float
    mass_per_length_kg_m: float
    torsional_inertia_kg_m: float
    ei_flap_n_m2: float
    ei_chord_n_m2: float
    gj_n_m2: float
    air_density_kg_m3: float
    flap_rotary_inertia_kg_m: float = 0.0
    elastic_axis_a: float = 0.0
    cg_aft_of_ea_semichords: float = 0.0
    structural_damping_ratio: float = 0.0
    flaps: tuple[Flap, ...] = field(default_factory=tuple)

    kind = "wing"


@dataclass(frozen=True)
class TypicalSection:
    """2-DOF (plunge, pitch) typical section per unit span (seed Table 2), SI units.

    plunge_stiffness_n_m2: spring per unit span (N/m per m); pitch_stiffness_n_rad: N m/rad per m.
    inertia_cg_kg_m: pitch inertia about the CG per unit span (kg m^2 per m).
    """

    name: str
    semi_chord_m: float
    mass_kg_m: float
    inertia_cg_kg_m: float
    plunge_stiffness_n_m2: float
    pitch_stiffness_n_rad: float
    air_density_kg_m3: float
    elastic_axis_a: float = 0.0
    cg_aft_of_ea_semichords: float = 0.0
    structural_damping_ratio: float = 0.0
    flaps: tuple[Flap, ...] = field(default_factory=tuple)
    spring_reading: str = ""

    kind = "typical_section"

    @property
    def inertia_ea_kg_m(self) -> float:
        """Pitch inertia about the elastic axis per unit span, kg m^2 per m."""
        return self.inertia_cg_kg_m + self.mass_kg_m * (self.cg_aft_of_ea_semichords * self.semi_chord_m) ** 2


# key -> (required, check) ; checks: "pos" > 0, "nonneg" >= 0, "any" finite, "a" in (-1, 1), "ratio" in [0, 1)
_WING_KEYS = {
    "semi_span_m": (True, "pos"),
    "semi_chord_m": (True, "pos"),
    "mass_per_length_kg_m": (True, "pos"),
    "torsional_inertia_kg_m": (True, "pos"),
    "flap_rotary_inertia_kg_m": (False, "nonneg"),
    "elastic_axis_a": (False, "a"),
    "cg_aft_of_ea_semichords": (False, "any"),
    "ei_flap_n_m2": (True, "pos"),
    "ei_chord_n_m2": (True, "pos"),
    "gj_n_m2": (True, "pos"),
    "air_density_kg_m3": (True, "pos"),
    "structural_damping_ratio": (False, "ratio"),
}
_SECTION_KEYS = {
    "semi_chord_m": (True, "pos"),
    "mass_kg_m": (True, "pos"),
    "inertia_cg_kg_m": (True, "pos"),
    "plunge_stiffness_n_m2": (True, "pos"),
    "pitch_stiffness_n_rad": (True, "pos"),
    "air_density_kg_m3": (True, "pos"),
    "elastic_axis_a": (False, "a"),
    "cg_aft_of_ea_semichords": (False, "any"),
    "structural_damping_ratio": (False, "ratio"),
}
_FLAP_KEYS = {
    "span_start_m": (True, "nonneg"),
    "span_end_m": (True, "pos"),
    "hinge_semichords": (True, "a"),
    "limit_rad": (False, "pos"),
    "rate_limit_rad_s": (False, "pos"),
    "bandwidth_rad_s": (False, "pos"),
}
_SECTION_FLAP_KEYS = {k: v for k, v in _FLAP_KEYS.items() if not k.startswith("span_")}

# Physical ranges, inclusive, SI (docs/wing_files.md gives the reason for each): wide enough for any
# aircraft wing or wind-tunnel model, narrow enough that products of them stay far from overflow and
# the model stays inside its assumptions.
PHYSICAL_RANGES = {
    "semi_span_m": (0.1, 200.0),             # the largest wings flown are ~60 m per side
    "semi_chord_m": (0.01, 20.0),
    "mass_per_length_kg_m": (1e-3, 1e4),
    "torsional_inertia_kg_m": (1e-6, 1e4),
    "flap_rotary_inertia_kg_m": (0.0, 1e4),
    "ei_flap_n_m2": (1e-3, 1e10),
    "ei_chord_n_m2": (1e-3, 1e11),
    "gj_n_m2": (1e-3, 1e10),
    "air_density_kg_m3": (1e-5, 5.0),         # gases: 0.0889 at 20 km, 1.225 at sea level, R-134a ~4.2
    "mass_kg_m": (1e-3, 1e5),
    "inertia_cg_kg_m": (1e-6, 1e5),
    "plunge_stiffness_n_m2": (1e-3, 1e10),
    "pitch_stiffness_n_rad": (1e-3, 1e10),
    "rate_limit_rad_s": (1e-3, 100.0),
    "bandwidth_rad_s": (1e-2, 1000.0),        # the actuator's poles enter the RK4 sub-step count
}
MAX_FLAPS = 8                         # each flap adds an actuator and a command entry
MIN_SPAN_PER_CHORD = 2.0              # slender beam + strip theory: semi-span >= 2 chords
MAX_FIRST_BENDING_RAD_S = 200.0       # mode 8 is 158x mode 1: keeps RK4 sub-steps per 1 ms tick ~ 25
MAX_FIRST_TORSION_RAD_S = 1000.0      # mode 8 is 15x mode 1 (also: typical-section plunge and pitch)
_META_KEYS = {"name", "kind", "flaps", "description", "spring_reading", "source"}
_UNIT_SUFFIXES = ("_m", "_kg_m", "_kg_m3", "_n_m2", "_n_rad", "_rad", "_rad_s", "_deg", "_ft", "_in",
                  "_lb", "_lb_ft", "_slug", "_kg", "_mm", "_cm", "_km", "_deg_s", "_hz")


def _stem(key: str) -> str:
    for suffix in sorted(_UNIT_SUFFIXES, key=len, reverse=True):
        if key.endswith(suffix):
            return key[: -len(suffix)]
    return key


def _show(value) -> str:
    """repr of a value from a file, cut to 60 characters (messages stay one readable line)."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _check_value(where: str, key: str, value, check: str) -> float:
    if isinstance(value, str):  # YAML 1.1 reads 2.0e4 (no exponent sign) as a string
        try:
            value = float(value)
        except ValueError:
            raise WingFileError(f"{where}{key}: expected a number, got {_show(value)}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise WingFileError(f"{where}{key}: expected a number, got {_show(value)}")
    try:
        v = float(value)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        raise WingFileError(f"{where}{key}: must be finite, got {_show(value)}")
    if check == "pos" and v <= 0:
        raise WingFileError(f"{where}{key}: must be positive, got {_show(value)}")
    if check == "nonneg" and v < 0:
        raise WingFileError(f"{where}{key}: must be non-negative, got {_show(value)}")
    if check == "a" and not -1.0 < v < 1.0:
        raise WingFileError(f"{where}{key}: a chordwise position in semichords from mid-chord, "
                            f"must lie in (-1, 1), got {_show(value)}")
    if check == "ratio" and not 0.0 <= v < 1.0:
        raise WingFileError(f"{where}{key}: a damping ratio, must lie in [0, 1), got {_show(value)}")
    lo, hi = PHYSICAL_RANGES.get(key, (-math.inf, math.inf))
    if not lo <= v <= hi:
        raise WingFileError(f"{where}{key}: {v:g} is outside the accepted range [{lo:g}, {hi:g}] "
                            "(docs/wing_files.md)")
    return v


def _read_keys(where: str, data: dict, schema: dict, extra: set[str]) -> dict:
    for key in data:
        if not isinstance(key, str):
            raise WingFileError(f"{where}{key!r}: keys must be names such as {next(iter(schema))}")
        if key in schema or key in extra:
            continue
        twin = [k for k in schema if _stem(k) == _stem(key)]
        if twin:
            raise WingFileError(f"{where}{key}: unit not accepted, give it in SI as '{twin[0]}'")
        raise WingFileError(f"{where}{key}: unknown key (known: {', '.join(sorted(schema))})")
    out = {}
    for key, (required, check) in schema.items():
        if key not in data or data[key] is None:
            if required:
                raise WingFileError(f"{where}{key}: missing required key")
            continue
        out[key] = _check_value(where, key, data[key], check)
    return out


def _read_flaps(data, schema: dict, span_m: float | None) -> tuple[Flap, ...]:
    if data is None:
        return ()
    if not isinstance(data, list):
        raise WingFileError("flaps: expected a list of flap mappings")
    if len(data) > MAX_FLAPS:
        raise WingFileError(f"flaps: {len(data)} flaps, at most {MAX_FLAPS} are accepted")
    flaps = []
    for i, item in enumerate(data):
        where = f"flaps[{i}]."
        if not isinstance(item, dict):
            raise WingFileError(f"flaps[{i}]: expected a mapping")
        values = _read_keys(where, item, schema, set())
        if span_m is None:
            values.update(span_start_m=0.0, span_end_m=1.0)
        else:
            if values["span_end_m"] <= values["span_start_m"]:
                raise WingFileError(f"{where}span_end_m: must exceed span_start_m ({values['span_start_m']} m)")
            if values["span_end_m"] > span_m * (1 + 1e-12):
                raise WingFileError(f"{where}span_end_m: {values['span_end_m']} m lies beyond semi_span_m ({span_m} m)")
        if values.get("limit_rad", 0.0) > math.pi / 2:
            raise WingFileError(f"{where}limit_rad: {values['limit_rad']} exceeds pi/2; is it in degrees?")
        if span_m is not None and flaps and values["span_start_m"] < flaps[-1].span_end_m:
            raise WingFileError(f"{where}span_start_m: {values['span_start_m']} m overlaps flaps[{i - 1}] "
                                f"(ends at {flaps[-1].span_end_m} m); list flaps root to tip without overlap")
        flaps.append(Flap(**values))
    return tuple(flaps)


def _check_cg_in_chord(values: dict) -> None:
    """The centre of gravity lies within the chord: |a + x_cg| < 1 semichord from mid-chord."""
    a, x_cg = values.get("elastic_axis_a", 0.0), values.get("cg_aft_of_ea_semichords", 0.0)
    if not -1.0 < a + x_cg < 1.0:
        raise WingFileError(f"cg_aft_of_ea_semichords: {x_cg:g} puts the centre of gravity at {a + x_cg:g} "
                            "semichords from mid-chord, outside the chord (-1, 1)")


def _check_wing_physics(v: dict) -> None:
    """Cross-checks of a cantilever wing (docs/wing_files.md): CG within the chord, the inertia about
    the elastic axis at least that of the mass at the CG (parallel axes: else the mass matrix is not
    positive definite), a slender wing, and first natural frequencies that keep RK4 sub-steps sane."""
    _check_cg_in_chord(v)
    L, b, m = v["semi_span_m"], v["semi_chord_m"], v["mass_per_length_kg_m"]
    offset_inertia = m * (v.get("cg_aft_of_ea_semichords", 0.0) * b) ** 2
    if v["torsional_inertia_kg_m"] <= offset_inertia:
        raise WingFileError(f"torsional_inertia_kg_m: {v['torsional_inertia_kg_m']:g} must exceed "
                            f"mass_per_length_kg_m x (cg offset)^2 = {offset_inertia:g} kg m (parallel axes)")
    if L < MIN_SPAN_PER_CHORD * 2.0 * b:
        raise WingFileError(f"semi_span_m: {L:g} m is less than {MIN_SPAN_PER_CHORD:g} chords "
                            f"({2.0 * b:g} m each); the beam and strip models need a slender wing")
    bending = 1.8751040687 ** 2 * math.sqrt(v["ei_flap_n_m2"] / m) / L ** 2
    torsion = math.pi / (2.0 * L) * math.sqrt(v["gj_n_m2"] / v["torsional_inertia_kg_m"])
    if bending > MAX_FIRST_BENDING_RAD_S:
        raise WingFileError(f"ei_flap_n_m2: first bending frequency {bending:.4g} rad/s exceeds "
                            f"{MAX_FIRST_BENDING_RAD_S:g} rad/s (too stiff for the time step)")
    if torsion > MAX_FIRST_TORSION_RAD_S:
        raise WingFileError(f"gj_n_m2: first torsion frequency {torsion:.4g} rad/s exceeds "
                            f"{MAX_FIRST_TORSION_RAD_S:g} rad/s (too stiff for the time step)")


def _check_section_physics(v: dict) -> None:
    """Cross-checks of a typical section: CG within the chord, plunge and pitch frequencies bounded."""
    _check_cg_in_chord(v)
    inertia_ea = v["inertia_cg_kg_m"] + v["mass_kg_m"] * (v.get("cg_aft_of_ea_semichords", 0.0) * v["semi_chord_m"]) ** 2
    for key, omega in (("plunge_stiffness_n_m2", math.sqrt(v["plunge_stiffness_n_m2"] / v["mass_kg_m"])),
                       ("pitch_stiffness_n_rad", math.sqrt(v["pitch_stiffness_n_rad"] / inertia_ea))):
        if omega > MAX_FIRST_TORSION_RAD_S:
            raise WingFileError(f"{key}: natural frequency {omega:.4g} rad/s exceeds {MAX_FIRST_TORSION_RAD_S:g} "
                                "rad/s (too stiff for the time step)")


def wing_from_dict(data: dict, name: str = "wing") -> Wing | TypicalSection:
    """Validate a parsed wing description and return a `Wing` or `TypicalSection`."""
    if not isinstance(data, dict):
        raise WingFileError("wing file: expected a mapping of keys to values")
    kind = data.get("kind", "wing")
    label = str(data.get("name", name))
    if kind == "typical_section":
        values = _read_keys("", data, _SECTION_KEYS, _META_KEYS)
        _check_section_physics(values)
        flaps = _read_flaps(data.get("flaps"), _SECTION_FLAP_KEYS, None)
        return TypicalSection(name=label, flaps=flaps, spring_reading=str(data.get("spring_reading", "")), **values)
    if kind != "wing":
        raise WingFileError(f"kind: unknown kind {kind!r} (known: wing, typical_section)")
    values = _read_keys("", data, _WING_KEYS, _META_KEYS - {"spring_reading"})
    _check_wing_physics(values)
    flaps = _read_flaps(data.get("flaps"), _FLAP_KEYS, values["semi_span_m"])
    return Wing(name=label, flaps=flaps, **values)


def preset_path(name: str) -> Path:
    """Path of a preset wing file shipped with the package (e.g. 'hale', 'typical_section')."""
    return PRESETS_DIR / f"{name}.yaml"


def read_wing_data(spec: str | os.PathLike) -> dict:
    """The mapping of a wing file (preset name or YAML path), unvalidated, with its `name` filled in.

    Plain data a study can ship to remote workers and edit key by key before `wing_from_dict`
    validates it. Raises WingFileError for a missing preset, an unreadable file or bad YAML.
    """
    path = Path(spec)
    if not path.suffix and not path.exists():
        path = preset_path(str(spec))
        if not path.exists():
            known = ", ".join(sorted(p.stem for p in PRESETS_DIR.glob("*.yaml")))
            raise WingFileError(f"wing: no preset named {spec!r} (presets: {known})")
    try:
        data = load_bounded(path)
    except OSError as exc:
        raise WingFileError(f"wing: cannot read {path}: {exc.strerror}") from None
    except YamlLimitError as exc:
        raise WingFileError(f"wing: {exc}") from None
    if not isinstance(data, dict):
        raise WingFileError(f"wing: {path}: expected a mapping of keys to values, got {type(data).__name__}")
    return {**data, "name": str(data.get("name", path.stem))}


def wing_keys(kind: str = "wing") -> tuple[str, ...]:
    """The numeric keys a wing file of this kind ('wing' or 'typical_section') accepts."""
    return tuple(_SECTION_KEYS if kind == "typical_section" else _WING_KEYS)


def load_wing(spec: str | os.PathLike) -> Wing | TypicalSection:
    """Load a wing from a preset name or a YAML path; raises WingFileError naming the bad key."""
    return wing_from_dict(read_wing_data(spec))
