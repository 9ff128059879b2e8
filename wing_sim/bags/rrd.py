"""A recorded wing run as a rerun .rrd recording with the live stream's layout (rerun is imported only
when converting)."""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from wing_sim.bags.reading import bag_custom_data, endpoint_for, read_messages, summarize
from wing_sim_msgs_py import topics

__all__ = ["to_rrd"]


def _wing_from_bag(bag, wing, modal_names: Sequence[str]):
    """(wing, P, Q) for drawing: `wing` (name/path/object) or the recorded node parameter; None if unknown."""
    from wing_sim.wing import load_wing

    p = sum(1 for n in modal_names if n.startswith("bending_"))
    q = sum(1 for n in modal_names if n.startswith("torsion_"))
    if wing is None:
        wing = bag_custom_data(bag).get("wing_sim.param.wing")
    if wing is None or p == 0 or q == 0:
        return None, p or None, q or None
    return (load_wing(wing) if isinstance(wing, (str, Path)) else wing), p, q


def to_rrd(bag, output, wing=None, exaggeration: float = 1.0, wing_rate_hz: float = 30.0,
           application_id: str = "wing_sim", recording_id: str | None = None) -> Path:
    """Convert a recorded run to a rerun .rrd with the live stream's layout (rerun_stream, on
    `sim_time` = header stamps; the gust velocity from ~/applied_inputs, the bag holds neither its
    turbulence part nor the Kuessner states). The 3D wing comes from ~/modal_state and the wing geometry
    (`wing`: preset name, YAML path or Wing; default: the node's `wing` parameter if the recorder
    stored it), else from the ~/wing_shape markers (elastic axis, untwisted planform)."""
    from wing_sim.viz.rerun_stream import WingStream
    from wing_sim_msgs_py import conversions as cv

    summary = summarize(bag)
    by_endpoint = {}
    for t in summary.topics:
        endpoint = endpoint_for(t.name, t.type)
        if endpoint is not None:
            by_endpoint.setdefault(endpoint, t.name)
    if topics.TIP_STATE not in by_endpoint:
        raise ValueError("bag: no ~/tip_state topic to convert")
    name_of = {v: k for k, v in by_endpoint.items()}
    # join the state messages of one tick on their shared stamp (ns)
    ticks: dict[int, dict] = {}
    shapes, diags = [], []
    modal_names: list[str] = []
    for topic, _, _, msg in read_messages(bag, list(by_endpoint.values())):
        endpoint = name_of[topic]
        if endpoint in (topics.TIP_STATE, topics.MODAL_STATE, topics.APPLIED_INPUTS, topics.ROOT_LOADS):
            key = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            ticks.setdefault(key, {})[endpoint] = msg
            if endpoint is topics.MODAL_STATE and not modal_names:
                modal_names = list(msg.name)
        elif endpoint is topics.WING_SHAPE:
            shapes.append(cv.wing_shape_from_msg(msg))
        elif endpoint is topics.DIAGNOSTICS:
            diags.extend(cv.diagnostics_from_msg(msg))
    model, p, q = _wing_from_bag(bag, wing, modal_names)
    geometry = None
    if model is not None:
        from wing_sim.viz.geometry import WingGeometry

        geometry = WingGeometry.from_model(model, p, q)
    stream = WingStream(f"save:{output}", geometry, n_bending=p, application_id=application_id,
                        recording_id=recording_id, wing_rate_hz=wing_rate_hz, exaggeration=exaggeration)
    if geometry is None and model is not None:
        stream.semi_chord_m, stream.elastic_axis_a = model.semi_chord_m, model.elastic_axis_a
    shape_iter = iter(shapes if geometry is None else ())
    next_shape = next(shape_iter, None)
    diag_iter = iter(sorted(diags, key=lambda d: d.time_s))
    next_diag = next(diag_iter, None)
    for key in sorted(ticks):
        group = ticks[key]
        tip_msg = group.get(topics.TIP_STATE)
        if tip_msg is None:
            continue
        tip = cv.tip_state_from_msg(tip_msg)
        t = tip.time_s
        while next_diag is not None and next_diag.time_s <= t:
            stream.log_diagnostics(next_diag.time_s, next_diag.values)
            next_diag = next(diag_iter, None)
        while next_shape is not None and next_shape.time_s <= t:
            stream.log_shape(next_shape.time_s, next_shape.s_m, next_shape.v_m)
            next_shape = next(shape_iter, None)
        eta = None
        if topics.MODAL_STATE in group:
            eta = cv.modal_state_from_msg(group[topics.MODAL_STATE]).eta
        kwargs = {}
        if topics.APPLIED_INPUTS in group:
            inputs = cv.applied_inputs_from_msg(group[topics.APPLIED_INPUTS])
            kwargs.update(airspeed_mps=inputs.airspeed_mps, flap_rad=inputs.flap_rad, gust_mps=inputs.gust_mps)
        if topics.ROOT_LOADS in group:
            loads = cv.root_loads_from_msg(group[topics.ROOT_LOADS])
            kwargs.update(root_shear_n=loads.root_shear_n, root_bending_moment_nm=loads.root_bending_moment_nm,
                          root_torsion_nm=loads.root_torsion_nm)
        stream.log_state(t, tip.tip_deflection_m, tip.tip_twist_rad, eta, **kwargs)
    for rest in diag_iter if next_diag is None else [next_diag, *diag_iter]:
        stream.log_diagnostics(rest.time_s, rest.values)
    stream.close()
    return Path(output)
