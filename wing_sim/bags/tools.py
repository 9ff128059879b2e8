"""Recorded wing runs (rosbag2 bags, MCAP or sqlite3 storage) as plain data: summary, tables, CSV,
rerun recordings, LCO analysis, and recovery of a bag whose recorder was killed.

Reading uses `rosbags` (no rclpy node, no ROS install needed beyond the message packages that
wing_sim_msgs_py.conversions imports); every message layout is read with the contract's `*_from_msg`
conversions, so the columns here are the contract's plain-data fields (SI units in the names).
Topics are matched to the contract by name: `/<ns>/<node>/tip_state` is `~/tip_state` for any
node name and namespace; `/diagnostics` and `/clock` are absolute.

Recovery (`recover_bag`): a SIGKILLed recorder leaves an MCAP file without summary and footer and no
metadata.yaml. Every complete chunk in it is readable record by record; `recover_bag` streams
through them with the `mcap` package's StreamReader, stops at the first truncated record, and
writes the messages into a new, complete bag (the damaged one is left untouched).
"""
from __future__ import annotations

import csv
import struct
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from wing_sim_msgs_py import topics

__all__ = [
    "TopicSummary", "BagSummary", "summarize", "endpoint_for", "read_messages", "topic_table",
    "write_csv", "TipHistory", "tip_history", "analyze_lco", "to_rrd", "RecoveryReport", "recover_bag",
    "bag_custom_data", "find_topic",
]


# ----------------------------------------------------------------------------- opening and matching

def _bag_dir(path) -> Path:
    path = Path(path)
    if path.is_file() and path.suffix in (".mcap", ".db3"):
        path = path.parent
    if not path.exists():
        raise ValueError(f"bag: {path} does not exist")
    if not (path / "metadata.yaml").is_file():
        hint = " (an interrupted recording? try `wing-sim bag recover`)" if any(path.glob("*.mcap")) else ""
        raise ValueError(f"bag: {path} has no metadata.yaml{hint}")
    return path


@contextmanager
def _reader(path: Path):
    """rosbags' Reader on a bag directory; a file it cannot read (a recorder killed before it closed
    the MCAP file, a truncated copy) becomes one ValueError that points to `wing-sim bag recover`."""
    from rosbags.rosbag2 import Reader
    from rosbags.rosbag2.errors import ReaderError

    try:
        with Reader(path) as reader:
            yield reader
    except ReaderError as exc:
        raise ValueError(f"bag: {path} cannot be read ({exc}); if its recording was interrupted, "
                         f"`wing-sim bag recover {path}` rebuilds a complete bag from what it holds") from None


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def endpoint_for(topic: str, msgtype: str | None = None) -> topics.Endpoint | None:
    """The contract endpoint a recorded topic name is (None if it is not a wing topic)."""
    for endpoint in topics.RECORDED_TOPICS:
        if endpoint.name.startswith("~/"):
            match = topic.endswith("/" + endpoint.name[2:])
        else:
            match = topic == endpoint.name
        if match and (msgtype is None or msgtype == endpoint.type):
            return endpoint
    return None


def find_topic(bag, endpoint: topics.Endpoint) -> str | None:
    """Name of the bag's topic that is `endpoint` (first match), or None."""
    for t in summarize(bag).topics:
        if endpoint_for(t.name, t.type) is endpoint:
            return t.name
    return None


def bag_custom_data(bag) -> dict:
    """custom_data of metadata.yaml (the recorder stores its topic list, drops and the node's
    parameters there); {} if none."""
    import yaml

    meta = yaml.safe_load((_bag_dir(bag) / "metadata.yaml").read_text())
    return dict(meta.get("rosbag2_bagfile_information", {}).get("custom_data") or {})


# ----------------------------------------------------------------------------- summary

@dataclass(frozen=True)
class TopicSummary:
    """One topic of a bag: name, type, message count, first/last bag time (ns), mean rate (Hz)."""

    name: str
    type: str
    count: int
    first_ns: int | None
    last_ns: int | None

    @property
    def rate_hz(self) -> float | None:
        if self.count < 2 or self.last_ns == self.first_ns:
            return None
        return (self.count - 1) / ((self.last_ns - self.first_ns) * 1e-9)


@dataclass(frozen=True)
class BagSummary:
    """A bag: directory, storage, message count, start (ns since epoch) and duration (s), topics."""

    path: str
    storage: str
    ros_distro: str
    message_count: int
    start_ns: int | None
    duration_s: float
    topics: tuple[TopicSummary, ...]
    custom_data: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"path": self.path, "storage": self.storage, "ros_distro": self.ros_distro,
                "message_count": self.message_count, "start_ns": self.start_ns, "duration_s": self.duration_s,
                "topics": [{"name": t.name, "type": t.type, "count": t.count, "rate_hz": t.rate_hz,
                            "first_ns": t.first_ns, "last_ns": t.last_ns} for t in self.topics],
                "custom_data": self.custom_data}


