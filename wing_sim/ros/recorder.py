"""wing_sim_recorder: record the wing topics into a rosbag2 bag (MCAP storage, metadata.yaml).

`ros2 bag` is not installable here, so this node does its job for the wing topics: it subscribes to
them with raw (serialized) subscriptions, so the CDR payloads go into the bag exactly as the
publisher's rmw serialized them (no re-serialization), and writes them with the `rosbags` library
(rosbag2 format version 9, MCAP storage). The result opens with `ros2 bag info/play`, rosbags and the
`mcap` package.

Data path and its bounds:
- executor thread: intake passes -> bounded queue (`queue_size` messages; when full a message is
  dropped and counted, never buffered without bound). Whenever the executor hands a message over,
  the pass takes every message every subscription already holds (`take_message` until empty) and
  queues them as one batch; while messages flow the passes are BATCH_S apart and take the messages
  themselves, with an executor round (services, the parameter probe's answer) only every
  EXECUTOR_WHILE_FLOWING_S. The executor's per-wake-up cost, not the file, limited the intake
  before (docs/recording.md);
- losses upstream of the queue (in DDS) are counted per topic from the publication sequence numbers
  of the message info (wing_sim.bags.losses.SequenceLosses) and written to custom_data
  (`wing_sim.lost_messages.<topic>`, total `wing_sim.lost_messages`) and the exit line;
- progress: every 20 ms the recorder publishes on the wing node's ~/recorder_progress the simulated
  time up to which every per-tick topic it records is written to the bag; a node running as fast as
  possible keeps within a window of it (wing_sim.realtime.backpressure), so nothing is lost there;
- writer thread: queue -> rosbags `Writer`; the open MCAP chunk is closed and flushed to the file at
  least every `chunk_interval_s` seconds (and whenever it reaches 1 MiB), so a SIGKILL loses at most
  the last interval plus what was still queued. `wing-sim bag recover` rebuilds a complete bag from
  what such a file holds (wing_sim.bags.tools.recover_bag).
- SIGINT/SIGTERM: stop spinning, take every message already delivered to the subscriptions, write
  the queue out, close the bag (MCAP summary + footer) and write metadata.yaml, exit 0.
- a write that fails (disk full, I/O error): the recording stops at once, the writer tries to close
  the bag (summary, metadata.yaml) and, when that fails too, leaves the file as written (every
  flushed chunk complete: `wing-sim bag recover` reads it); the process exits 1 with one line. An
  output path that cannot be created (missing or unwritable parent, a file as parent): exit 2.

Message timestamps (bag/log time) are the rmw reception times (system clock, ns since the epoch), as
`ros2 bag record` stores them; with `use_sim_time` they are the simulated time of the latest /clock
received before the message (from the /clock messages recorded, else from rclpy's sim clock).
"""
from __future__ import annotations

import argparse
import queue
import signal
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

from wing_sim import package_version
from wing_sim.bags.losses import BEFORE_FIRST_KEY_PREFIX, LOSS_KEY_PREFIX, SequenceLosses, header_stamp_ns
from wing_sim.realtime.parameters import RECORDED_PARAMETERS
from wing_sim_msgs_py import topics

__all__ = ["TopicSpec", "resolve_topics", "BagWriter", "WriterStats", "record", "main"]

DEFAULT_QUEUE_SIZE = 20_000
DEFAULT_CHUNK_INTERVAL_S = 0.5
_RECORDER_NODE_NAME = "wing_sim_recorder"


@dataclass(frozen=True)
class TopicSpec:
    """A topic to record: fully-qualified name, ROS type string, the wing_sim endpoint it is."""

    name: str
    type: str
    endpoint: topics.Endpoint


