"""Bags straight from the model: the rosbag2 (MCAP) bag wing_sim_node + wing_sim_recorder would write,
without ROS (`wing-sim simulate --bag`, `wing-sim sweep --bag`; no rclpy).

`run_to_bag` steps a `Simulator` tick by tick as the node's `tick()` does (kick before the step, the
airspeed given to the model, its rate over the tick, flap commands through the actuators) and writes
per tick the node's state topics (~/tip_state, ~/modal_state, ~/tip_pose, ~/root_loads,
~/applied_inputs), ~/wing_shape at shape_rate_hz and /diagnostics at diagnostics_rate_hz of
simulated time (the model's keys only: what the node adds is wall-clock timing). The messages are
built by the contract's layouts (wing_sim_msgs_py.layouts, the same functions the node's
conversions use): the per-tick state topics and ~/wing_shape as byte templates
(wing_sim_msgs_py.cdr: one rosbags serialization per topic, then blocks of ticks filled with numpy by
the layouts' `*_values` twins, byte for byte rosbags' CDR), /diagnostics as rosbags typestore classes
serialized by rosbags (CDR, little endian). The bag file is written by wing_sim.bags.mcap_blocks: one
tick's state records are a fixed-size group, so a block of ticks is one numpy array. With a
GustInput, w_g is applied and published as by the node.
Topics, types, type hashes, offered QoS (as rmw_fastrtps reports the contract's profiles in the
graph and the recorder stores them), custom_data keys and header stamps are the recorder's; the bag
(log) time of a message is its stamp (the recorder's is the reception time, or /clock with
--use-sim-time).
"""
from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from wing_sim.bags.mcap_blocks import BagFile, TickGroup
from wing_sim.disturbances.gust_input import GustInput
from wing_sim_msgs_py import cdr, layouts, topics

__all__ = ["rosbags_messages", "offered_qos", "BagFile", "RunInputs", "run_to_bag", "state_templates", "shape_template",
           "STATE_TOPICS", "BLOCK_TICKS"]

STATE_TOPICS = (topics.TIP_STATE, topics.MODAL_STATE, topics.TIP_POSE, topics.ROOT_LOADS, topics.APPLIED_INPUTS)


@functools.cache
def _typestore():
    """The ROS 2 Jazzy typestore (one per process: its serializers are compiled at first use)."""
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
    return {e: _template(m, msg, e.type) for e, msg in references.items()}


def shape_template(m, s_m) -> cdr.Template:
    """The cdr.Template of ~/wing_shape at the stations s_m (m), values by layouts.wing_shape_values."""
    return _template(m, layouts.wing_shape(m, 0.0, s_m, np.zeros(len(s_m))), topics.WING_SHAPE.type)


def _template(m, msg, type_name: str) -> cdr.Template:
    store = m.store
    return cdr.Template(bytes(store.serialize_cdr(msg, type_name)), *cdr.layout_offsets(store.fielddefs, msg, type_name))


