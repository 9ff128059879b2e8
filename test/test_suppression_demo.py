"""`wing_sim_demo --scenario flutter-suppression`, shortened (3 s open loop, 4 s controller on, 0.5 s
settling, 1.5 s per turbulence segment), end to end: node, controller and recorder processes in
lockstep, the summary's numbers, the bag and the rerun recording."""
from __future__ import annotations

import json

from wing_sim.ros.suppression_demo import Phases


def test_phases_are_checked():
    import pytest

    with pytest.raises(ValueError, match="turbulence_s"):
        Phases(6.0, 8.0, 2.0, 0.0)
    assert Phases(3.0, 4.0, 0.5, 1.5).switch_times_s == (3.0, 7.0, 7.5, 9.0, 10.5)


def test_flutter_suppression_scenario_end_to_end(spawn_python, tmp_path):
    out = tmp_path / "demo"
    proc = spawn_python(["-m", "wing_sim.ros.demo", "--scenario", "flutter-suppression", "--phases", "3,4,0.5,1.5",
                         "--out", str(out)])
    assert proc.wait(1500) == 0, proc.read_output()       # lockstep: slower under load, never timing-dependent
    result = json.loads((out / "summary_flutter_suppression.json").read_text())
    events = {s["event"]: s["sim_time_s"] for s in result["switches"]}
    assert 3.0 <= events["controller on"] < 4.0                   # at the first LCO peak after 3 s
    assert result["lco_tip_twist_amplitude_deg"] > 7.0           # the 7.9 deg LCO has developed
    assert result["captured_tip_twist_amplitude_deg"] < 0.1 * result["lco_tip_twist_amplitude_deg"]
    assert result["flap_peak_after_on_deg"] <= 20.06             # inside the 0.35 rad deflection limit
    gla = result["gust_load_alleviation"]
    # off: the flap only returns to zero (actuator) from where the controller left it
    assert gla["with_controller"]["flap_rms_deg"] > 0.1 and gla["without_controller"]["flap_rms_deg"] < \
        gla["with_controller"]["flap_rms_deg"]
    assert gla["with_controller"]["gust_rms_mps"] > 0.0
    assert abs(gla["with_controller"]["gust_rms_mps"] - gla["without_controller"]["gust_rms_mps"]) < 0.2 * \
        gla["with_controller"]["gust_rms_mps"]                   # the same gust series, a few ticks apart
    assert gla["rms_reduction"] > 0.2
    assert result["ticks_received"] >= 10_500
    assert (out / "bag_flutter_suppression" / "metadata.yaml").exists()
    assert (out / "flutter_suppression.rrd").stat().st_size > 100_000