def resolve_topics(requested: Sequence[str] | None = None, node_name: str = topics.NODE_NAME,
                   namespace: str = "/") -> list[TopicSpec]:
    """The wing topics to record, fully qualified against the wing node's name and namespace.

    `requested` entries may be the contract's names (`~/tip_state`, `/diagnostics`), bare names
    (`tip_state`, `diagnostics`) or fully-qualified names (`/wing_sim/tip_state`); None or empty means
    every topic of `topics.RECORDED_TOPICS` (commands, states, shape, /diagnostics, /clock).
    Raises ValueError naming an entry that is not a wing topic.
    """
    by_key: dict[str, topics.Endpoint] = {}
    for endpoint in topics.RECORDED_TOPICS:
        full = topics.fully_qualified(endpoint.name, node_name, namespace)
        for key in (endpoint.name, full, endpoint.name.removeprefix("~/").lstrip("/")):
            by_key.setdefault(key, endpoint)
    chosen = list(topics.RECORDED_TOPICS) if not requested else []
    for name in requested or ():
        try:
            endpoint = by_key[name]
        except KeyError:
            known = ", ".join(e.name.removeprefix("~/").lstrip("/") for e in topics.RECORDED_TOPICS)
            raise ValueError(f"topics: {name!r} is not a wing_sim topic (known: {known})") from None
        if endpoint not in chosen:
            chosen.append(endpoint)
    return [TopicSpec(topics.fully_qualified(e.name, node_name, namespace), e.type, e) for e in chosen]


# ----------------------------------------------------------------------------- the bag writer (no ROS)

@dataclass
class WriterStats:
    """What a BagWriter did: messages written per topic, messages dropped because the queue was full,
    chunks flushed to the file; `lost`: messages per topic that never reached the recorder (sequence
    gaps, filled in by `record`)."""

    written: dict = field(default_factory=dict)
    dropped: int = 0
    flushes: int = 0
    lost: dict = field(default_factory=dict)    # per topic, lost upstream of the recorder (set by `record`)

    @property
    def total(self) -> int:
        return sum(self.written.values())


