"""state_is_finite: the node's one check before a tick is published (no ROS)."""
import dataclasses

import numpy as np
import pytest

from wing_sim.dynamics.simulator import Simulator
from wing_sim.realtime.health import state_is_finite

SCALARS = ("tip_deflection_m", "tip_twist_rad", "tip_deflection_rate_mps", "tip_twist_rate_rad_s", "root_shear_n",
           "root_bending_moment_nm", "root_torsion_nm")
ARRAYS = ("eta", "eta_d", "flap_rad", "flap_rate_rad_s")


@pytest.fixture(scope="module")
def state():
    sim = Simulator.from_params()
    sim.kick(tip_velocity_mps=0.5)
    for _ in range(20):
        sim.step(30.0, np.zeros(sim.n_flaps), 0.0)
    return sim.state()


def test_a_running_state_and_huge_finite_values_are_finite(state):
    assert state_is_finite(state)
    huge = {name: 1e308 for name in SCALARS}          # their sum would overflow; each is finite
    huge.update({name: np.full_like(getattr(state, name), -1e308) for name in ARRAYS})
    assert state_is_finite(dataclasses.replace(state, **huge))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("name", SCALARS + ARRAYS)
def test_any_non_finite_published_number_is_caught(state, name, bad):
    value = getattr(state, name)
    if isinstance(value, np.ndarray):
        value = value.copy()
        value[-1] = bad
    else:
        value = bad
    assert not state_is_finite(dataclasses.replace(state, **{name: value}))
