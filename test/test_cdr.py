"""The byte templates of wing_sim_msgs_py.cdr against rosbags' own CDR serialiser: for every templated
layout, blocks of ticks filled by cdr.Template + layouts.*_values are byte for byte what rosbags
writes for the scalar layout of each tick (real simulated values and edge values; joint-name and
frame strings of odd and even lengths, so that the CDR alignment padding varies)."""
from __future__ import annotations

import functools

import numpy as np
import pytest

from wing_sim.bags.writer import rosbags_messages, shape_template, state_templates
from wing_sim_msgs_py import cdr, layouts, topics

M = rosbags_messages()


def _edge_values(rng, n: int) -> np.ndarray:
    """n float64s mixing negative zero, zero, tiny/huge magnitudes, subnormals and ordinary values."""
    edges = np.array([-0.0, 0.0, 5e-324, -5e-324, 1e-300, -1e300, 1.7976931348623157e308, np.pi, -1.0, 2.0 ** -1074])
    return np.where(rng.random(n) < 0.5, rng.choice(edges, n), rng.normal(scale=10.0, size=n))


@functools.cache
def _real_run(n_ticks: int, modes=(5, 5)):
    """States of a kicked hale run at 33 m/s (above flutter) with a moving flap command."""
    from wing_sim.realtime.parameters import PARAMETER_DEFAULTS, build_simulator

    sim = build_simulator({**PARAMETER_DEFAULTS, "bending_modes": modes[0], "torsion_modes": modes[1]})
    sim.kick(tip_velocity_mps=0.5)
    states = []
    for k in range(n_ticks):
        sim.step(33.0, np.full(sim.n_flaps, 0.02 * np.sin(0.05 * k)))
        states.append(sim.state())
    return sim, states


def _check(entry, template, values, stamps_s, messages):
    """Template bytes == rosbags' bytes for every tick."""
    ns = cdr.stamps_ns(stamps_s)
    ours = template.messages(values, ns)
    assert len(ours) == len(messages)
    for k, (a, msg) in enumerate(zip(ours, messages)):
        b = bytes(M.store.serialize_cdr(msg, entry.type))
        assert a == b, f"{entry.name} tick {k}: {len(a)} vs {len(b)} bytes, first difference at byte " \
            f"{next(i for i, (x, y) in enumerate(zip(a, b)) if x != y) if len(a) == len(b) else '-'}"


@pytest.mark.parametrize("modes", [(5, 5), (3, 2), (1, 1)])
def test_state_templates_equal_rosbags_on_a_real_run(modes):
    """A real run's 300 ticks: all five state topics, byte for byte, for mode counts whose joint names
    make odd and even CDR string lengths."""
    sim, states = _real_run(300, modes)
    span = float(sim.shape(2)[0][-1])
    n_bending = modes[0]
    templates = state_templates(M, n_bending, sum(modes), sim.n_flaps, span)
    t = np.array([s.time_s for s in states])
    col = lambda name: np.array([getattr(s, name) for s in states])     # noqa: E731
    v, phi, vd, phid = col("tip_deflection_m"), col("tip_twist_rad"), col("tip_deflection_rate_mps"), col("tip_twist_rate_rad_s")
    _check(topics.TIP_STATE, templates[topics.TIP_STATE], layouts.tip_state_values(v, phi, vd, phid), t,
           [layouts.tip_state(M, s.time_s, *x) for s, x in zip(states, zip(v, phi, vd, phid))])
    _check(topics.MODAL_STATE, templates[topics.MODAL_STATE], layouts.modal_state_values(col("eta"), col("eta_d")), t,
           [layouts.modal_state(M, s.time_s, s.eta, s.eta_d, n_bending) for s in states])
    _check(topics.TIP_POSE, templates[topics.TIP_POSE], layouts.tip_pose_values(span, v, phi), t,
           [layouts.tip_pose(M, s.time_s, span, s.tip_deflection_m, s.tip_twist_rad) for s in states])
    shear, moment, torsion = col("root_shear_n"), col("root_bending_moment_nm"), col("root_torsion_nm")
    _check(topics.ROOT_LOADS, templates[topics.ROOT_LOADS], layouts.root_loads_values(shear, moment, torsion), t,
           [layouts.root_loads(M, s.time_s, s.root_shear_n, s.root_bending_moment_nm, s.root_torsion_nm) for s in states])
    cmd = np.array([np.full(sim.n_flaps, 0.02 * np.sin(0.05 * k)) for k in range(len(states))])
    airspeed, rate = np.full(len(states), 33.0), np.zeros(len(states))
    kick, gust = np.where(np.arange(len(states)) == 0, 0.5, 0.0), 0.1 * np.sin(t)
    _check(topics.APPLIED_INPUTS, templates[topics.APPLIED_INPUTS],
           layouts.applied_inputs_values(airspeed, rate, cmd, col("flap_rad"), col("flap_rate_rad_s"), kick, gust), t,
           [layouts.applied_inputs(M, s.time_s, 33.0, 0.0, c, s.flap_rad, s.flap_rate_rad_s, k, g)
            for s, c, k, g in zip(states, cmd, kick, gust)])


