"""wing-sim linearize: the linear aeroelastic system at an airspeed, exported for control design.

The .npz holds A, B, C, D and the state/input/output labels (x' = A x + B u, y = C x + D u;
u = [beta, beta_t, beta_tt] per flap and the vertical gust velocity w_g (m/s, last column: B_w),
y = tip deflection m, twist rad and their rates), plus A_act, B_act, C_act, D_act: the same plant
with each flap's 2nd-order actuator appended, so that the inputs are the commanded flap angles (rad)
and w_g — the form python-control or MATLAB would want.

--turbulence dryden:sigma=S,length=L (or von_karman:...) appends the turbulence shaping filter
(`analysis.gust_response.with_turbulence_filter`): its states after the wing's (and before the
actuators' in the actuator form), one more input `turbulence_noise` (unit-intensity white noise, last
column) and one more output `turbulence_velocity_mps`; the filter output drives B_w together with the
w_g input. The stationary covariance (A P + P A^T + B_n B_n^T = 0) then gives the RMS response.
"""
from __future__ import annotations

import numpy as np

from wing_sim.analysis.gust_response import with_turbulence_filter
from wing_sim.cli.common import add_model_arguments, model_from_args, print_json
from wing_sim.disturbances.turbulence import parse_turbulence
from wing_sim.dynamics.actuator import with_actuators


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    parser.add_argument("--speed", type=float, required=True, help="airspeed U, m/s")
    parser.add_argument("-o", "--output", required=True, metavar="FILE.npz")
    parser.add_argument("--turbulence", metavar="dryden:sigma=M/S,length=M",
                        help="augment with the turbulence shaping filter (dryden | von_karman; sigma m/s, length m; "
                             "seed ignored): its states, a unit white-noise input turbulence_noise, an output "
                             "turbulence_velocity_mps")


def run(args) -> int:
    if not np.isfinite(args.speed) or args.speed <= 0:
        raise ValueError(f"--speed: must be a positive airspeed in m/s, got {args.speed}")
    spec = parse_turbulence(args.turbulence) if args.turbulence else None
    model = model_from_args(args)
    system = model.linear_system(args.speed)
    if spec is not None:
        system = with_turbulence_filter(system, model.gust_input, spec)
    A_act, B_act, C_act, D_act = with_actuators(system, model.model.flaps)
    np.savez(args.output, A=system.A, B=system.B, C=system.C, D=system.D, A_act=A_act, B_act=B_act, C_act=C_act,
             D_act=D_act, state_labels=np.array(system.state_labels), input_labels=np.array(system.input_labels),
             output_labels=np.array(system.output_labels), airspeed_mps=args.speed, wing=model.model.name,
             aero_model=model.aero.name, modes=np.array(args.modes), turbulence=args.turbulence or "")
    ev = np.linalg.eigvals(system.A)
    summary = {"output": args.output, "airspeed_mps": args.speed, "n_states": int(system.A.shape[0]),
               "n_inputs": int(system.B.shape[1]), "n_outputs": int(system.C.shape[0]),
               "max_real_eigenvalue_1_s": float(ev.real.max()),
               "turbulence": None if spec is None else {"model": spec.model, "sigma_mps": spec.sigma_mps,
                                                        "length_m": spec.length_m,
                                                        "filter_states": system.A.shape[0] - model.n_states}}
    if args.json:
        print_json(summary)
    else:
        print(", ".join(f"{k}={v}" for k, v in summary.items()))
    return 0
