"""wing-sim linearize: the linear aeroelastic system at an airspeed, exported for control design.

The .npz holds A, B, C, D and the state/input/output labels (x' = A x + B u, y = C x + D u;
u = [beta, beta_t, beta_tt] per flap and the vertical gust velocity w_g (m/s, last column: B_w),
y = tip deflection m, twist rad and their rates), plus A_act, B_act, C_act, D_act: the same plant
with each flap's 2nd-order actuator appended, so that the inputs are the commanded flap angles (rad)
and w_g — the form python-control or MATLAB would want.
"""
from __future__ import annotations

import numpy as np

from wing_sim.cli.common import add_model_arguments, model_from_args, print_json
from wing_sim.dynamics.actuator import with_actuators


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    parser.add_argument("--speed", type=float, required=True, help="airspeed U, m/s")
    parser.add_argument("-o", "--output", required=True, metavar="FILE.npz")


def run(args) -> int:
    if not np.isfinite(args.speed) or args.speed <= 0:
        raise ValueError(f"--speed: must be a positive airspeed in m/s, got {args.speed}")
    model = model_from_args(args)
    system = model.linear_system(args.speed)
    A_act, B_act, C_act, D_act = with_actuators(system, model.model.flaps)
    np.savez(args.output, A=system.A, B=system.B, C=system.C, D=system.D, A_act=A_act, B_act=B_act, C_act=C_act,
             D_act=D_act, state_labels=np.array(system.state_labels), input_labels=np.array(system.input_labels),
             output_labels=np.array(system.output_labels), airspeed_mps=args.speed, wing=model.model.name,
             aero_model=model.aero.name, modes=np.array(args.modes))
    ev = np.linalg.eigvals(system.A)
    summary = {"output": args.output, "airspeed_mps": args.speed, "n_states": int(system.A.shape[0]),
               "n_inputs": int(system.B.shape[1]), "n_outputs": int(system.C.shape[0]),
               "max_real_eigenvalue_1_s": float(ev.real.max())}
    if args.json:
        print_json(summary)
    else:
        print(", ".join(f"{k}={v}" for k, v in summary.items()))
    return 0
