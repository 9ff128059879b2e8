"""wing-sim modes: uncoupled bending and torsion frequencies and the coupled in-vacuo frequencies (rad/s)."""
from __future__ import annotations

import numpy as np
from scipy.linalg import eigh

from wing_sim.cli.common import add_model_arguments, check_model_options, print_json


def add_arguments(parser) -> None:
    add_model_arguments(parser, aero=False)


def frequencies(structure) -> dict:
    """{'bending_rad_s', 'torsion_rad_s', 'coupled_rad_s'} from the Galerkin matrices."""
    P = structure.basis.n_bending
    m, k = structure.mass, structure.stiffness
    block = lambda sl: np.sqrt(np.maximum(eigh(k[sl, sl], m[sl, sl], eigvals_only=True), 0.0))
    return {"bending_rad_s": block(slice(0, P)), "torsion_rad_s": block(slice(P, None)),
            "coupled_rad_s": np.sqrt(np.maximum(eigh(k, m, eigvals_only=True), 0.0))}


def run(args) -> int:
    from wing_sim.structure.galerkin import build_structure
    from wing_sim.wing import load_wing

    check_model_options(args)
    wing = load_wing(args.wing)
    result = frequencies(build_structure(wing, *args.modes, damping_ratio=args.damping))
    if args.json:
        print_json(result)
        return 0
    print(f"{wing.name}: natural frequencies, rad/s (Hz)")
    for key in ("bending_rad_s", "torsion_rad_s", "coupled_rad_s"):
        values = ", ".join(f"{w:.4f} ({w / 2 / np.pi:.4f})" for w in result[key])
        print(f"  {key.split('_')[0]:8s} {values}")
    return 0
