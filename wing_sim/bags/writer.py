"""Bags straight from the model: the rosbag2 (MCAP) bag wing_sim_node + wing_sim_recorder would write,
without ROS (`wing-sim simulate --bag`, `wing-sim sweep --bag`; no rclpy).

`run_to_bag` steps a `Simulator` tick by tick as the node's `tick()` does (kick before the step, the
airspeed given to the model, its rate over the tick, flap commands through the actuators) and writes
per tick the node's state topics (~/tip_state, ~/modal_state, ~/tip_pose, ~/root_loads,
~/applied_inputs), ~/wing_shape at shape_rate_hz and /diagnostics at diagnostics_rate_hz of
simulated time (the model's keys only: what the node adds is wall-clock timing). The messages are
built by the contract's layouts (wing_sim_msgs_py.layouts, the same functions the node's
conversions use): the per-tick state topics as byte templates (wing_sim_msgs_py.cdr: one rosbags
serialization per topic, then blocks of ticks filled with numpy by the layouts' `*_values` twins,
byte for byte rosbags' CDR), ~/wing_shape and /diagnostics as rosbags typestore classes serialized
by rosbags (CDR, little endian). With a GustInput, w_g is applied and published as by the node.
Topics, types, type hashes, offered QoS (as rmw_fastrtps reports the contract's profiles in the
graph and the recorder stores them), custom_data keys and header stamps are the recorder's; the bag
(log) time of a message is its stamp (the recorder's is the reception time, or /clock with
--use-sim-time).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from wing_sim.disturbances.gust_input import GustInput
from wing_sim_msgs_py import cdr, layouts, topics

__all__ = ["rosbags_messages", "offered_qos", "BagFile", "RunInputs", "run_to_bag", "state_templates", "STATE_TOPICS",
           "BLOCK_TICKS"]

STATE_TOPICS = (topics.TIP_STATE, topics.MODAL_STATE, topics.TIP_POSE, topics.ROOT_LOADS, topics.APPLIED_INPUTS)


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


_NUMPY = {"float64": np.float64, "float32": np.float32, "int8": np.int8, "uint8": np.uint8, "int16": np.int16,
          "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32, "int64": np.int64, "uint64": np.uint64,
          "byte": np.uint8, "char": np.uint8, "bool": np.bool_}


def _factory(store, type_name: str, cache: dict) -> Callable:
    """Keyword constructor of a rosbags message class: omitted fields at their ROS defaults,
    primitive arrays given as lists stored as numpy arrays (what rosbags serializes)."""
    if type_name in cache:
        return cache[type_name]
    from rosbags.typesys.store import Nodetype

    cls = store.types[type_name]
    _, fields = store.fielddefs[type_name]
    defaults, arrays = {}, {}
    for name, (kind, detail) in fields:
        if kind == Nodetype.BASE:
            prim = detail[0]
            defaults[name] = (lambda: "") if prim == "string" else (lambda: False) if prim == "bool" else \
                (lambda: 0.0) if prim.startswith("float") else (lambda: 0)
        elif kind == Nodetype.NAME:
            defaults[name] = (lambda sub=detail: _factory(store, sub, cache)())
        elif kind in (Nodetype.SEQUENCE, Nodetype.ARRAY):
            (sub_kind, sub), size = detail
            dtype = _NUMPY.get(sub[0]) if sub_kind == Nodetype.BASE else None
            if dtype is not None:
                arrays[name] = dtype
                defaults[name] = (lambda d=dtype, n=(size if kind == Nodetype.ARRAY else 0): np.zeros(n, d))
            elif sub_kind == Nodetype.NAME and kind == Nodetype.ARRAY:
                defaults[name] = (lambda s=sub, n=size: [_factory(store, s, cache)() for _ in range(n)])
            else:
                defaults[name] = (lambda n=(size if kind == Nodetype.ARRAY else 0): [""] * n)
    names = [name for name, _ in fields]

    def build(**kwargs):
        values = {}
        for name in names:
            if name in kwargs:
                v = kwargs[name]
                values[name] = np.asarray(v, dtype=arrays[name]) if name in arrays else v
            else:
                values[name] = defaults[name]()
        return cls(**values)

    cache[type_name] = build
    return build


def rosbags_messages(store=None) -> SimpleNamespace:
    """The layouts' message namespace for rosbags (wing_sim_msgs_py.layouts): a keyword constructor
    per type of layouts.TYPES, an `m.Time` class check, `byte` fields as ints."""
    store = store or _typestore()
    cache: dict = {}
    ns = SimpleNamespace(byte=int, store=store)
    for short, full in layouts.TYPES.items():
        setattr(ns, short, _factory(store, full, cache))
    ns.Time = store.types["builtin_interfaces/msg/Time"]      # a class: layouts.time's isinstance check
    return ns


def offered_qos() -> list:
    """The offered QoS the recorder stores for every wing topic: what rmw_fastrtps reports in the
    graph for the contract's profiles (all RELIABLE, VOLATILE; history and depth are not reported:
    UNKNOWN and 0; deadline, lifespan and lease infinite), read from a recorded bag's metadata."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    infinite = QosTime(9223372036, 854775807)
    return [Qos(QosHistory.UNKNOWN, 0, QosReliability.RELIABLE, QosDurability.VOLATILE, infinite, infinite,
                QosLiveliness.AUTOMATIC, infinite, False)]


