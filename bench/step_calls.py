"""Python work per `Simulator.step`: the profiled calls (Python functions and C functions) and the
bytecode instructions executed per tick.

Counts what sys.setprofile sees in 200 steps (and sys.settrace's opcode events in 20) (servos at rest, no gust unless given) of the models
bench/performance.py times, for the library on the path: this tree, or an earlier commit's (flat
pre-issue-13 layout included) with `PYTHONPATH=TREE`. A deterministic count, not a timing: it shows
where per-tick Python work was added or removed. Prints one line per model and gust input and, with
--write NAME, adds them to bench/results/step_calls.json under NAME.

Run: .venv/bin/python bench/step_calls.py [--write LABEL]
     PYTHONPATH=/tmp/old .venv/bin/python bench/step_calls.py --write 5ed2481
"""
from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import RESULTS, add_labelled_result, machine_info  # noqa: E402
from performance import AERO_OPTIONS, _library  # noqa: E402

MODELS = [(1, False, "wagner"), (5, True, "wagner"), (8, True, "peters2d")]
GUSTS = {"none": 0.0, "held 0.3 m/s": 0.3, "(start, end)": (0.1, 0.2)}


def calls_per_step(config, gust, steps: int = 200) -> dict:
    """Profiled Python and C calls per `Simulator.step` of one model (averaged over `steps` steps)."""
    lib = _library()
    p, nonlinear, aero = config
    model = lib["build_model"](lib["load_wing"]("hale"), p, p, aero_model=aero, nonlinear_stiffness=nonlinear,
                               nonlinear_inertia=nonlinear, **AERO_OPTIONS[aero])
    sim = lib["Simulator"](model, dt_s=1e-3)
    sim.kick(0.5)
    cmd = np.zeros(sim.n_flaps)
    args = (35.0, cmd) if gust is None else (35.0, cmd, gust)
    for _ in range(10):  # loads the compiled code
        sim.step(*args)
    counts = collections.Counter()

    def profile(frame, event, arg):
        if event == "call":
            counts[f"py {frame.f_code.co_name}"] += 1
        elif event == "c_call":
            counts[f"c {getattr(arg, '__qualname__', arg)}"] += 1

    sys.setprofile(profile)
    for _ in range(steps):
        sim.step(*args)
    sys.setprofile(None)
    counts.pop("c setprofile", None)
    python = sum(v for k, v in counts.items() if k.startswith("py ")) / steps
    c = sum(v for k, v in counts.items() if k.startswith("c ")) / steps
    return {"python_calls": python, "c_calls": c, "calls": python + c,
            "by_function": {k: v / steps for k, v in sorted(counts.items())},
            "bytecodes": _bytecodes(lambda: sim.step(*args))}


def _bytecodes(fn, steps: int = 20) -> float:
    """Bytecode instructions executed per call of fn (sys.settrace opcode events, every Python frame)."""
    count = [0]

    def trace(frame, event, arg):
        frame.f_trace_opcodes, frame.f_trace_lines = True, False
        if event == "opcode":
            count[0] += 1
        return trace

    sys.settrace(trace)
    for _ in range(steps):
        fn()
    sys.settrace(None)
    return count[0] / steps


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", metavar="LABEL", help="store the counts under LABEL in bench/results/step_calls.json")
    args = parser.parse_args()
    import wing_sim

    rows = []
    for config in MODELS:
        for label, gust in GUSTS.items():
            try:
                r = calls_per_step(config, None if label == "none" else gust)
            except TypeError:  # a Simulator.step without a gust argument (before gust inputs existed)
                continue
            rows.append({"P": config[0], "nonlinear": config[1], "aero": config[2], "gust": label, **r})
            print(f"{config[2]} P=Q={config[0]} nonlinear={config[1]} gust {label}: {r['python_calls']:.0f} Python + "
                  f"{r['c_calls']:.0f} C calls per step = {r['calls']:.0f}; {r['bytecodes']:.0f} bytecodes")
    if args.write:
        info = {**machine_info(), "library": str(Path(wing_sim.__file__).parent)}
        info["bench_commit"] = info.pop("git_commit", None)  # the measured library is LABEL's, not this tree's
        print(f"written {add_labelled_result(RESULTS / 'step_calls.json', args.write, {'machine': info, 'rows': rows})}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