def summarize(bag) -> BagSummary:
    """Summary of a bag from its index and one pass over the message times (payloads not decoded)."""
    path = _bag_dir(bag)
    with _reader(path) as reader:
        first: dict[str, int] = {}
        last: dict[str, int] = {}
        for conn, t_ns, _ in reader.messages():
            first.setdefault(conn.topic, t_ns)
            last[conn.topic] = t_ns
        per_topic: dict[str, list] = {}
        for conn in reader.connections:
            entry = per_topic.setdefault(conn.topic, [conn.msgtype, 0])
            entry[1] += conn.msgcount
        storage = "mcap" if any(path.glob("*.mcap")) else "sqlite3"
        count = reader.message_count
        start = reader.start_time if count else None
        duration = (reader.end_time - reader.start_time) * 1e-9 if count else 0.0
        distro = reader.ros_distro or ""
    summaries = tuple(TopicSummary(name, msgtype, n, first.get(name), last.get(name))
                      for name, (msgtype, n) in per_topic.items())
    return BagSummary(str(path), storage, distro, count, start, duration, summaries, bag_custom_data(path))


# ----------------------------------------------------------------------------- messages as plain data

def read_messages(bag, topic_names: Iterable[str] | None = None) -> Iterator[tuple[str, str, int, object]]:
    """(topic, type, bag time ns, message) in bag-time order, deserialized by rosbags (Jazzy types)."""
    store = _typestore()
    wanted = None if topic_names is None else set(topic_names)
    with _reader(_bag_dir(bag)) as reader:
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if wanted is not None and not conns and wanted:
            known = sorted({c.topic for c in reader.connections})
            raise ValueError(f"topic: none of {sorted(wanted)} is in the bag (topics: {known})")
        for conn, t_ns, raw in reader.messages(connections=conns):
            yield conn.topic, conn.msgtype, t_ns, store.deserialize_cdr(raw, conn.msgtype)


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


# ----------------------------------------------------------------------------- tip history and LCO

@dataclass(frozen=True)
class TipHistory:
    """Tip state samples of a recorded run, by header stamp (simulated time, s): deflection (m),
    twist (rad) and their rates; `resampled` says whether gaps were filled by linear interpolation
    onto the median step (the LCO analysis needs uniform samples)."""

    topic: str
    time_s: np.ndarray
    tip_deflection_m: np.ndarray
    tip_twist_rad: np.ndarray
    tip_deflection_rate_mps: np.ndarray
    tip_twist_rate_rad_s: np.ndarray
    resampled: bool = False
    missing_samples: int = 0


def tip_history(bag, topic: str | None = None, uniform: bool = False) -> TipHistory:
    """The ~/tip_state samples of a bag (the last run if the stamps restart, e.g. after ~/reset).

    uniform: resample onto a uniform grid (median step) when samples are missing.
    """
    from wing_sim_msgs_py import conversions as cv

    topic = topic or find_topic(bag, topics.TIP_STATE)
    if topic is None:
        raise ValueError("bag: no ~/tip_state topic in the bag")
    rows = [cv.tip_state_from_msg(msg) for _, _, _, msg in read_messages(bag, [topic])]
    if not rows:
        raise ValueError(f"bag: {topic} has no messages")
    data = np.array([[r.time_s, r.tip_deflection_m, r.tip_twist_rad, r.tip_deflection_rate_mps,
                      r.tip_twist_rate_rad_s] for r in rows])
    restarts = np.flatnonzero(np.diff(data[:, 0]) <= 0)
    if restarts.size:
        data = data[restarts[-1] + 1:]
    missing, resampled = 0, False
    if uniform and data.shape[0] > 2:
        dt = float(np.median(np.diff(data[:, 0])))
        span = data[-1, 0] - data[0, 0]
        n = int(round(span / dt)) + 1
        missing = n - data.shape[0]
        steps = np.diff(data[:, 0])
        if missing > 0 or np.ptp(steps) > 1e-6 * dt:
            grid = data[0, 0] + dt * np.arange(n)
            data = np.column_stack([grid] + [np.interp(grid, data[:, 0], data[:, j]) for j in range(1, 5)])
            resampled = True
    return TipHistory(topic, *data.T, resampled=resampled, missing_samples=max(missing, 0))