class BagFile:
    """A rosbag2 (MCAP, version 9) bag written from messages built with `rosbags_messages`."""

    def __init__(self, path, custom_data: dict | None = None, store=None):
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.path = Path(path)
        if self.path.exists():
            raise ValueError(f"--bag: {self.path} exists already (a bag is never overwritten)")
        self.store = store or _typestore()
        self.counts: dict[str, int] = {}
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        for key, value in (custom_data or {}).items():
            self._writer.set_custom_data(str(key), str(value))
        self._writer.open()
        self._connections: dict[str, tuple] = {}

    def connection(self, topic: str, msgtype: str):
        """The bag's connection of a topic (added at its first use)."""
        conn = self._connections.get(topic)
        if conn is None:
            conn = self._connections[topic] = self._writer.add_connection(
                topic, msgtype, typestore=self.store, offered_qos_profiles=offered_qos())
            self.counts[topic] = 0
        return conn

    def write(self, topic: str, msgtype: str, t_ns: int, msg) -> None:
        """Write a rosbags message (serialized by rosbags) at bag time t_ns (ns)."""
        self.write_bytes(topic, msgtype, t_ns, bytes(self.store.serialize_cdr(msg, msgtype)))

    def write_bytes(self, topic: str, msgtype: str, t_ns: int, data: bytes) -> None:
        """Write an already serialized (CDR) message at bag time t_ns (ns)."""
        self._writer.write(self.connection(topic, msgtype), int(t_ns), data)
        self.counts[topic] += 1

    def write_ticks(self, streams: list, stamps_ns: np.ndarray) -> None:
        """Write N ticks of fixed-size messages, interleaved tick by tick: streams [(topic, msgtype,
        (N, size) uint8 CDR messages)], bag times stamps_ns (N,). The MCAP message records of the
        whole block are built with numpy and appended to rosbags' open chunk with its index entries
        and counts (what rosbags' MCAP writer does per message); other storages: message by message."""
        storage, n = getattr(self._writer, "storage", None), len(stamps_ns)
        chunk = getattr(storage, "chunk", None)
        if n == 0 or not all(hasattr(x, a) for x, a in ((storage, "channel_stats"), (chunk, "bio"), (chunk, "msgs"))):
            for i, t_ns in enumerate(np.asarray(stamps_ns).tolist()):
                for topic, msgtype, data in streams:
                    self.write_bytes(topic, msgtype, t_ns, data[i].tobytes())
            return
        ts = np.asarray(stamps_ns, dtype=np.int64)
        header = 1 + 8 + 2 + 4 + 8 + 8            # opcode, record length, channel id, sequence, log and publish time
        sizes = [header + data.shape[1] for _, _, data in streams]
        row = np.empty((n, sum(sizes)), dtype=np.uint8)
        base, col = chunk.bio.tell(), 0
        for (topic, msgtype, data), size in zip(streams, sizes):
            conn = self.connection(topic, msgtype)
            row[:, col] = 0x05
            row[:, col + 1:col + 9].view("<u8")[:, 0] = size - 9
            row[:, col + 9:col + 11].view("<u2")[:, 0] = conn.id
            row[:, col + 11:col + 15] = 0
            row[:, col + 15:col + 23].view("<i8")[:, 0] = ts
            row[:, col + 23:col + 31].view("<i8")[:, 0] = ts
            row[:, col + header:col + size] = data
            chunk.msgs[conn.id].extend(zip(ts.tolist(), (base + col + row.shape[1] * np.arange(n)).tolist()))
            storage.channel_stats[conn.id] += n
            self._writer.counts[conn.id] += n
            self.counts[topic] += n
            col += size
        chunk.bio.write(row.tobytes())
        first, last = int(ts.min()), int(ts.max())
        for owner in (storage, chunk):
            owner.message_start_time = min(first, owner.message_start_time)
            owner.message_end_time = max(last, owner.message_end_time)
        self._writer.min_timestamp = min(first, self._writer.min_timestamp)
        self._writer.max_timestamp = max(last, self._writer.max_timestamp)
        if chunk.bio.tell() > 2**20:
            storage.close_chunk()

    def close(self, custom_data: dict | None = None) -> dict[str, int]:
        for key, value in (custom_data or {}).items():
            self._writer.set_custom_data(str(key), str(value))
        self._writer.close()
        return dict(self.counts)