class BagWriter:
    """Thread-backed rosbag2 (MCAP, version 9) writer fed through a bounded queue.

    `add_topic(name, type, qos)` then `put(name, t_ns, cdr_bytes)` from any thread (non-blocking; False
    and a drop count when the queue is full); `close()` writes everything queued, closes the bag
    (summary, footer, metadata.yaml) and returns WriterStats. The path must not exist.
    """

    _STOP = object()

    def __init__(self, path, queue_size: int = DEFAULT_QUEUE_SIZE,
                 chunk_interval_s: float = DEFAULT_CHUNK_INTERVAL_S, custom_data: dict | None = None,
                 progress_topics: Sequence[str] = ()):
        from rosbags.rosbag2 import StoragePlugin, Writer

        if queue_size < 1:
            raise ValueError(f"queue_size must be >= 1, got {queue_size}")
        if not chunk_interval_s > 0:
            raise ValueError(f"chunk_interval_s must be > 0 s, got {chunk_interval_s}")
        self.path = Path(path)
        if self.path.exists():
            raise ValueError(f"output: {self.path} exists already (a bag is never overwritten)")
        self.chunk_interval_s = float(chunk_interval_s)
        self.stats = WriterStats()
        self._queue: queue.Queue = queue.Queue()   # unbounded: the bound is _capacity messages (put_batch)
        self._capacity = int(queue_size)
        self._queued = 0                            # messages queued, not yet taken by the writer thread
        self._room_lock = threading.Lock()
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        for key, value in (custom_data or {}).items():
            self._writer.set_custom_data(str(key), str(value))
        try:
            self._writer.open()
        except OSError as exc:     # missing or read-only parent, a file as parent, disk full
            raise ValueError(f"output: cannot create the bag {self.path}: {exc.strerror or exc}") from None
        self.closed_cleanly = False   # after close(): the summary and metadata.yaml were written
        self._connections: dict[str, object] = {}
        self._progress_topics = frozenset(progress_topics)
        self._written_stamp_ns: dict[str, int] = {}
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="bag-writer", daemon=True)
        self._thread.start()

    @property
    def failed(self) -> BaseException | None:
        """The error that stopped the writer thread (None while it writes)."""
        return self._error

    def _put_control(self, item) -> None:
        """Queue a control item (if the writer thread is alive to take it)."""
        if self._thread.is_alive():
            self._queue.put(item)

    def add_topic(self, name: str, msgtype: str, offered_qos: Sequence = ()) -> None:
        """Declare a topic before its first put (in queue order; `offered_qos`: rosbags Qos list)."""
        self._put_control(("topic", name, msgtype, tuple(offered_qos)))

    def set_custom_data(self, key: str, value: str) -> None:
        """Add a metadata.yaml custom_data entry (in queue order; any thread)."""
        self._put_control(("custom", str(key), str(value)))

    def put(self, name: str, t_ns: int, data: bytes) -> bool:
        """Queue one serialized message; False (and counted as dropped) if the queue is full or the
        writer has failed."""
        return self.put_batch([(name, t_ns, data)]) == 1

    def put_batch(self, messages: Sequence[tuple[str, int, bytes]]) -> int:
        """Queue (name, t_ns, cdr_bytes) messages as one item (one queue operation for a whole intake
        pass); as many as the queue has room for are taken, in order, the rest dropped and counted.
        Returns how many were queued."""
        if self._error is not None:
            self.stats.dropped += len(messages)
            return 0
        with self._room_lock:
            n = max(0, min(len(messages), self._capacity - self._queued))
            self._queued += n
        self.stats.dropped += len(messages) - n
        if n:
            self._queue.put([("msg", *m) for m in messages[:n]])
        return n

    def progress_s(self) -> float | None:
        """Simulated time (s, header stamps) up to which every progress topic seen so far is written;
        None before the first one is written."""
        stamps = list(self._written_stamp_ns.values())
        return min(stamps) * 1e-9 if stamps else None

    def close(self) -> WriterStats:
        """Write out the queue, close the bag and write metadata.yaml; a writer error is raised as
        RuntimeError (one line) after the writer has closed what it could. Never blocks on a dead writer."""
        self._put_control(self._STOP)
        self._thread.join()
        if self._error is not None:
            exc = self._error
            detail = f"{exc.strerror} (errno {exc.errno})" if isinstance(exc, OSError) and exc.strerror else str(exc)
            kept = ("bag closed" if self.closed_cleanly else
                    f"bag left unclosed: `wing-sim bag recover {self.path}` restores the flushed chunks")
            raise RuntimeError(f"writing {self.path} failed: {detail}; {self.stats.total} messages written, "
                               f"{kept}") from exc
        return self.stats

    # -- writer thread
    def _run(self) -> None:
        from rosbags.typesys import Stores, get_typestore

        typestore = get_typestore(Stores.ROS2_JAZZY)
        last_flush = time.monotonic()
        try:
            while True:
                try:
                    item = self._queue.get(timeout=self.chunk_interval_s)
                except queue.Empty:
                    item = None
                if item is self._STOP:
                    break
                if isinstance(item, list):     # a batch of ("msg", name, t_ns, data)
                    with self._room_lock:
                        self._queued -= len(item)
                    for message in item:
                        self._handle(message, typestore)
                elif item is not None:
                    self._handle(item, typestore)
                if time.monotonic() - last_flush >= self.chunk_interval_s:
                    self._flush_chunk()
                    last_flush = time.monotonic()
            self._writer.set_custom_data("wing_sim.dropped_messages", str(self.stats.dropped))
            self._writer.close()
            self.closed_cleanly = True
        except BaseException as exc:  # noqa: BLE001 - reported by close()
            self._error = exc
            try:
                self._writer.close()      # summary + metadata.yaml if the disk still takes them
                self.closed_cleanly = True
            except Exception:  # noqa: BLE001
                try:
                    self._writer.abort()
                except Exception:  # noqa: BLE001
                    pass

    def _handle(self, item, typestore) -> None:
        if item[0] == "custom":
            self._writer.set_custom_data(item[1], item[2])
            return
        if item[0] == "topic":
            _, name, msgtype, qos = item
            if name not in self._connections:
                self._connections[name] = self._writer.add_connection(
                    name, msgtype, typestore=typestore, offered_qos_profiles=list(qos))
                self.stats.written[name] = 0
            return
        _, name, t_ns, data = item
        self._writer.write(self._connections[name], t_ns, data)
        self.stats.written[name] += 1
        if name in self._progress_topics:
            stamp = header_stamp_ns(data)
            if stamp is not None:
                self._written_stamp_ns[name] = stamp

    def _flush_chunk(self) -> None:
        """Close the open MCAP chunk and flush the file, so the data on disk survives a SIGKILL.

        Uses the rosbags 0.11 MCAP storage object (`Writer.storage`: `close_chunk()`, `chunk.bio`,
        `bio`); on another storage layout it does nothing (the 1 MiB chunks still get written).
        """
        storage = self._writer.storage
        chunk = getattr(storage, "chunk", None)
        if chunk is None or not hasattr(storage, "close_chunk") or chunk.bio.tell() == 0:
            return
        storage.close_chunk()
        storage.bio.flush()
        self.stats.flushes += 1


