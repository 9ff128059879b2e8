"""Options shared by the wing-sim subcommands: wing, modes, aerodynamic model, JSON output."""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from wing_sim.dynamics.aeroelastic import AERO_MODELS

__all__ = ["add_model_arguments", "add_marching_arguments", "marching_limits", "model_from_args", "aero_options",
           "print_json", "parse_range", "check_writable", "progress", "check_model_options", "warn_if_heavy",
           "many_modes", "seconds_per_tick", "MAX_MODES", "add_study_arguments", "model_spec_from_args", "vary_axes",
           "run_study_from_args"]


def add_model_arguments(parser: argparse.ArgumentParser, aero: bool = True) -> None:
    parser.add_argument("--wing", default="hale", help="preset name (config/wings/*.yaml: hale, typical_section, ...) "
                        "or a YAML path")
    parser.add_argument("--modes", nargs=2, type=int, default=(5, 5), metavar=("P", "Q"),
                        help=f"bending and torsion mode counts, 1..{MAX_MODES} each (default 5 5; the node takes "
                             f"up to {NODE_MODES}; 3-5 converge, docs/nonlinear_results.md)")
    parser.add_argument("--damping", type=float, default=None,
                        help="modal structural damping ratio in [0, 1) of every mode (default: the wing file's)")
    if aero:
        parser.add_argument("--aero", default="wagner", choices=tuple(AERO_MODELS),
                            help="unsteady aerodynamics: wagner (Jones' 2-state Wagner strips, default), peters2d "
                                 "(Peters finite-state inflow per spanwise element: --states, --elements), peters3d "
                                 "(Peters-He 3D inflow: --harmonics, --radial)")
        parser.add_argument("--states", type=int, default=None, help="Peters 2D inflow states N per element")
        parser.add_argument("--elements", type=int, default=None, help="Peters 2D spanwise elements Z")
        parser.add_argument("--harmonics", type=int, default=None, help="Peters-He 3D harmonics M")
        parser.add_argument("--radial", type=int, default=None, help="Peters-He 3D highest radial index N")
        parser.add_argument("--no-reflection", dest="reflection", action="store_false", default=None,
                            help="Peters-He 3D: the seed's single blade (45 states at M=8) instead of the root mirror")
        parser.add_argument("--point-loads", dest="chord_average", action="store_false", default=None,
                            help="Peters-He 3D: pressure coefficients from point loads, no chord averaging")
    parser.add_argument("--json", action="store_true", help="machine-readable output on stdout")


MAX_MODES = 30   # per family, offline: 60 modes are ~12x the converged count and cost minutes per run
NODE_MODES = 8   # what wing_sim_node accepts (realtime/parameters.py)


def check_model_options(args) -> None:
    """Refuse mode counts and a damping ratio outside their ranges, naming the option."""
    p, q = args.modes
    if not (1 <= p <= MAX_MODES and 1 <= q <= MAX_MODES):
        raise ValueError(f"--modes: 1..{MAX_MODES} bending and 1..{MAX_MODES} torsion modes, got {p} {q}")
    damping = getattr(args, "damping", None)
    if damping is not None and not 0.0 <= damping < 1.0:
        raise ValueError(f"--damping: a modal damping ratio in [0, 1), got {damping!r}")


def many_modes(args) -> bool:
    """More modes than the node runs: worth a cost estimate before the run."""
    return max(args.modes) > NODE_MODES


def warn_if_heavy(args, seconds: float, what: str) -> None:
    """Tell a user who asked for more modes than the node runs how long the run will take (stderr)."""
    p, q = args.modes
    if many_modes(args):
        print(f"wing-sim: warning: --modes {p} {q} (3-5 per family converge, docs/nonlinear_results.md): "
              f"{what} will take about {seconds:.0f} s here", file=sys.stderr)


def seconds_per_tick(model, args, airspeed_mps: float) -> float:
    """Measured wall time of one fixed step (--dt, --substeps) of `model` at an airspeed, s."""
    import time

    from wing_sim.dynamics.simulator import Simulator

    sim = Simulator(model, dt_s=args.dt, min_substeps=args.substeps)
    sim.kick(0.01)
    sim.advance(2, airspeed_mps)      # compiles, warms the caches
    start = time.perf_counter()
    sim.advance(20, airspeed_mps)
    return (time.perf_counter() - start) / 20