@dataclass(frozen=True)
class RunInputs:
    """What a run applies, as functions of simulated time t (s) at the start of each tick: airspeed
    given to the model (m/s), flap commands (rad, one per flap, or None), kick instants (s) with the
    tip-velocity impulse (m/s) of each, and the vertical gust (a GustInput of 1-cos gusts and seeded
    turbulence on the run's clock, as the node's, or None). steady: airspeed and flap command are
    constant over the run, so the stretches between kicks, shape and diagnostics ticks are stepped in
    compiled calls (Simulator.record / record_gust: the same arithmetic as tick-by-tick steps) while
    the servos rest on their command."""

    airspeed_mps: Callable[[float], float]
    flap_command_rad: Callable[[float], Sequence[float] | None] = lambda t: None
    kicks: tuple = ()
    gust: GustInput | None = None
    steady: bool = False


def _diagnostic_values(sim, st, airspeed: float, flutter: float, divergence: float) -> tuple[int, str, dict]:
    valid = bool(st.valid)
    values = {"sim_time_s": st.time_s, "ticks": st.ticks, "rate_hz": round(1.0 / sim.dt_s),
              "model_valid": valid, "error": "" if valid else st.reason, "airspeed_mps": airspeed,
              "linear_flutter_speed_mps": flutter, "linear_divergence_speed_mps": divergence,
              "flutter_margin": (flutter - airspeed) / flutter}
    if not valid:
        return 2, f"halted: {st.reason} (call ~/reset)", values
    if airspeed > flutter:
        return 1, (f"airspeed {airspeed:.2f} m/s above the linear flutter speed {flutter:.2f} m/s "
                   "(limit-cycle oscillation)"), values
    return 0, "running", values


BLOCK_TICKS = 1000
"""Ticks serialized together (cdr.Template.fill) before they are written."""


def state_templates(m, n_bending: int, n_modes: int, n_flaps: int, span_m: float) -> dict:
    """{topic entry: cdr.Template} of the per-tick state topics of a run with these mode and flap
    counts: each layout built once by rosbags_messages `m` and serialized by rosbags."""
    z, f = np.zeros(n_modes), np.zeros(n_flaps)
    references = {topics.TIP_STATE: layouts.tip_state(m, 0.0, 0.0, 0.0, 0.0, 0.0),
                  topics.MODAL_STATE: layouts.modal_state(m, 0.0, z, z, n_bending),
                  topics.TIP_POSE: layouts.tip_pose(m, 0.0, span_m, 0.0, 0.0),
                  topics.ROOT_LOADS: layouts.root_loads(m, 0.0, 0.0, 0.0, 0.0),
                  topics.APPLIED_INPUTS: layouts.applied_inputs(m, 0.0, 0.0, 0.0, f, f, f, 0.0, 0.0)}
    store = m.store
    return {e: cdr.Template(bytes(store.serialize_cdr(msg, e.type)), *cdr.layout_offsets(store.fielddefs, msg, e.type))
            for e, msg in references.items()}


_COLUMNS = ("time_s", "v", "phi", "v_d", "phi_d", "shear", "moment", "torsion", "airspeed", "rate", "kick", "gust")