# ----------------------------------------------------------------------------- the ROS node

def _offered_qos(node, topic: str) -> list:
    """QoS profiles the publishers of `topic` offer, as rosbags Qos (what ros2 bag stores)."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    def qtime(duration) -> QosTime:
        sec, nsec = divmod(int(duration.nanoseconds), 1_000_000_000)
        return QosTime(sec, nsec)

    out = []
    for info in node.get_publishers_info_by_topic(topic):
        q = info.qos_profile
        out.append(Qos(QosHistory(int(q.history)), int(q.depth), QosReliability(int(q.reliability)),
                       QosDurability(int(q.durability)), qtime(q.deadline), qtime(q.lifespan),
                       QosLiveliness(int(q.liveliness)), qtime(q.liveliness_lease_duration),
                       bool(q.avoid_ros_namespace_conventions)))
    return out


def record(output, specs: Sequence[TopicSpec], *, queue_size: int = DEFAULT_QUEUE_SIZE,
           chunk_interval_s: float = DEFAULT_CHUNK_INTERVAL_S, use_sim_time: bool = False,
           duration_s: float | None = None, ros_args: Sequence[str] = (), node_name: str = topics.NODE_NAME,
           namespace: str = "/", log=print) -> WriterStats:
    """Record `specs` into a new bag at `output` until SIGINT/SIGTERM (or `duration_s` wall seconds).

    When the first message arrives the wing_sim node (node_name in namespace) is asked for its
    RECORDED_PARAMETERS, stored in custom_data.

    Initialises rclpy with its signal handlers off and installs its own for SIGINT and SIGTERM, so a
    signal ends the recording cleanly: messages already delivered are taken, the queue is written
    out and the bag is closed. Returns the writer's statistics.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions

    from wing_sim.realtime.collector import RealtimeCollector
    from wing_sim_msgs_py import conversions, qos

    if not specs:
        raise ValueError("topics: nothing to record")
    stop = threading.Event()
    counts = _Counts()

    def on_signal(signum, _frame):
        if not stop.is_set():
            counts.at_stop = counts.received
        stop.set()

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    context = rclpy.Context()
    rclpy.init(args=["--ros-args", *ros_args] if ros_args else None, context=context,
               signal_handler_options=SignalHandlerOptions.NO)
    writer = None
    node = None
    collector = RealtimeCollector()
    try:
        clock_name = topics.fully_qualified(topics.CLOCK.name, node_name, namespace)
        clock_from_bag = use_sim_time and any(s.name == clock_name for s in specs)   # times from the /clock it records
        node = rclpy.create_node(_RECORDER_NODE_NAME, context=context,
                                 parameter_overrides=[Parameter("use_sim_time", value=use_sim_time and not clock_from_bag)])
        per_tick = {topics.fully_qualified(e.name, node_name, namespace) for e in topics.PER_TICK_TOPICS}
        writer = BagWriter(output, queue_size=queue_size, chunk_interval_s=chunk_interval_s,
                           custom_data={"wing_sim.ros.recorder": "wing_sim_recorder",
                                        "wing_sim.topics": ",".join(s.name for s in specs)},
                           progress_topics=[s.name for s in specs if s.name in per_tick])
        times = (_BagTimes(clock_name) if clock_from_bag else
                 _BagTimes(None, node.get_clock()) if use_sim_time else _BagTimes(None))
        intake = _Intake(node, writer, times, counts)
        # the topics not published every tick first: simple endpoint discovery announces this
        # participant's subscriptions in the order they are made, over one reliable stream, so by the
        # time a free-running node has matched the per-tick ones (what it waits for) it knows these
        # too and waits for them as well (none of their messages lost before the match)
        for spec in sorted(specs, key=lambda s: s.name in per_tick):
            intake.subscribe(spec, conversions.message_class(spec.type), qos.profile("recording"))
        probe = _ParameterProbe(node, writer, node_name, namespace)
        progress = _ProgressReporter(node, writer, node_name, namespace) if any(s.name in per_tick for s in specs) else None
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        log(f"wing_sim_recorder: recording {len(specs)} topics to {writer.path} "
            f"({', '.join(s.name for s in specs)})")
        end = None if duration_s is None else time.monotonic() + duration_s
        collector.enter()     # no collector pause in the intake (wing_sim.realtime.collector)
        taken, next_round = 0, 0.0
        while not stop.is_set() and writer.failed is None and (end is None or time.monotonic() < end):
            started = time.monotonic()
            if not taken or started >= next_round:    # idle: wait in the executor for the next message
                executor.spin_once(timeout_sec=0.0 if taken else 0.02)
                next_round = started + EXECUTOR_WHILE_FLOWING_S
            taken = intake.drain()
            if counts.received:   # the wing node is up: ask once for its set-up
                probe.poll()
            if progress is not None:
                progress.poll()
            collector.idle(time.monotonic())
            if taken:             # a stream is flowing: let a batch gather (one pass per BATCH_S)
                stop.wait(max(0.0, BATCH_S - (time.monotonic() - started)))
        if counts.at_stop is None:
            counts.at_stop = counts.received
        if writer.failed is None:
            _drain(executor, intake, counts)
        for sub in list(node.subscriptions):
            node.destroy_subscription(sub)
        lost = counts.gaps.lost_by_topic()
        for name, n in lost.items():
            writer.set_custom_data(LOSS_KEY_PREFIX + name, str(n))
        writer.set_custom_data("wing_sim.lost_messages", str(counts.gaps.total_lost))
        for name, n in counts.gaps.before_first_by_topic().items():
            writer.set_custom_data(BEFORE_FIRST_KEY_PREFIX + name, str(n))
        stats = writer.close()
        stats.lost = lost
        writer = None
        where = ", ".join(f"{n} on {name}" for name, n in lost.items() if n)
        log(f"wing_sim_recorder: wrote {stats.total} messages to {output} "
            f"({counts.at_stop} received before the stop request, {counts.gaps.total_lost} lost before the recorder"
            f"{' (' + where + ')' if where else ''}, {stats.dropped} dropped by its full queue, "
            f"{stats.flushes} chunk flushes)")
        return stats
    finally:
        collector.exit()
        if writer is not None:  # an exception on the way: still close what was written
            try:
                writer.close()
            except Exception:  # noqa: BLE001
                pass
        if node is not None:
            node.destroy_node()
        if context.ok():
            rclpy.shutdown(context=context)
        for s, handler in previous.items():
            signal.signal(s, handler)


