"""Fuzz of the wing loader: a seeded corpus of 240 mutated wing files (values pushed to extremes,
keys removed, renamed or made integers, flap lists multiplied, text cut and spliced, alias bombs,
deep nesting, oversized files). Every file is either refused with a one-line WingFileError naming
the key (or, for what is wrong with the file as a whole, the file and line), or loads into a model
whose first ticks stay finite; each within 2 s and with bounded Python memory; no other exception."""
from __future__ import annotations

import math
import random
import time
import tracemalloc

import numpy as np
import pytest
import yaml

from wing_sim.wing import PHYSICAL_RANGES, WingFileError, load_wing, preset_path

SEED = 20261217
N_FILES = 240
EXTREMES = [0, -1, 1e-300, 1e300, 1e6, -1e6, 1e-6, ".nan", ".inf", "-.inf", "1" + "0" * 40, "1" * 5000,
            "abc", "true", "null", "[1, 2]", "{a: 1}", "''", "0x7fffffffffffffffffff", "2e308", "1.0e4"]
BOMB = ('l0: &l0 ["x","x","x","x","x","x","x","x","x","x"]\n'
        + "".join(f"l{i}: &l{i} [{','.join([f'*l{i - 1}'] * 10)}]\n" for i in range(1, 9)))


def _numeric_keys(data: dict) -> list[str]:
    return [k for k, v in data.items() if isinstance(v, (int, float)) and not isinstance(v, bool)]


def _mutate(rng: random.Random, base_text: str) -> str:
    data = yaml.safe_load(base_text)
    op = rng.randrange(12)
    keys = _numeric_keys(data)
    if op == 0:      # a value set to an extreme or a wrong type (written verbatim into the YAML)
        key = rng.choice(keys)
        return yaml.safe_dump({k: v for k, v in data.items() if k != key}) + f"{key}: {rng.choice(EXTREMES)}\n"
    if op in (1, 2):  # values scaled by up to 1e4 either way (many of these still load)
        for key in rng.sample(keys, rng.randint(1, min(3, len(keys)))):
            data[key] = data[key] * 10 ** rng.uniform(-4, 4) if data[key] else rng.uniform(-2, 2)
        return yaml.safe_dump(data)
    if op == 3:      # a key removed, or an unknown / unit-suffixed / integer / float key added
        if rng.random() < 0.4:
            data.pop(rng.choice(list(data)))
            return yaml.safe_dump(data)
        extra = rng.choice(["semi_span_ft: 3", "gj_nm2: 1", "7: 3", "1.5: 2", "null: 1", "[1, 2]: 3", "true: 1"])
        return yaml.safe_dump(data) + extra + "\n"
    if op == 4 and data.get("flaps"):   # flap list multiplied, shifted, emptied
        flap = data["flaps"][0]
        n = rng.choice([0, 2, 3, 9, 50, 500])
        flaps = [dict(flap) for _ in range(n)]
        for f in flaps:
            if "span_start_m" in f and rng.random() < 0.5:
                f["span_start_m"] = rng.uniform(0, 20)
        data["flaps"] = flaps
        return yaml.safe_dump(data)
    if op == 5:      # text: characters deleted, inserted or replaced
        text = list(base_text)
        for _ in range(rng.randint(1, 5)):
            i = rng.randrange(len(text))
            text[i:i + 1] = rng.choice([[], [rng.choice("{}[]:&*!|>-,'\"#\t\n0e.")], [text[i], text[i]]])
        return "".join(text)
    if op == 6:      # text cut short, or lines duplicated
        lines = base_text.splitlines(True)
        if rng.random() < 0.5:
            return base_text[: rng.randrange(len(base_text))]
        i = rng.randrange(len(lines))
        return "".join(lines[:i] + [lines[i]] * rng.randint(2, 5) + lines[i:])
    if op == 7:      # billion laughs under a key the loader reads
        key = rng.choice(keys + ["description"])
        return BOMB + yaml.safe_dump({k: v for k, v in data.items() if k != key}) + f"{key}: *l8\n"
    if op == 8:      # deep nesting under a value
        depth = rng.choice([9, 50, 1000, 20000])
        key = rng.choice(keys + ["flaps", "description"])
        return yaml.safe_dump({k: v for k, v in data.items() if k != key}) + f"{key}: " + "[" * depth + "]" * depth + "\n"
    if op == 9:      # oversized: a long list (just over or far over the size limit)
        n = rng.choice([12_000, 40_000, 2_000_000])
        return yaml.safe_dump(data) + "description: [" + ",".join(["1"] * n) + "]\n"
    if op == 10:     # the other kind's keys, or kind changed
        data["kind"] = rng.choice(["typical_section", "wing", "rotor", 7, None, [1]])
        return yaml.safe_dump(data)
    # op 11: every numeric value at the edge of (or just past) its accepted range
    for key in keys:
        lo, hi = PHYSICAL_RANGES.get(key, (data[key], data[key]))
        data[key] = rng.choice([lo, hi, lo * 0.999, hi * 1.001, data[key]])
    return yaml.safe_dump(data)


