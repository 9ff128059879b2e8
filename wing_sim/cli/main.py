"""`wing-sim`: offline analyses on the model library (modes, flutter, linearize, simulate, sweep, lift, bag, control).

Each subcommand lives in wing_sim/cli/<name>.py with `add_arguments(parser)` and `run(args) -> int`.
Errors (bad wing files, bad options) print one line `wing-sim: error: ...` and exit non-zero.
"""
from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["main", "COMMANDS"]

COMMANDS = {
    "modes": "natural frequencies of the wing (bending, torsion, coupled)",
    "flutter": "linear flutter analysis: eigen sweep, flutter and divergence speeds, V-g/V-omega",
    "linearize": "export the linear state space x' = A x + B u, y = C x at an airspeed (.npz)",
    "simulate": "nonlinear time response, LCO amplitude/frequency/spectrum",
    "sweep": "RMS and Poincare peaks against airspeed (bifurcation diagram)",
    "lift": "unsteady lift distributions of a wing in prescribed harmonic motion, 2D vs 3D",
    "bag": "recorded runs: info, csv, rrd, analyze",
    "control": "flutter-suppression controller: design (LQG, python-control), analyze (closed loop vs airspeed)",
}


def _parser() -> tuple[argparse.ArgumentParser, dict]:
    parser = argparse.ArgumentParser(prog="wing-sim", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    modules = {}
    for name, help_text in COMMANDS.items():
        try:
            module = importlib.import_module(f"wing_sim.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"wing_sim.cli.{name}":
                raise
            continue  # not built yet
        modules[name] = module
        module.add_arguments(sub.add_parser(name, help=help_text, description=help_text))
    return parser, modules


def main(argv: list[str] | None = None) -> int:
    parser, modules = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return int(modules[args.command].run(args) or 0)
    except (ValueError, OSError) as exc:  # WingFileError is a ValueError
        print(f"wing-sim {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