# RECORDED_PARAMETERS (wing_sim.realtime.parameters): the node parameters stored in the bag's
# custom_data as `wing_sim.param.<name>` (`wing-sim bag rrd` draws the wing from `wing` and the
# modal_state joint counts).


class _ParameterProbe:
    """Asks the wing_sim node once for RECORDED_PARAMETERS (asynchronously) as soon as its parameter
    service is discovered, for up to `patience_s` after the first poll; the answer goes into the
    writer's custom_data. Never blocks the recording."""

    def __init__(self, node, writer: BagWriter, node_name: str, namespace: str, patience_s: float = 10.0):
        from rcl_interfaces.srv import GetParameters

        self._writer = writer
        self._request = GetParameters.Request(names=list(RECORDED_PARAMETERS))
        self._client = node.create_client(GetParameters, topics.fully_qualified("~/get_parameters", node_name, namespace))
        self._patience_s = patience_s
        self._deadline = None
        self.done = False

    def poll(self) -> None:
        if self.done:
            return
        now = time.monotonic()
        self._deadline = self._deadline or now + self._patience_s
        if self._client.service_is_ready():
            self._client.call_async(self._request).add_done_callback(self._store)
            self.done = True
        elif now > self._deadline:
            self.done = True

    def _store(self, future) -> None:
        from rclpy.parameter import parameter_value_to_python

        try:
            values = future.result().values
        except Exception:  # noqa: BLE001 - provenance only; never stop a recording for it
            return
        for name, value in zip(RECORDED_PARAMETERS, values):
            python = parameter_value_to_python(value)
            if python is not None:
                self._writer.set_custom_data(f"wing_sim.param.{name}", str(python))


