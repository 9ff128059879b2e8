"""Reading a recorded wing run (rosbag2 bag, MCAP or sqlite3 storage) with `rosbags` (no rclpy):
opening a bag directory, matching its topics to the contract, its summary and custom data, and its
messages deserialized in bag-time order.

Topics are matched to the contract by name: `/<ns>/<node>/tip_state` is `~/tip_state` for any
node name and namespace; `/diagnostics` and `/clock` are absolute.
"""
from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from wing_sim_msgs_py import topics

__all__ = ["TopicSummary", "BagSummary", "summarize", "endpoint_for", "find_topic", "read_messages",
           "bag_custom_data", "typestore"]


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


def typestore():
    """rosbags' type store of ROS 2 Jazzy (the message definitions every bag is read with)."""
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


def read_messages(bag, topic_names: Iterable[str] | None = None) -> Iterator[tuple[str, str, int, object]]:
    """(topic, type, bag time ns, message) in bag-time order, deserialized by rosbags (Jazzy types)."""
    store = typestore()
    wanted = None if topic_names is None else set(topic_names)
    with _reader(_bag_dir(bag)) as reader:
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if wanted is not None and not conns and wanted:
            known = sorted({c.topic for c in reader.connections})
            raise ValueError(f"topic: none of {sorted(wanted)} is in the bag (topics: {known})")
        for conn, t_ns, raw in reader.messages(connections=conns):
            yield conn.topic, conn.msgtype, t_ns, store.deserialize_cdr(raw, conn.msgtype)