class _Block:
    """The numbers of up to BLOCK_TICKS ticks, and the rosbags-serialized messages between them."""

    def __init__(self):
        self.rows: list[tuple] = []
        self.eta, self.eta_d, self.command, self.flap, self.flap_rate = [], [], [], [], []
        self.extras: dict[int, list] = {}

    def add(self, st, airspeed, rate, command, kick, gust) -> None:
        """One tick from its SimState."""
        self.rows.append((st.time_s, st.tip_deflection_m, st.tip_twist_rad, st.tip_deflection_rate_mps,
                          st.tip_twist_rate_rad_s, st.root_shear_n, st.root_bending_moment_nm, st.root_torsion_nm,
                          airspeed, rate, kick, gust))
        self.eta.append(st.eta), self.eta_d.append(st.eta_d), self.command.append(command)
        self.flap.append(st.flap_rad), self.flap_rate.append(st.flap_rate_rad_s)

    def add_recorded(self, sim, first_tick: int, rows: np.ndarray, airspeed, command, kick, gust) -> None:
        """Ticks first_tick + 1.. from recorded states (rows of n_states), the outputs by the Simulator's
        own tip/root_loads (as SimState has them); servos at rest, airspeed rate 0; kick on the first."""
        n, dt = sim.model.structure.basis.n_modes, sim.dt_s
        flap, flap_rate = sim.actuator.beta.copy(), sim.actuator.beta_t.copy()
        for j, x in enumerate(rows):
            self.rows.append(((first_tick + j + 1) * dt, *sim.tip(x), *sim.root_loads(x), airspeed, 0.0,
                              kick if j == 0 else 0.0, gust[j]))
            self.eta.append(x[:n]), self.eta_d.append(x[n:2 * n]), self.command.append(command)
            self.flap.append(flap), self.flap_rate.append(flap_rate)

    def extra(self, topic: str, msgtype: str, data: bytes) -> None:
        """A message written after the current tick's state messages."""
        self.extras.setdefault(len(self.rows) - 1, []).append((topic, msgtype, data))

    def flush(self, bag: BagFile, names: dict, templates: dict, span_m: float) -> np.ndarray:
        """Serialize and write the block's messages tick by tick; the (n, 5) tip history."""
        if not self.rows:
            return np.empty((0, 5))
        c = dict(zip(_COLUMNS, np.array(self.rows).T))
        values = {topics.TIP_STATE: layouts.tip_state_values(c["v"], c["phi"], c["v_d"], c["phi_d"]),
                  topics.MODAL_STATE: layouts.modal_state_values(np.array(self.eta), np.array(self.eta_d)),
                  topics.TIP_POSE: layouts.tip_pose_values(span_m, c["v"], c["phi"]),
                  topics.ROOT_LOADS: layouts.root_loads_values(c["shear"], c["moment"], c["torsion"]),
                  topics.APPLIED_INPUTS: layouts.applied_inputs_values(
                      c["airspeed"], c["rate"], np.array(self.command), np.array(self.flap), np.array(self.flap_rate),
                      c["kick"], c["gust"])}
        ns = cdr.stamps_ns(c["time_s"])
        streams = [(names[e], e.type, templates[e].fill(values[e], ns)) for e in STATE_TOPICS]
        start = 0
        for i in sorted({*self.extras, len(ns) - 1}):      # ticks up to each one with extra messages
            bag.write_ticks([(topic, msgtype, data[start:i + 1]) for topic, msgtype, data in streams], ns[start:i + 1])
            for topic, msgtype, data in self.extras.get(i, ()):
                bag.write_bytes(topic, msgtype, int(ns[i]), data)
            start = i + 1
        tip = np.column_stack([c["time_s"], c["v"], c["phi"], c["v_d"], c["phi_d"]])
        self.__init__()
        return tip


