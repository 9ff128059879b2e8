"""`wing-sim`: offline analyses on the model library (modes, flutter, linearize, simulate, sweep, flutter-map,
monte-carlo, gust, lift, bag, control).

Each subcommand lives in wing_sim/cli/<name>.py with `add_arguments(parser)` and `run(args) -> int`.
Errors (bad wing files, bad options) print one line `wing-sim: error: ...` and exit non-zero.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from wing_sim import package_version
from wing_sim.cli.common import check_writable

__all__ = ["main", "COMMANDS"]

COMMANDS = {
    "modes": "natural frequencies of the wing (bending, torsion, coupled)",
    "flutter": "linear flutter analysis: eigen sweep, flutter and divergence speeds, V-g/V-omega",
    "linearize": "export the linear state space x' = A x + B u, y = C x at an airspeed (.npz)",
    "simulate": "nonlinear time response, LCO amplitude/frequency/spectrum",
    "sweep": "RMS and Poincare peaks against airspeed (bifurcation diagram), over further keys with --vary",
    "flutter-map": "linear flutter speed over one or two wing-file keys or model options (--vary)",
    "monte-carlo": "peak and RMS loads in seeded turbulence over many seeds, with intervals and exceedance",
    "gust": "linear gust response: frequency response to w_g, RMS in turbulence (PSD method)",
    "lift": "unsteady lift distributions of a wing in prescribed harmonic motion, 2D vs 3D",
    "bag": "recorded runs: info, csv, rrd, analyze, recover",
    "control": "flutter-suppression controller: design (LQG, python-control), analyze (closed loop vs airspeed)",
}


_OUTPUT_FILES = {"plot": "--plot", "spectrum": "--spectrum"}  # file-output options of any subcommand


def _parser() -> tuple[argparse.ArgumentParser, dict]:
    parser = argparse.ArgumentParser(prog="wing-sim", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    modules = {}
    for name, help_text in COMMANDS.items():
        try:
            module = importlib.import_module(f"wing_sim.cli.{name.replace('-', '_')}")
        except ModuleNotFoundError as exc:
            if exc.name != f"wing_sim.cli.{name.replace('-', '_')}":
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
        for dest, option in _OUTPUT_FILES.items():   # a bad output path fails before the computation
            check_writable(getattr(args, dest, None), option)
        return int(modules[args.command].run(args) or 0)
    except (ValueError, OSError) as exc:  # WingFileError is a ValueError
        print(f"wing-sim {args.command}: error: {as_options(str(exc))}", file=sys.stderr)
        return 2


# library argument names -> the options that set them, so that an error names what the user wrote
_OPTION_NAMES = {"airspeed_mps": "--speed", "sample_dt_s": "--sample-dt", "dt_s": "--dt", "duration_s": "--duration",
                 "tip_velocity_mps": "--kick", "kick_tip_velocity_mps": "--kick", "flap_command_rad": "--flap",
                 "structural_damping": "--damping", "damping_ratio": "--damping", "min_substeps": "--substeps",
                 "tol_mps": "--tol", "rtol/atol": "--rtol", "states": "--states", "elements": "--elements",
                 "harmonics": "--harmonics", "radial": "--radial", "window_fraction": "--window", "wing": "--wing"}


def as_options(message: str) -> str:
    """An error message of the library with its argument names replaced by the CLI's options: a
    leading 'name:' always, a name with an underscore anywhere (plain words like 'states' only lead).
    A message that starts with an option is worded for the command line already (--vary names wing-file
    keys and model options as the user wrote them) and is left as it is."""
    import re

    if message.startswith("--"):
        return message
    head, sep, rest = message.partition(":")
    if sep and head.strip() in _OPTION_NAMES:
        message = _OPTION_NAMES[head.strip()] + sep + rest
    names = sorted((n for n in _OPTION_NAMES if "_" in n), key=len, reverse=True)
    return re.sub(r"(?<![\w-])(" + "|".join(map(re.escape, names)) + r")(?![\w])",
                  lambda m: _OPTION_NAMES[m.group(1)], message)


if __name__ == "__main__":
    sys.exit(main())