def add_marching_arguments(parser: argparse.ArgumentParser, duration_help: str) -> None:
    """Time-marching options shared by simulate and sweep: duration, step, sampling, sub-steps,
    validity limits, kick, settled window and the nonlinear switches."""
    parser.add_argument("--duration", type=float, default=60.0, help=duration_help)
    parser.add_argument("--dt", type=float, default=0.001, help="fixed RK4 step, s (default 0.001, the node's 1 kHz)")
    parser.add_argument("--sample-dt", type=float, default=0.005, help="output sampling, s (multiple of --dt)")
    parser.add_argument("--substeps", type=int, default=1, help="at least this many RK4 sub-steps per --dt")
    parser.add_argument("--max-twist-deg", type=float, default=30.0, help="validity limit on |tip twist|, deg")
    parser.add_argument("--max-deflection", type=float, default=0.4,
                        help="validity limit on |tip deflection|, fraction of the span")
    parser.add_argument("--no-nonlinear-stiffness", action="store_true", help="drop the nonlinear stiffness terms")
    parser.add_argument("--no-nonlinear-inertia", action="store_true", help="drop the nonlinear inertia/damping terms")
    parser.add_argument("--kick", type=float, default=0.5,
                        help="initial tip velocity through bending mode 1, m/s, >= 0 (default 0.5; 0 = none)")
    parser.add_argument("--window", type=float, default=0.25, help="settled final window, fraction of the record")


def marching_limits(args):
    """Check the options of add_marching_arguments; the ValidityLimits they give."""
    import math

    from wing_sim.dynamics.simulator import ValidityLimits

    for name, value in (("--duration", args.duration), ("--dt", args.dt), ("--sample-dt", args.sample_dt)):
        if not (value > 0 and math.isfinite(value)):
            raise ValueError(f"{name}: must be positive, got {value!r}")
    if not 0 < args.max_twist_deg <= 180:
        raise ValueError(f"--max-twist-deg: must lie in (0, 180], got {args.max_twist_deg!r}")
    if not 0 < args.max_deflection:
        raise ValueError(f"--max-deflection: a positive fraction of the span, got {args.max_deflection!r}")
    if args.substeps < 1:
        raise ValueError(f"--substeps: must be >= 1, got {args.substeps}")
    if not 0 < args.window <= 1:
        raise ValueError(f"--window: a fraction in (0, 1], got {args.window!r}")
    if not (math.isfinite(args.kick) and args.kick >= 0):
        raise ValueError(f"--kick: a tip-velocity magnitude >= 0 m/s (0 = no kick), got {args.kick!r}")
    every = round(args.sample_dt / args.dt)
    if every < 1 or abs(every * args.dt - args.sample_dt) > 1e-9 * args.sample_dt:
        raise ValueError(f"--sample-dt: must be a multiple of --dt ({args.dt:g} s), got {args.sample_dt:g}")
    return ValidityLimits(math.radians(args.max_twist_deg), args.max_deflection)


def aero_options(args) -> dict:
    names = {"peters2d": (("states", "states"), ("elements", "elements")),
             "peters3d": (("harmonics", "harmonics"), ("radial", "radial"), ("reflection", "reflection"),
                          ("chord_average", "chord_average"))}.get(args.aero, ())
    return {key: getattr(args, attr) for key, attr in names if getattr(args, attr) is not None}


def model_from_args(args, **flags):
    """Load the wing and assemble the aeroelastic model the options describe."""
    from wing_sim.dynamics.aeroelastic import build_model
    from wing_sim.wing import load_wing

    check_model_options(args)
    p, q = args.modes
    wing = load_wing(args.wing)
    aero = getattr(args, "aero", "wagner")
    return build_model(wing, p, q, aero_model=aero, damping_ratio=args.damping,
                       **(aero_options(args) if hasattr(args, "aero") else {}), **flags)


def check_writable(path: str | None, option: str) -> None:
    """Refuse an output file whose folder does not exist or cannot be written, before any computing."""
    import os
    from pathlib import Path

    if path is None:
        return
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if target.is_dir():
        raise ValueError(f"{option}: {path} is a directory; give a file name")
    if not folder.is_dir():
        raise ValueError(f"{option}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise ValueError(f"{option}: folder {str(folder)!r} is not writable")


def progress(args, total: int | None = None, desc: str = "", unit: str = "it"):
    """A tqdm progress bar on stderr; silent with --json and when stderr is not a terminal."""
    from tqdm import tqdm

    quiet = bool(getattr(args, "json", False)) or not sys.stderr.isatty()
    return tqdm(total=total, desc=desc, unit=unit, disable=quiet, leave=False, file=sys.stderr, dynamic_ncols=True)


def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def print_json(data: dict) -> None:
    json.dump(data, sys.stdout, default=_plain)
    sys.stdout.write("\n")


def parse_range(text: str) -> np.ndarray:
    """'start:stop:step' (inclusive stop) or 'a,b,c' -> speeds in m/s."""
    try:
        if ":" in text:
            start, stop, step = (float(x) for x in text.split(":"))
            if step <= 0 or stop <= start:
                raise ValueError
            return np.arange(start, stop + 0.5 * step, step)
        return np.array([float(x) for x in text.split(",")])
    except ValueError:
        raise ValueError(f"--speeds: expected START:STOP:STEP with STOP > START and STEP > 0, or a,b,c; got {text!r}") from None


def add_study_arguments(parser: argparse.ArgumentParser, what: str | None) -> None:
    """Options of the commands that run many independent runs (wing_sim.studies): where and what out;
    --vary too unless `what` is None."""
    if what is not None:
        parser.add_argument("--vary", action="append", default=[], metavar="KEY=START:STOP:N",
                            help=f"{what} over a wing-file key or model option, N values from START to STOP "
                            "(or KEY=a,b,c); repeat for a grid")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes of the embedded dask LocalCluster, "
                        ">= 1 (default: all cores)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="run on an existing dask scheduler instead (its workers need wing_sim installed); "
                        "'serial': one run after another in this process")
    parser.add_argument("--table", metavar="STEM", help="write every run, inputs and outputs, to STEM.csv and STEM.parquet")