@pytest.mark.parametrize("n_flaps", [0, 1, 2, 3])
def test_state_templates_equal_rosbags_on_edge_values(n_flaps):
    """Negative zero, subnormals, huge values and stamps at second boundaries and half-nanosecond
    ties, with 0..3 flaps (applied_inputs' joint names flap_k_command/flap_k change the padding)."""
    rng = np.random.default_rng(11 + n_flaps)
    n, n_bending, n_modes, span = 64, 3, 5, 16.0
    templates = state_templates(M, n_bending, n_modes, n_flaps, span)
    t = np.concatenate([[0.0, 1.0, 0.999999999, 1.0000000005, 2.5e-9, 4294.967295], rng.uniform(0, 3000, n - 6)])
    x = _edge_values(rng, (n, 12 + 2 * n_modes + 3 * n_flaps)).reshape(n, -1)
    v, phi, vd, phid, shear, moment, torsion, airspeed, rate, kick, gust = x[:, :11].T
    eta, eta_d = x[:, 11:11 + n_modes], x[:, 11 + n_modes:11 + 2 * n_modes]
    cmd, flap, flap_rate = np.split(x[:, 11 + 2 * n_modes:11 + 2 * n_modes + 3 * n_flaps], 3, axis=1)
    phi = np.where(np.abs(phi) > 1e6, -0.0, phi)       # the quaternion of a finite twist
    _check(topics.TIP_STATE, templates[topics.TIP_STATE], layouts.tip_state_values(v, phi, vd, phid), t,
           [layouts.tip_state(M, *r) for r in zip(t, v, phi, vd, phid)])
    _check(topics.MODAL_STATE, templates[topics.MODAL_STATE], layouts.modal_state_values(eta, eta_d), t,
           [layouts.modal_state(M, ti, e, ed, n_bending) for ti, e, ed in zip(t, eta, eta_d)])
    _check(topics.TIP_POSE, templates[topics.TIP_POSE], layouts.tip_pose_values(span, v, phi), t,
           [layouts.tip_pose(M, ti, span, a, b) for ti, a, b in zip(t, v, phi)])
    _check(topics.ROOT_LOADS, templates[topics.ROOT_LOADS], layouts.root_loads_values(shear, moment, torsion), t,
           [layouts.root_loads(M, *r) for r in zip(t, shear, moment, torsion)])
    _check(topics.APPLIED_INPUTS, templates[topics.APPLIED_INPUTS],
           layouts.applied_inputs_values(airspeed, rate, cmd, flap, flap_rate, kick, gust), t,
           [layouts.applied_inputs(M, *r) for r in zip(t, airspeed, rate, cmd, flap, flap_rate, kick, gust)])