class _ProgressReporter:
    """Publishes the writer's progress on the wing node's ~/recorder_progress every `period_s` wall
    seconds (wing_sim.realtime.backpressure explains what the node does with it)."""

    def __init__(self, node, writer: BagWriter, node_name: str, namespace: str, period_s: float = 0.02):
        from wing_sim_msgs_py import conversions as cv
        from wing_sim_msgs_py import qos

        self._cv = cv
        self._writer = writer
        self._source = node.get_fully_qualified_name()
        self._pub = node.create_publisher(cv.message_class(topics.RECORDER_PROGRESS.type),
                                          topics.fully_qualified(topics.RECORDER_PROGRESS.name, node_name, namespace),
                                          qos.profile(topics.RECORDER_PROGRESS))
        self._period_s = period_s
        self._next = 0.0

    def poll(self) -> None:
        now = time.monotonic()
        if now >= self._next:
            self._next = now + self._period_s
            self._pub.publish(self._cv.recorder_progress_msg(self._source, self._writer.progress_s()))


@dataclass
class _Counts:
    received: int = 0              # messages taken by the subscriptions so far
    at_stop: int | None = None     # ... when SIGINT/SIGTERM (or the duration) ended the recording
    gaps: SequenceLosses = field(default_factory=SequenceLosses)   # losses upstream, per topic


_MAX_TAKE_PER_PASS = 1000     # messages taken from one subscription per intake pass
EXECUTOR_WHILE_FLOWING_S = 0.02
"""Wall seconds between executor rounds while messages flow (the passes between take the messages
without one: a round builds the wait set of every subscription, service and client; with one every
pass, py-spy found 43 % of the recorder's main-thread samples in the executor in make run, idle
waits included, against 7 % in the passes); while nothing flows every pass is a round that waits
for the next message."""
BATCH_S = 0.005
"""Wall seconds between intake passes while messages flow: each pass takes what every subscription
holds by then (at 1 kHz about 5 ticks of messages), so the executor's per-wake-up cost (building
its wait set: ~100 us of Python) is paid once per pass, not once per message. Far inside the
window the free-running node keeps ahead of the progress reports (wing_sim.realtime.backpressure)."""


class _BagTimes:
    """The bag (log) time of each message: its rmw reception time (system clock, ns), or with
    use_sim_time the simulated time of the latest /clock received before it: taken from the /clock
    messages this recorder records (`clock_topic`), else from the node's ROS clock (`sim_clock`)."""

    def __init__(self, clock_topic: str | None, sim_clock=None):
        self.clock_topic = clock_topic
        self.sim_clock = sim_clock
        self.latest_ns = 0          # the latest /clock seen (0 before the first, as rclpy's clock)

    def stamp(self, batch: list) -> list[tuple[str, int, bytes]]:
        """(name, t_ns, data) of the pass's (name, data, info) messages, in reception order."""
        if self.clock_topic is None:
            if self.sim_clock is None:
                return [(name, info["received_timestamp"], data) for name, data, info in batch]
            now = self.sim_clock.now().nanoseconds
            return [(name, now, data) for name, data, _ in batch]
        out = []
        for name, data, _ in sorted(batch, key=lambda m: m[2]["received_timestamp"]):   # stable: per-topic order kept
            if name == self.clock_topic:
                self.latest_ns = header_stamp_ns(data) or self.latest_ns
            out.append((name, self.latest_ns, data))
        return out


