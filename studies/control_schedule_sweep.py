"""Frozen-airspeed sweep of a controller file (docs/control.md, gain scheduling): closed-loop growth
rate at every whole m/s from 0 to 48, the loop margins (from the poles) from MARGINS_FROM m/s on, and
the closed-loop flutter speed by bisection.

    .venv/bin/python -u studies/control_schedule_sweep.py config/controllers/flutter_lqg_scheduled.npz OUT.json 28
"""
import json
import sys

import numpy as np

from wing_sim.control.analysis import MARGINAL_RADIUS, _boundary, closed_loop_matrix, loop_margins
from wing_sim.control.controller import load_controller
from wing_sim.control.design import design_plant
from wing_sim.dynamics.aeroelastic import build_model
from wing_sim.wing import load_wing

m = build_model(load_wing("hale"), 5, 5)
c = load_controller(sys.argv[1])
rho = lambda U: np.abs(np.linalg.eigvals(closed_loop_matrix(design_plant(m, U, 1e-3), c))).max()
rows = []
for U in np.arange(0.0, 48.01, 1.0):
    r = rho(U)
    ok = r < MARGINAL_RADIUS
    if not ok:
        mg = (0, 0, 0)
    elif U >= float(sys.argv[3]):
        mg = loop_margins(design_plant(m, U, 1e-3), c)
    else:
        mg = (np.nan, np.nan, np.nan)
    rows.append((float(U), float(np.log(r)/1e-3), float(min(mg[0], mg[1])), float(mg[2])))
    print(rows[-1], flush=True)
first_bad = next(U for U, g, *_ in rows if g > np.log(MARGINAL_RADIUS)/1e-3 and U > 0)
flutter = _boundary(lambda U: rho(U) < MARGINAL_RADIUS, first_bad - 1.0, first_bad, 20)
print("closed-loop flutter", flutter)
json.dump({"rows": rows, "closed_loop_flutter_mps": flutter}, open(sys.argv[2], "w"))