def corpus(tmp_path) -> list:
    rng = random.Random(SEED)
    bases = [preset_path("hale").read_text(), preset_path("typical_section").read_text()]
    paths = []
    for i in range(N_FILES):
        text = _mutate(rng, bases[0] if i % 3 else bases[1])
        path = tmp_path / f"mutant_{i:03d}.yaml"
        path.write_text(text)
        paths.append(path)
    return paths


def _steps_finitely(wing) -> bool:
    """Build the node's default model (Wagner, nonlinear, 5 + 5 modes) and run 20 ticks of 1 ms at
    20 m/s after a kick; a typical section (not steppable by the Simulator): its linear Wagner model's
    eigenvalues at 20 m/s are finite."""
    if wing.kind == "typical_section":
        from wing_sim.dynamics.aeroelastic import build_model

        return bool(np.all(np.isfinite(np.linalg.eigvals(build_model(wing).linear_system(20.0).A))))
    from wing_sim.dynamics.simulator import Simulator

    sim = Simulator.from_params(wing=wing, dt_s=1e-3)
    sim.kick(0.1)
    for _ in range(20):
        sim.step(20.0)
    st = sim.state()
    return bool(np.all(np.isfinite(st.eta)) and np.all(np.isfinite(st.eta_d)) and math.isfinite(st.tip_twist_rad))


def _names_a_key(message: str) -> bool:
    from wing_sim import wing as w

    keys = set(w._WING_KEYS) | set(w._SECTION_KEYS) | set(w._FLAP_KEYS) | {"flaps", "kind"}
    head = message.split(":", 1)[0]
    if message.startswith("wing: "):       # the file as a whole: size, syntax, aliases, nesting
        return ".yaml" in message and ("line" in message or "bytes" in message or "expected a mapping" in message)
    return head.split(".")[-1] in keys or head.split("[")[0] in keys or head.endswith(("_ft", "_nm2")) or \
        "unknown key" in message or "keys must be names" in message


def test_mutated_wing_files_load_or_are_refused_in_one_line(tmp_path):
    from wing_sim.dynamics.simulator import Simulator

    Simulator.from_params(wing="hale", dt_s=1e-3).step(20.0)  # compile the kernel outside the timings
    paths = corpus(tmp_path)
    loaded, refused, slow = 0, 0, []
    for path in paths:
        t0 = time.perf_counter()
        try:
            wing = load_wing(path)
        except WingFileError as exc:
            message = str(exc)
            assert "\n" not in message and len(message) < 300, (path.name, message)
            assert _names_a_key(message), (path.name, message)
            refused += 1
        else:
            assert _steps_finitely(wing), path.name
            loaded += 1
        if time.perf_counter() - t0 > 2.0:
            slow.append((path.name, time.perf_counter() - t0))
    assert not slow
    tracemalloc.start()          # memory of the loader alone (tracemalloc slows it: timed above without)
    peaks = []
    for path in paths:
        tracemalloc.reset_peak()
        try:
            load_wing(path)
        except WingFileError:
            pass
        peaks.append(tracemalloc.get_traced_memory()[1])
    tracemalloc.stop()
    assert max(peaks) < 64e6, max(peaks)
    print(f"wing fuzz: {loaded} loaded and stepped, {refused} refused, of {len(paths)}; "
          f"loader peak {max(peaks) / 1e6:.1f} MB")
    assert loaded + refused == N_FILES == len(paths)
    assert loaded >= 20 and refused >= 150      # both outcomes exercised


@pytest.mark.parametrize("text, start", [
    ("{base}\n5: 3\n", "wing: {path}: 5 (line"),
    ("{base}\ndescription: " + "[" * 500 + "]" * 500 + "\n", "wing: {path}: description[0][0]"),
    ("{base}\ndescription: " + "[" * 30000 + "]" * 30000 + "\n", "wing: {path} (line"),
    ("{base}\nflaps: [{{a: {{b: {{c: {{d: {{e: {{f: {{g: 1}}}}}}}}}}}}}}]\n", "wing: {path}: flaps[0].a.b.c.d.e.f (line"),
    ("a: &x [1]\nb: *x\n", "wing: {path}: a (line 1): YAML anchors"),
])
def test_examples_of_file_level_refusals(tmp_path, text, start):
    path = tmp_path / "w.yaml"
    path.write_text(text.format(base=preset_path("hale").read_text()))
    with pytest.raises(WingFileError) as err:
        load_wing(path)
    assert str(err.value).startswith(start.format(path=path))