class _Intake:
    """The recorder's raw subscriptions (CDR bytes as the publisher's rmw serialized them) and their
    path to the writer. Whenever the executor hands one message over, the pass takes every message
    every subscription already holds (`drain`: up to _MAX_TAKE_PER_PASS each), counts sequence
    gaps per topic, declares each topic to the writer (with the publishers' offered QoS) at its
    first message, and queues the pass as one batch, in reception order with its bag times."""

    def __init__(self, node, writer: BagWriter, times: _BagTimes, counts: _Counts):
        self._node, self._writer, self._times, self._counts = node, writer, times, counts
        self._subs: list[tuple[TopicSpec, object]] = []
        self._types: dict[str, str] = {}      # topic -> type, for the declaration at its first message
        self._declared: set[str] = set()
        self._batch: list = []

    def subscribe(self, spec: TopicSpec, msg_class, profile) -> None:
        def callback(data, info):
            self._batch.append((spec.name, data, info))
            self.drain()

        self._types[spec.name] = spec.type
        self._subs.append((spec, self._node.create_subscription(msg_class, spec.name, callback, profile, raw=True)))

    def drain(self) -> int:
        """Take what every subscription holds and queue it; returns how many messages were taken."""
        batch = self._batch
        for spec, sub in self._subs:
            with sub.handle:
                for _ in range(_MAX_TAKE_PER_PASS):
                    taken = sub.handle.take_message(sub.msg_type, True)
                    if taken is None:
                        break
                    batch.append((spec.name, *taken))
        if not batch:
            return 0
        self._batch = []
        counts = self._counts
        counts.received += len(batch)
        for name, _, info in batch:
            counts.gaps.add(name, info.get("publication_sequence_number"))
            if name not in self._declared:
                self._writer.add_topic(name, self._types[name], _offered_qos(self._node, name))
                self._declared.add(name)
        self._writer.put_batch(self._times.stamp(batch))
        return len(batch)


def _drain(executor, intake: _Intake, counts: _Counts, timeout_s: float = 5.0) -> None:
    """Spin without waiting until no more messages are taken (or timeout_s): takes what the rmw had
    already delivered when the stop request came."""
    end = time.monotonic() + timeout_s
    idle = 0
    while idle < 3 and time.monotonic() < end:
        before = counts.received
        executor.spin_once(timeout_sec=0.0)
        intake.drain()
        idle = idle + 1 if counts.received == before else 0


def _default_output() -> str:
    return datetime.now().strftime("wing_sim_%Y_%m_%d-%H_%M_%S")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wing_sim_recorder",
        description="Record wing_sim topics into a rosbag2 bag (MCAP storage). SIGINT/SIGTERM close it.")
    parser.add_argument("-o", "--output", default=None,
                        help="bag directory to create (must not exist; default wing_sim_YYYY_MM_DD-HH_MM_SS)")
    parser.add_argument("--topics", nargs="+", default=None, metavar="TOPIC",
                        help="wing topics to record (e.g. tip_state modal_state /diagnostics); default all")
    parser.add_argument("--node-name", default=topics.NODE_NAME, help="name of the wing_sim node (resolves ~/ topics)")
    parser.add_argument("--namespace", default="/", help="namespace of the wing_sim node")
    parser.add_argument("--queue-size", type=int, default=DEFAULT_QUEUE_SIZE,
                        help=f"bounded message queue between DDS and the file (default {DEFAULT_QUEUE_SIZE})")
    parser.add_argument("--chunk-interval", type=float, default=DEFAULT_CHUNK_INTERVAL_S, metavar="S",
                        help="close and flush an MCAP chunk at least this often, s: bounds SIGKILL losses "
                             f"(default {DEFAULT_CHUNK_INTERVAL_S})")
    parser.add_argument("--use-sim-time", action="store_true", help="stamp messages with /clock time")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S wall-clock seconds (default: until SIGINT/SIGTERM)")
    parser.add_argument("--list", action="store_true", help="print the recordable topics and exit")
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point `wing_sim_recorder` (ROS arguments after --ros-args are passed to rclpy)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args: list[str] = []
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], [a for a in argv[i + 1:] if a != "--ros-args"]
    args = _parser().parse_args(argv)
    try:
        specs = resolve_topics(args.topics, args.node_name, args.namespace)
        if args.list:
            for spec in specs:
                print(f"{spec.name}\t{spec.type}")
            return 0
        if args.duration is not None and not args.duration > 0:
            raise ValueError(f"duration must be > 0 s, got {args.duration}")
        record(args.output or _default_output(), specs, queue_size=args.queue_size,
               chunk_interval_s=args.chunk_interval, use_sim_time=args.use_sim_time,
               duration_s=args.duration, ros_args=ros_args, node_name=args.node_name, namespace=args.namespace,
               log=lambda text: print(text, file=sys.stderr, flush=True))
    except ValueError as exc:
        print(f"wing_sim_recorder: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:     # the disk filled up or failed while recording
        print(f"wing_sim_recorder: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
