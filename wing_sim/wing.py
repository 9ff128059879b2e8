"""Wing and typical-section descriptions: YAML in, validated plain data out (SI units).

A wing file describes a uniform cantilever wing (README, "Offline analyses"; config/wings/); a file with
`kind: typical_section` describes a 2-DOF section per unit span (seed Table 2). Loading refuses
a missing, unknown, non-numeric, non-positive or unit-inconsistent value with a `WingFileError`
whose message names the key.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml

__all__ = ["Flap", "Wing", "TypicalSection", "WingFileError", "load_wing", "wing_from_dict", "preset_path", "PRESETS_DIR"]

def _presets_dir() -> Path:
    """config/wings of the source tree, or share/wing_sim/config/wings of an installed package."""
    import sys

    candidates = [Path(__file__).resolve().parent.parent / "config" / "wings",
                  Path(sys.prefix) / "share" / "wing_sim" / "config" / "wings"]
    return next((c for c in candidates if c.is_dir()), candidates[0])


PRESETS_DIR = _presets_dir()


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
_META_KEYS = {"name", "kind", "flaps", "description", "spring_reading", "source"}
_UNIT_SUFFIXES = ("_m", "_kg_m", "_kg_m3", "_n_m2", "_n_rad", "_rad", "_rad_s", "_deg", "_ft", "_in",
                  "_lb", "_lb_ft", "_slug", "_kg", "_mm", "_cm", "_km", "_deg_s", "_hz")


def _stem(key: str) -> str:
    for suffix in sorted(_UNIT_SUFFIXES, key=len, reverse=True):
        if key.endswith(suffix):
            return key[: -len(suffix)]
    return key


def _check_value(where: str, key: str, value, check: str) -> float:
    if isinstance(value, str):  # YAML 1.1 reads 2.0e4 (no exponent sign) as a string
        try:
            value = float(value)
        except ValueError:
            raise WingFileError(f"{where}{key}: expected a number, got {value!r}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise WingFileError(f"{where}{key}: expected a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise WingFileError(f"{where}{key}: must be finite, got {value!r}")
    if check == "pos" and v <= 0:
        raise WingFileError(f"{where}{key}: must be positive, got {value!r}")
    if check == "nonneg" and v < 0:
        raise WingFileError(f"{where}{key}: must be non-negative, got {value!r}")
    if check == "a" and not -1.0 < v < 1.0:
        raise WingFileError(f"{where}{key}: a chordwise position in semichords from mid-chord, "
                            f"must lie in (-1, 1), got {value!r}")
    if check == "ratio" and not 0.0 <= v < 1.0:
        raise WingFileError(f"{where}{key}: a damping ratio, must lie in [0, 1), got {value!r}")
    return v


def _read_keys(where: str, data: dict, schema: dict, extra: set[str]) -> dict:
    for key in data:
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
        flaps.append(Flap(**values))
    return tuple(flaps)


def wing_from_dict(data: dict, name: str = "wing") -> Wing | TypicalSection:
    """Validate a parsed wing description and return a `Wing` or `TypicalSection`."""
    if not isinstance(data, dict):
        raise WingFileError("wing file: expected a mapping of keys to values")
    kind = data.get("kind", "wing")
    label = str(data.get("name", name))
    if kind == "typical_section":
        values = _read_keys("", data, _SECTION_KEYS, _META_KEYS)
        flaps = _read_flaps(data.get("flaps"), _SECTION_FLAP_KEYS, None)
        return TypicalSection(name=label, flaps=flaps, spring_reading=str(data.get("spring_reading", "")), **values)
    if kind != "wing":
        raise WingFileError(f"kind: unknown kind {kind!r} (known: wing, typical_section)")
    values = _read_keys("", data, _WING_KEYS, _META_KEYS - {"spring_reading"})
    flaps = _read_flaps(data.get("flaps"), _FLAP_KEYS, values["semi_span_m"])
    return Wing(name=label, flaps=flaps, **values)


def preset_path(name: str) -> Path:
    """Path of a preset wing file shipped with the package (e.g. 'hale', 'typical_section')."""
    return PRESETS_DIR / f"{name}.yaml"


def load_wing(spec: str | os.PathLike) -> Wing | TypicalSection:
    """Load a wing from a preset name or a YAML path; raises WingFileError naming the bad key."""
    path = Path(spec)
    if not path.suffix and not path.exists():
        path = preset_path(str(spec))
        if not path.exists():
            known = ", ".join(sorted(p.stem for p in PRESETS_DIR.glob("*.yaml")))
            raise WingFileError(f"wing: no preset named {spec!r} (presets: {known})")
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise WingFileError(f"wing: cannot read {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise WingFileError(f"wing: {path} is not valid YAML: {exc}") from None
    return wing_from_dict(data, name=path.stem)
