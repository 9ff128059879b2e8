"""A recorded wing topic as a table of plain values (the contract's field names, SI units): rows per
message, (columns, rows) per topic, and one CSV file per topic. Every message layout is read with the
contract's `*_from_msg` conversions."""
from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import asdict, fields
from pathlib import Path

import numpy as np

from wing_sim.bags.reading import endpoint_for, read_messages, summarize
from wing_sim_msgs_py import topics

__all__ = ["plain_rows", "topic_table", "write_csv"]


def _expand(prefix: str, values, names: Sequence[str] | None = None) -> dict:
    values = np.atleast_1d(np.asarray(values, dtype=float))
    labels = names if names is not None else [str(k) for k in range(1, values.size + 1)]
    return {f"{prefix}_{label}": float(v) for label, v in zip(labels, values)}


def _flatten_dataclass(record) -> dict:
    row: dict = {}
    for f in fields(record):
        value = getattr(record, f.name)
        if isinstance(value, np.ndarray) or isinstance(value, (list, tuple)):
            row.update(_expand(f.name, value))
        elif isinstance(value, dict):
            continue
        else:
            row[f.name] = value
    return row


def plain_rows(endpoint: topics.Endpoint, msg) -> list[dict]:
    """One message of a wing topic as rows of plain values (the contract's field names; SI units).

    One row per message, except /diagnostics (one row per status, its numeric values as columns).
    """
    from wing_sim_msgs_py import conversions as cv

    if endpoint is topics.TIP_STATE:
        return [asdict(cv.tip_state_from_msg(msg))]
    if endpoint is topics.MODAL_STATE:
        m = cv.modal_state_from_msg(msg)
        names = topics.modal_joint_names(m.n_bending, m.eta.size - m.n_bending)
        row = {"time_s": m.time_s}
        for k, name in enumerate(names):
            unit, rate = ("m", "mps") if k < m.n_bending else ("rad", "rad_s")
            row[f"{name}_{unit}"] = float(m.eta[k])
            row[f"{name}_rate_{rate}"] = float(m.eta_d[k])
        return [row]
    if endpoint is topics.TIP_POSE:
        return [asdict(cv.tip_pose_from_msg(msg))]
    if endpoint is topics.ROOT_LOADS:
        return [asdict(cv.root_loads_from_msg(msg))]
    if endpoint is topics.WING_SHAPE:
        return [_flatten_dataclass(cv.wing_shape_from_msg(msg))]
    if endpoint is topics.APPLIED_INPUTS:
        return [_flatten_dataclass(cv.applied_inputs_from_msg(msg))]
    if endpoint is topics.DIAGNOSTICS:
        rows = []
        for rec in cv.diagnostics_from_msg(msg):
            row = {"time_s": rec.time_s, "name": rec.name, "level": rec.level, "message": rec.message}
            row.update(rec.values)
            rows.append(row)
        return rows
    if endpoint is topics.CLOCK:
        return [{"time_s": cv.clock_from_msg(msg)}]
    if endpoint is topics.AIRSPEED:
        return [{"airspeed_mps": cv.airspeed_from_msg(msg)}]
    if endpoint is topics.CONTROL_SURFACES:
        return [_expand("flap_command_rad", cv.control_surfaces_from_msg(msg))]
    raise ValueError(f"topic: no plain-data layout for {endpoint.name}")


def topic_table(bag, topic: str) -> tuple[list[str], list[dict]]:
    """(columns, rows) of one wing topic: `bag_time_ns` then the plain fields of plain_rows."""
    summary = {t.name: t for t in summarize(bag).topics}
    if topic not in summary:
        raise ValueError(f"topic: {topic!r} is not in the bag (topics: {sorted(summary)})")
    endpoint = endpoint_for(topic, summary[topic].type)
    if endpoint is None:
        raise ValueError(f"topic: {topic!r} ({summary[topic].type}) is not a wing_sim topic")
    columns: dict[str, None] = {"bag_time_ns": None}
    rows = []
    for _, _, t_ns, msg in read_messages(bag, [topic]):
        for row in plain_rows(endpoint, msg):
            row = {"bag_time_ns": t_ns, **row}
            columns.update(dict.fromkeys(row))
            rows.append(row)
    return list(columns), rows


def write_csv(bag, out_dir, topic_names: Sequence[str] | None = None) -> list[Path]:
    """One CSV per wing topic (file named after the topic, e.g. wing_sim__tip_state.csv) in out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = list(topic_names) if topic_names else [t.name for t in summarize(bag).topics
                                                    if endpoint_for(t.name, t.type) is not None]
    written = []
    for name in names:
        columns, rows = topic_table(bag, name)
        path = out / (name.strip("/").replace("/", "__") + ".csv")
        with path.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=columns, restval="")
            writer.writeheader()
            writer.writerows(rows)
        written.append(path)
    return written