class _Block:
    """The numbers of up to BLOCK_TICKS ticks (column arrays per stretch) and the messages written after
    some of its ticks (rosbags-serialized)."""

    def __init__(self):
        self.segments: list[dict] = []
        self.pending: list[tuple] = []        # ticks stepped one by one, not yet in a segment
        self.n = 0
        self.extras: dict[int, list] = {}
        self.shapes: list[tuple[int, np.ndarray]] = []     # (tick, v_m at the shape stations)

    def add(self, st, airspeed, rate, command, kick, gust) -> None:
        """One tick from its SimState."""
        self.pending.append((st, airspeed, rate, command, kick, gust))
        self.n += 1

    def _segment_of_pending(self) -> None:
        if not self.pending:
            return
        st = [p[0] for p in self.pending]
        column = lambda k: np.array([p[k] for p in self.pending], dtype=float)     # noqa: E731
        self.segments.append({
            "time_s": np.array([s.time_s for s in st]),
            "outputs": np.array([(s.tip_deflection_m, s.tip_twist_rad, s.tip_deflection_rate_mps, s.tip_twist_rate_rad_s,
                                  s.root_shear_n, s.root_bending_moment_nm, s.root_torsion_nm) for s in st]),
            "eta": np.array([s.eta for s in st]), "eta_d": np.array([s.eta_d for s in st]),
            "airspeed": column(1), "rate": column(2), "command": np.array([p[3] for p in self.pending], dtype=float),
            "flap": np.array([s.flap_rad for s in st]), "flap_rate": np.array([s.flap_rate_rad_s for s in st]),
            "kick": column(4), "gust": column(5)})
        self.pending = []

    def add_recorded(self, sim, first_tick: int, rows: np.ndarray, airspeed, command, kick, gust) -> None:
        """Ticks first_tick + 1.. from recorded states (rows of n_states), the outputs by the Simulator's
        own `outputs` (as SimState has them); servos at rest, airspeed rate 0; kick on the first."""
        self._segment_of_pending()
        m, n = rows.shape[0], sim.model.structure.basis.n_modes
        kicks = np.zeros(m)
        kicks[0] = kick
        tile = lambda v: np.broadcast_to(np.array(v, dtype=float), (m, np.size(v)))     # noqa: E731 (a copy)
        self.segments.append({
            "time_s": (first_tick + 1 + np.arange(m)) * sim.dt_s, "outputs": sim.outputs(rows),
            "eta": rows[:, :n], "eta_d": rows[:, n:2 * n], "airspeed": np.full(m, float(airspeed)),
            "rate": np.zeros(m), "command": tile(command), "flap": tile(sim.actuator.beta),
            "flap_rate": tile(sim.actuator.beta_t), "kick": kicks, "gust": np.asarray(gust, dtype=float)[:m]})
        self.n += m

    def extra(self, tick: int, topic: str, msgtype: str, data: bytes) -> None:
        """A message written after the state messages of the block's tick `tick` (0-based)."""
        self.extras.setdefault(tick, []).append((topic, msgtype, data))

    def shape(self, tick: int, v_m: np.ndarray) -> None:
        """~/wing_shape (v_m at the stations, m) after the block's tick `tick`, before its other extras."""
        self.shapes.append((tick, np.array(v_m, dtype=float)))

    def flush(self, bag: BagFile, group: TickGroup, templates: dict, span_m: float, shape: tuple) -> np.ndarray:
        """Serialize the block's state messages into `group` records and write them tick by tick with
        the extra messages between; shape: (topic, cdr.Template, s_m) of ~/wing_shape. The (n, 5) tip
        history."""
        self._segment_of_pending()
        if not self.segments:
            return np.empty((0, 5))
        if self.shapes:
            topic, template, s_m = shape
            at = [k for k, _ in self.shapes]
            data = template.messages(layouts.wing_shape_values(s_m, np.array([v for _, v in self.shapes])),
                                     cdr.stamps_ns(np.concatenate([s["time_s"] for s in self.segments])[at]))
            for k, d in zip(at, data):
                self.extras.setdefault(k, []).insert(0, (topic, topics.WING_SHAPE.type, d))
        c = {k: np.concatenate([s[k] for s in self.segments]) for k in self.segments[0]}
        v, phi, v_d, phi_d, shear, moment, torsion = c["outputs"].T
        values = (layouts.tip_state_values(v, phi, v_d, phi_d), layouts.modal_state_values(c["eta"], c["eta_d"]),
                  layouts.tip_pose_values(span_m, v, phi), layouts.root_loads_values(shear, moment, torsion),
                  layouts.applied_inputs_values(c["airspeed"], c["rate"], c["command"], c["flap"], c["flap_rate"],
                                                c["kick"], c["gust"]))
        ns = cdr.stamps_ns(c["time_s"])
        records = group.records(ns)
        for k, (e, vals) in enumerate(zip(STATE_TOPICS, values)):
            templates[e].fill(vals, ns, out=group.payload(records, k))
        start = 0
        for i in sorted({*self.extras, len(ns) - 1}):      # ticks up to each one with extra messages
            bag.write_ticks(group, records[start:i + 1], ns[start:i + 1])
            for topic, msgtype, data in self.extras.get(i, ()):
                bag.write_bytes(topic, msgtype, int(ns[i]), data, offered_qos())
            start = i + 1
        tip = np.column_stack([c["time_s"], v, phi, v_d, phi_d])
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
    stations_m = sim.shape(int(shape_points))[0]
    shape = (names[topics.WING_SHAPE], shape_template(m, stations_m), stations_m)
    group = TickGroup([(bag.connection(names[e], e.type, offered_qos()), templates[e].size) for e in STATE_TOPICS])
    gust = inputs.gust if inputs.gust is not None and inputs.gust.active else None
    block, tips = _Block(), []
    previous = float(inputs.airspeed_mps(sim.time_s))
    end = sim.ticks + n_ticks

    def extras(first: int, states: np.ndarray, airspeed: float) -> None:
        """~/wing_shape and /diagnostics of the ticks first + 1.. whose states are the rows of `states`
        (the last one the simulator's current state, valid or not; the others valid)."""
        for j in range(states.shape[0]):
            ticks = first + j + 1
            shape, diag = shape_every and ticks % shape_every == 0, diag_every and ticks % diag_every == 0
            if not (shape or diag):
                continue
            last = j == states.shape[0] - 1
            st = SimpleNamespace(time_s=ticks * dt, ticks=ticks, valid=sim.valid if last else True,
                                 reason=sim.reason if last else "")
            at = block.n - states.shape[0] + j
            if shape:
                block.shape(at, sim.shape(int(shape_points), states[j])[1])
            if diag:
                level, message, values = _diagnostic_values(sim, st, airspeed, flutter, divergence)
                block.extra(at, names[topics.DIAGNOSTICS], topics.DIAGNOSTICS.type, bytes(m.store.serialize_cdr(
                    layouts.diagnostics(m, st.time_s, level, message, values, node_name), topics.DIAGNOSTICS.type)))

    while sim.ticks < end:
        first, t0 = sim.ticks, sim.time_s
        airspeed = float(inputs.airspeed_mps(t0))
        command = inputs.flap_command_rad(t0)
        command = np.zeros(sim.n_flaps) if command is None else np.asarray(command, float)
        kick = kicks.get(first, 0.0)
        if kick:
            sim.kick(tip_velocity_mps=kick)
        if inputs.steady and sim.actuator.settled_on(command):
            stop = min([end, first + BLOCK_TICKS - block.n, *(k for k in kicks if k > first)])
            if gust is not None:
                gust.ticks = first
                w = gust.series(stop - first, airspeed)
                states = sim.record_gust(w, 1, airspeed)
                w_end = w[1:]
            else:
                states = sim.record(stop - first, 1, airspeed)
                w_end = np.full(stop - first, sim.gust_mps)
            block.add_recorded(sim, first, states, airspeed, command, kick, w_end)
        else:
            if gust is not None:              # as the node: turbulence and 1-cos gusts on the simulator's clock
                gust.ticks = first
                sim.step(airspeed, command, gust.pair(airspeed))
            else:
                sim.step(airspeed, command)
            block.add(sim.state(), airspeed, (airspeed - previous) / dt, command, kick, sim.gust_mps)
            states = sim.x[None, :]
        previous = airspeed
        extras(first, states, airspeed)
        if block.n >= BLOCK_TICKS:
            tips.append(block.flush(bag, group, templates, span_m, shape))
        if not sim.valid:
            break
    tips.append(block.flush(bag, group, templates, span_m, shape))
    counts = bag.close({"wing_sim.dropped_messages": 0, "wing_sim.lost_messages": 0,
                        **{f"wing_sim.lost_messages.{t}": 0 for t in bag.counts}})
    st = sim.state()
    tip = np.concatenate(tips)
    return {"counts": counts, "ticks": len(tip), "valid": bool(st.valid), "reason": st.reason, "tip": tip}