def _model_valid(bag) -> bool:
    """False if the last /diagnostics status of the bag says model_valid is false (else True)."""
    from wing_sim_msgs_py import conversions as cv

    name = find_topic(bag, topics.DIAGNOSTICS)
    if name is None:
        return True
    last = None
    for _, _, _, msg in read_messages(bag, [name]):
        for rec in cv.diagnostics_from_msg(msg):
            if "model_valid" in rec.values:
                last = rec.values["model_valid"]
    return last is None or str(last).lower() != "false"


def analyze_lco(bag, topic: str | None = None, window_fraction: float = 0.25, interpolate: bool = False) -> dict:
    """LCO analysis of the recorded tip deflection and twist, with the definitions and keys of
    `wing-sim simulate --json` (wing_sim.analysis.lco.lco_summary: settled final
    window, amplitude = half peak-to-peak, dominant FFT frequency, Poincare periodicity), plus
    "final_time_s", "topic", "samples", "resampled", "missing_samples", "valid" (last diagnostics),
    and "spectrum": {"frequency_hz", "tip_deflection_m", "tip_twist_rad"} of the window (arrays).

    A record with missing ticks (gaps in the stamps) is refused with their count unless
    `interpolate` is true (they are then filled by linear interpolation and counted in
    "missing_samples"): interpolated samples are not measurements and raise the spectrum's floor.
    """
    from wing_sim.analysis.lco import final_window, lco_summary, spectrum

    hist = tip_history(bag, topic, uniform=True)
    if hist.missing_samples and not interpolate:
        from wing_sim.bags.losses import stamp_gaps

        gaps = stamp_gaps(tip_history(bag, topic).time_s)
        raise ValueError(f"bag: {hist.topic} lacks {hist.missing_samples} samples in {gaps.gaps} gaps (longest "
                         f"{gaps.longest_s * 1e3:.0f} ms); --interpolate fills them by linear interpolation")
    if hist.time_s.size < 16:
        raise ValueError(f"bag: {hist.topic} has {hist.time_s.size} samples; the LCO analysis needs >= 16")
    valid = _model_valid(bag)
    result = lco_summary(hist.time_s, hist.tip_deflection_m, hist.tip_twist_rad, valid, window_fraction)
    win = final_window(hist.time_s, window_fraction, 10.0)
    spec_d = spectrum(hist.time_s[win], hist.tip_deflection_m[win])
    spec_t = spectrum(hist.time_s[win], hist.tip_twist_rad[win])
    result["gust_response"] = gust_response(bag, hist)
    result.update({"final_time_s": float(hist.time_s[-1]), "topic": hist.topic, "samples": int(hist.time_s.size),
                   "resampled": hist.resampled, "missing_samples": hist.missing_samples, "valid": valid,
                   "spectrum": {"frequency_hz": spec_d.frequency_hz, "tip_deflection_m": spec_d.amplitude,
                                "tip_twist_rad": spec_t.amplitude}})
    return result


def gust_response(bag, hist: TipHistory) -> dict:
    """Gust-response figures of a recorded run over its whole (last) record: peaks {max, t_max_s, min,
    t_min_s} and RMS of tip deflection (m), tip twist (rad) and root bending moment (N m, ~/root_loads),
    and of the applied vertical gust velocity (m/s, ~/applied_inputs' gust_velocity; None when absent)."""
    from wing_sim.analysis.gust_response import series_peaks
    from wing_sim_msgs_py import conversions as cv

    series = {"tip_deflection_m": (hist.time_s, hist.tip_deflection_m), "tip_twist_rad": (hist.time_s, hist.tip_twist_rad)}
    for endpoint, name, read in ((topics.ROOT_LOADS, "root_bending_moment_nm",
                                  lambda m: (lambda r: (r.time_s, r.root_bending_moment_nm))(cv.root_loads_from_msg(m))),
                                 (topics.APPLIED_INPUTS, "gust_velocity_mps",
                                  lambda m: (lambda r: (r.time_s, r.gust_mps))(cv.applied_inputs_from_msg(m)))):
        topic = find_topic(bag, endpoint)
        rows = np.array([read(msg) for _, _, _, msg in read_messages(bag, [topic])]) if topic else np.zeros((0, 2))
        rows = rows[rows[:, 0] >= hist.time_s[0]] if rows.size else rows  # the last run, as the tip history
        series[name] = (rows[:, 0], rows[:, 1]) if rows.shape[0] else None
    return {"peaks": {k: None if v is None else series_peaks(*v) for k, v in series.items()},
            "rms": {k: None if v is None else float(np.sqrt(np.mean(v[1] ** 2))) for k, v in series.items()}}