def run_to_bag(path, sim, duration_s: float, inputs: RunInputs, *, shape_rate_hz: float = 20.0, shape_points: int = 33,
               diagnostics_rate_hz: float = 1.0, node_name: str = topics.NODE_NAME, parameters: dict | None = None,
               store=None) -> dict:
    """Step `sim` (a wing_sim Simulator, from rest or where it is) for duration_s s as the node does
    and write the bag at `path`. parameters: the node parameters to store as wing_sim.param.<name>.
    The state topics are serialized BLOCK_TICKS ticks at a time by byte templates (wing_sim_msgs_py.cdr),
    ~/wing_shape and /diagnostics by rosbags. Returns {"counts": {topic: n}, "ticks": n, "valid": bool,
    "reason": str, "tip": (N, 5) array of stamp s, tip deflection m, twist rad, their rates}."""
    from wing_sim.realtime.parameters import linear_stability_speeds

    m = rosbags_messages(store)
    names = {e: topics.fully_qualified(e.name, node_name) for e in topics.RECORDED_TOPICS}
    custom = {"wing_sim.bags.writer": "wing_sim.bags.writer.run_to_bag",
              "wing_sim.topics": ",".join(names[e] for e in STATE_TOPICS + (topics.WING_SHAPE, topics.DIAGNOSTICS))}
    custom.update({f"wing_sim.param.{k}": v for k, v in (parameters or {}).items()})
    bag = BagFile(path, custom, m.store)
    dt = sim.dt_s
    n_ticks = int(round(duration_s / dt))
    rate_hz = round(1.0 / dt)
    shape_every = max(1, round(rate_hz / shape_rate_hz)) if shape_rate_hz > 0 else 0
    diag_every = max(1, round(rate_hz / diagnostics_rate_hz)) if diagnostics_rate_hz > 0 else 0
    kicks = {int(round(t / dt)): float(v) for t, v in inputs.kicks}
    flutter, divergence = linear_stability_speeds(sim.model)
    span_m = float(sim.shape(2)[0][-1])
    basis = sim.model.structure.basis
    templates = state_templates(m, basis.n_bending, sim.state().eta.size, sim.n_flaps, span_m)
    gust = inputs.gust if inputs.gust is not None and inputs.gust.active else None
    block, tips = _Block(), []
    previous = float(inputs.airspeed_mps(sim.time_s))
    every = [e for e in (shape_every, diag_every) if e]
    end = sim.ticks + n_ticks
    while sim.ticks < end:
        t0 = sim.time_s
        airspeed = float(inputs.airspeed_mps(t0))
        command = inputs.flap_command_rad(t0)
        command = np.zeros(sim.n_flaps) if command is None else np.asarray(command, float)
        kick = kicks.get(sim.ticks, 0.0)
        if kick:
            sim.kick(tip_velocity_mps=kick)
        if inputs.steady and sim.actuator.settled_on(command):
            first = sim.ticks
            stop = min([end, *(k for k in kicks if k > first), *((first // e + 1) * e for e in every)])
            if gust is not None:
                gust.ticks = first
                w = gust.series(stop - first, airspeed)
                rows = sim.record_gust(w, 1, airspeed)
                w_end = w[1:]
            else:
                rows = sim.record(stop - first, 1, airspeed)
                w_end = np.full(stop - first, sim.gust_mps)
            block.add_recorded(sim, first, rows, airspeed, command, kick, w_end)
        else:
            if gust is not None:              # as the node: turbulence and 1-cos gusts on the simulator's clock
                gust.ticks = sim.ticks
                sim.step(airspeed, command, gust.pair(airspeed))
            else:
                sim.step(airspeed, command)
            block.add(sim.state(), airspeed, (airspeed - previous) / dt, command, kick, sim.gust_mps)
        previous = airspeed
        st = sim.state()
        if shape_every and st.ticks % shape_every == 0:
            s_m, v_m, _ = sim.shape(int(shape_points))
            block.extra(names[topics.WING_SHAPE], topics.WING_SHAPE.type, bytes(m.store.serialize_cdr(
                layouts.wing_shape(m, st.time_s, s_m, v_m), topics.WING_SHAPE.type)))
        if diag_every and st.ticks % diag_every == 0:
            level, message, values = _diagnostic_values(sim, st, airspeed, flutter, divergence)
            block.extra(names[topics.DIAGNOSTICS], topics.DIAGNOSTICS.type, bytes(m.store.serialize_cdr(
                layouts.diagnostics(m, st.time_s, level, message, values, node_name), topics.DIAGNOSTICS.type)))
        if len(block.rows) >= BLOCK_TICKS:
            tips.append(block.flush(bag, names, templates, span_m))
        if not st.valid:
            break
    tips.append(block.flush(bag, names, templates, span_m))
    counts = bag.close({"wing_sim.dropped_messages": 0, "wing_sim.lost_messages": 0,
                        **{f"wing_sim.lost_messages.{t}": 0 for t in bag.counts}})
    st = sim.state()
    tip = np.concatenate(tips)
    return {"counts": counts, "ticks": len(tip), "valid": bool(st.valid), "reason": st.reason, "tip": tip}