@pytest.mark.parametrize("n_points", [2, 33, 40])
def test_shape_template_equals_rosbags(n_points):
    """~/wing_shape (a Marker of n_points points) by shape_template + layouts.wing_shape_values: byte for
    byte rosbags' serialization of layouts.wing_shape, on a real run's deflections and on edge values."""
    sim, states = _real_run(300)
    s_m = sim.shape(n_points)[0]
    v = np.array([sim.shape(n_points, np.concatenate([st.eta, st.eta_d, st.x_a]))[1] for st in states[::7]])
    rng = np.random.default_rng(n_points)
    v = np.vstack([v, _edge_values(rng, 8 * n_points).reshape(8, n_points)])
    t = np.concatenate([[st.time_s for st in states[::7]], rng.uniform(0, 3000, 8)])
    _check(topics.WING_SHAPE, shape_template(M, s_m), layouts.wing_shape_values(s_m, v), t,
           [layouts.wing_shape(M, ti, s_m, vi) for ti, vi in zip(t, v)])


def test_template_rejects_a_wrong_value_count():
    template = state_templates(M, 1, 2, 1, 16.0)[topics.TIP_STATE]
    with pytest.raises(ValueError, match=r"values must be \(N, 6\)"):
        template.fill(np.zeros((3, 5)), np.zeros(3, dtype=np.int64))


@pytest.mark.parametrize(("modes", "n_flaps"), [((5, 5), 1), ((3, 2), 2), ((1, 1), 0)])
def test_node_state_bytes_equal_rclpy_serialisation(modes, n_flaps):
    """The node's per-tick messages as StateBytes (templates of rclpy's serialisation, walked with the
    rclpy field types) are byte for byte rclpy's serialize_message of the conversions' builders (its
    alignment padding, stale memory in rclpy's bytes, zeroed), on a real run's states and on edge
    values (negative zero, subnormals, huge), for 0..2 flaps."""
    from rclpy.serialization import serialize_message

    from wing_sim_msgs_py import conversions as cv

    sim, states = _real_run(300, modes)
    states = states[:120]
    span = float(sim.shape(2)[0][-1])
    raw = cv.StateBytes(modes[0], sum(modes), n_flaps, span)
    rng = np.random.default_rng(sum(modes) + n_flaps)
    for k, st in enumerate(states):
        t = st.time_s if k % 2 else float(rng.uniform(0, 5000))
        ns = cdr.stamp_ns(t)
        e = _edge_values(rng, 40) if k % 3 == 0 else rng.normal(size=40)
        f = e[30:30 + 3 * n_flaps].reshape(3, n_flaps)
        acc, rate = (np.array([st.tip_deflection_rate_mps, e[0], e[1]]), np.array([e[2], st.tip_twist_rate_rad_s, e[3]]))
        pairs = [
            (raw.tip_state(ns, st.tip_deflection_m, st.tip_twist_rad, e[4], st.tip_twist_rate_rad_s),
             cv.tip_state_msg(t, st.tip_deflection_m, st.tip_twist_rad, e[4], st.tip_twist_rate_rad_s)),
            (raw.modal_state(ns, st.eta, st.eta_d), cv.modal_state_msg(t, st.eta, st.eta_d, modes[0])),
            (raw.tip_pose(ns, e[5], st.tip_twist_rad), cv.tip_pose_msg(t, span, e[5], st.tip_twist_rad)),
            (raw.root_loads(ns, st.root_shear_n, e[6], e[7]), cv.root_loads_msg(t, st.root_shear_n, e[6], e[7])),
            (raw.tip_imu(ns, acc, rate, st.tip_twist_rad, 0.01, abs(e[8])),
             cv.tip_imu_msg(t, acc, rate, st.tip_twist_rad, 0.01, abs(e[8]))),
            (raw.applied_inputs(ns, 30.0, e[9], f[0], f[1], f[2], e[10], e[11]),
             cv.applied_inputs_msg(t, 30.0, e[9], f[0], f[1], f[2], e[10], e[11])),
            (raw.clock(ns), cv.clock_msg(t))]
        for j, ((ours, msg), entry) in enumerate(zip(pairs, cv.StateBytes.ENTRIES)):
            theirs = bytearray(serialize_message(msg))
            for start, end in raw.templates[entry].padding:    # rclpy leaves stale memory in the padding
                assert ours[start:end] == bytes(end - start)
                theirs[start:end] = bytes(end - start)
            assert ours == bytes(theirs), f"tick {k}, message {j} ({type(msg).__name__})"