# ----------------------------------------------------------------------------- rerun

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
    `sim_time` = header stamps). The 3D wing comes from ~/modal_state and the wing geometry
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
            kwargs.update(airspeed_mps=inputs.airspeed_mps, flap_rad=inputs.flap_rad)
        if topics.ROOT_LOADS in group:
            loads = cv.root_loads_from_msg(group[topics.ROOT_LOADS])
            kwargs.update(root_shear_n=loads.root_shear_n, root_bending_moment_nm=loads.root_bending_moment_nm,
                          root_torsion_nm=loads.root_torsion_nm)
        stream.log_state(t, tip.tip_deflection_m, tip.tip_twist_rad, eta, **kwargs)
    for rest in diag_iter if next_diag is None else [next_diag, *diag_iter]:
        stream.log_diagnostics(rest.time_s, rest.values)
    stream.close()
    return Path(output)


# ----------------------------------------------------------------------------- recovery

@dataclass(frozen=True)
class RecoveryReport:
    """What recover_bag found: messages per topic recovered, bytes of the damaged file that were
    read as complete records, its size, and why reading stopped (None: the file was complete)."""

    source: str
    output: str
    messages: dict
    bytes_recovered: int
    file_size: int
    stopped_by: str | None

    @property
    def total(self) -> int:
        return sum(self.messages.values())

    def to_dict(self) -> dict:
        return {"source": self.source, "output": self.output, "messages": self.messages, "total": self.total,
                "bytes_recovered": self.bytes_recovered, "file_size": self.file_size, "stopped_by": self.stopped_by}


_MCAP_MAGIC = b"\x89MCAP0\r\n"


class _CountingFile:
    """Read-only file wrapper that knows how far the last completely parsed record reached."""

    def __init__(self, fh):
        self._fh = fh
        self.pos = 0

    def read(self, n=-1):
        data = self._fh.read(n)
        self.pos += len(data)
        return data


def recover_bag(path, output=None) -> RecoveryReport:
    """Rebuild a complete bag (MCAP, metadata.yaml) from the readable records of an MCAP file
    whose writer died (no summary, no footer, maybe a truncated last chunk).

    path: the bag directory or the .mcap file; output: the new bag directory (must not exist;
    default `<bag>_recovered` next to it). Message order, times, topics, types and QoS are kept.
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.metadata import parse_qos

    src = Path(path)
    if src.is_dir():
        files = sorted(src.glob("*.mcap"))
        if not files:
            raise ValueError(f"bag: no .mcap file in {src}")
        src_file, bag_dir = files[0], src
    else:
        src_file, bag_dir = src, src.parent
    out = Path(output) if output is not None else bag_dir.with_name(bag_dir.name + "_recovered")
    if out.exists():
        raise ValueError(f"output: {out} exists already")
    with src_file.open("rb") as fh:
        if fh.read(len(_MCAP_MAGIC)) != _MCAP_MAGIC:
            raise ValueError(f"bag: {src_file} is not an MCAP file (it does not start with the MCAP magic); "
                             "nothing to recover")
    store = _typestore()
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    conns: dict[int, object] = {}
    counts: dict[str, int] = {}
    stopped_by = None
    good = 0
    with src_file.open("rb") as fh, Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        counted = _CountingFile(fh)
        reader = StreamReader(counted, skip_magic=False)
        try:
            for record in reader.records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    conn = conns.get(record.channel_id)
                    if conn is None:
                        ch = channels[record.channel_id]
                        msgtype = schemas[ch.schema_id].name
                        qos = parse_qos(ch.metadata.get("offered_qos_profiles", "")) if ch.metadata else []
                        conn = conns[record.channel_id] = writer.add_connection(
                            ch.topic, msgtype, typestore=store, serialization_format=ch.message_encoding,
                            offered_qos_profiles=qos)
                        counts[ch.topic] = 0
                    writer.write(conn, record.log_time, record.data)
                    counts[channels[record.channel_id].topic] += 1
                good = counted.pos
        except (McapError, EOFError, ValueError, KeyError, OSError, struct.error) as exc:  # struct: a record cut short
            stopped_by = f"{type(exc).__name__}: {exc}"
        writer.set_custom_data("wing_sim.recovered_from", str(src_file))
    if not counts:
        import shutil

        shutil.rmtree(out, ignore_errors=True)
        raise ValueError(f"bag: no complete message in {src_file}; nothing recovered"
                         + (f" (reading stopped at: {stopped_by})" if stopped_by else ""))
    return RecoveryReport(str(src_file), str(out), counts, good, src_file.stat().st_size, stopped_by)