def model_spec_from_args(args) -> dict:
    """The model part of a run spec (wing mapping, modes, aerodynamics, switches), checked."""
    from wing_sim.dynamics.aeroelastic import AERO_MODELS
    from wing_sim.wing import load_wing, read_wing_data, wing_keys

    if args.aero not in AERO_MODELS:
        raise ValueError(f"--aero: unknown model {args.aero!r}")
    check_model_options(args)
    p, q = args.modes
    wing, data = load_wing(args.wing), read_wing_data(args.wing)  # a bad file fails here, with the key named
    data.update({k: getattr(wing, k) for k in wing_keys(wing.kind) if k in data})  # numbers, as validated
    return {"wing": data, "bending_modes": p, "torsion_modes": q, "aero_model": args.aero,
            "aero_options": aero_options(args), "damping_ratio": args.damping,
            "nonlinear_stiffness": not getattr(args, "no_nonlinear_stiffness", True),
            "nonlinear_inertia": not getattr(args, "no_nonlinear_inertia", True)}


def vary_axes(args, base: dict, options: tuple[str, ...]) -> list[tuple[str, list]]:
    """The --vary options as grid axes [(key, values)], each key checked against the base spec."""
    from wing_sim.studies.specs import check_vary_key, parse_vary

    axes = []
    for text in args.vary:
        key, values = parse_vary(text)
        if key in (k for k, _ in axes):
            raise ValueError(f"--vary {key}: given twice")
        if key == "structural_damping_ratio" and base["damping_ratio"] is not None:
            raise ValueError("--vary structural_damping_ratio: conflicts with --damping")
        check_vary_key(key, values, base, options)
        axes.append((key, values))
    return axes


def _check_scheduler(args) -> str | None:
    if args.jobs is not None and args.jobs < 1:
        raise ValueError(f"--jobs: at least 1 worker process, got {args.jobs} (leave it out for all cores)")
    text = args.scheduler
    if text is None or text == "serial":
        return text
    if not text.startswith(("tcp://", "tls://", "ucx://", "inproc://")) or ":" not in text.split("://", 1)[1]:
        raise ValueError(f"--scheduler: expected tcp://HOST:PORT or 'serial', got {text!r}")
    return text


def run_study_from_args(args, task, specs: list[dict], label: str):
    """Run the study the options describe (progress bar on a terminal, table with --table).

    On Ctrl-C: the partial table written, said so on stderr, None returned (the caller exits 130).
    """
    from wing_sim.studies.runner import StudyInterrupted, run_study

    scheduler = _check_scheduler(args)
    check_writable(args.table and str(_table_stem(args.table)) + ".csv", "--table")
    try:
        with progress(args, total=len(specs), desc=label, unit="run") as bar:
            result = run_study(task, specs, scheduler=scheduler, workers=args.jobs or 0,
                               on_done=lambda record: bar.update(1))
    except StudyInterrupted as stop:
        done = stop.result
        where = ""
        if args.table and done.records:
            where = "; partial table written to " + " and ".join(map(str, _write_table(args.table, specs, done)))
        print(f"wing-sim {label}: interrupted, {len(done.records)} of {done.n_runs} runs finished{where}",
              file=sys.stderr)
        return None
    except OSError as exc:
        if scheduler:
            raise OSError(f"--scheduler: {exc}") from None
        raise
    if args.table:
        _write_table(args.table, specs, result)
    return result


def _table_stem(text: str):
    from wing_sim.studies.table import table_paths

    return table_paths(text)[0].with_suffix("")


def _write_table(stem: str, specs: list[dict], result):
    from wing_sim.studies.table import table_rows, write_table

    return write_table(table_rows(specs, result.records, result.timings), stem)
