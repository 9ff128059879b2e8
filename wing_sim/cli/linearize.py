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


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    parser.add_argument("--speed", type=float, required=True, help="airspeed U, m/s")
    parser.add_argument("-o", "--output", required=True, metavar="FILE.npz")


def with_actuators(system, flaps):
    """Append beta_tt = w^2 (beta_cmd - beta) - 2 zeta w beta_t (zeta = 0.7) for each flap.

    Inputs of the result: the F flap commands (rad), then the plant's inputs after its 3F flap
    inputs unchanged (the gust velocity w_g, m/s: its column B_w)."""
    A, C = system.A, system.C
    n, F = A.shape[0], len(flaps)
    B, B_rest = system.B[:, :3 * F], system.B[:, 3 * F:]
    if F == 0:
        return A, B_rest, C, np.zeros((C.shape[0], B_rest.shape[1]))
    w = np.array([f.bandwidth_rad_s for f in flaps])
    act_A = np.block([[np.zeros((F, F)), np.eye(F)], [-np.diag(w**2), -np.diag(1.4 * w)]])
    act_B = np.vstack([np.zeros((F, F)), np.diag(w**2)])
    # plant input u = [beta, beta_t, beta_tt] = [x1, x2, act_A[F:] x + act_B[F:] cmd]
    u_of_x = np.vstack([np.hstack([np.eye(F), np.zeros((F, F))]), np.hstack([np.zeros((F, F)), np.eye(F)]), act_A[F:]])
    u_of_cmd = np.vstack([np.zeros((2 * F, F)), act_B[F:]])
    A_aug = np.block([[A, B @ u_of_x], [np.zeros((2 * F, n)), act_A]])
    B_aug = np.hstack([np.vstack([B @ u_of_cmd, act_B]), np.vstack([B_rest, np.zeros((2 * F, B_rest.shape[1]))])])
    C_aug = np.hstack([C, np.zeros((C.shape[0], 2 * F))])
    return A_aug, B_aug, C_aug, np.zeros((C.shape[0], B_aug.shape[1]))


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
