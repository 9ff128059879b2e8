"""wing_sim_node: the aeroelastic model in a ROS 2 graph, stepped at a fixed rate in real time.

A thin layer over `wing_sim.dynamics.simulator.Simulator` (docs/ros_interface.md):
every tick advances simulated time by exactly 1/rate_hz s; ticks are paced against an ABSOLUTE
wall-clock schedule (tick k is due at t0 + k / (rate_hz * real_time_factor)), so a late wake-up runs
the ticks it owes (at most `max_catchup_ticks` per wake-up) instead of losing them; a backlog
longer than `max_lag_s` re-anchors the schedule (counted: simulated time then falls behind the wall
clock, never skips). real_time_factor 0 runs as fast as possible.

Everything runs on ONE thread: the loop `WingSimNode.run` waits on the executor until the next
tick is due (so services and parameter changes run between ticks, never during one), then runs the
due ticks. The command subscriptions are not waited on by the executor (a 10 kHz command flood
would otherwise cost one executor round per message): the loop takes their messages itself at every
wake-up and before every tick, catch-up ticks included, so a command waits at most one tick and
the deep command queue never overflows while the node catches up (free running, where nothing ties
a tick to the wall clock anyway, every FREE_RUN_TAKE_TICKS-th tick while none arrive: an empty take
costs ~18 us a tick); what is lost anyway (in DDS, or
a queue overflow) shows as a gap in the publishers' sequence numbers and is counted. Commands apply
at the next tick; bad inputs are refused (or flaps saturated), counted and logged with a throttle;
a non-finite or invalid model state holds the node in an ERROR diagnostic state until ~/reset, and
no non-finite value is ever published.

Names, QoS and message layouts come from wing_sim_msgs_py only. This module is the rclpy node over
plain logic: pacing, lockstep, health/diagnostics verdicts, parameter checks, identity, the rerun
sink and the command line live in `wing_sim.realtime`; parameter declaration, command intake and the
per-tick state messages in `wing_sim.ros.parameters`, `.commands` and `.state_messages`.
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np
import rclpy
from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import SetBool, Trigger

from wing_sim.control.sensors import SensorModel
from wing_sim.disturbances.discrete import OneMinusCosineGust
from wing_sim.disturbances.gust_input import GustInput
from wing_sim.realtime.backpressure import DEFAULT_MATCH_PATIENCE_S, MatchWait, RecorderProgress
from wing_sim.realtime.collector import GcPauses, RealtimeCollector
from wing_sim.realtime.command_line import command_line
from wing_sim.realtime.health import PacingMonitor, finite_or_none, state_is_finite, status
from wing_sim.realtime.inputs import InputCounters, check_airspeed, check_flaps, check_gust, slew
from wing_sim.realtime.instance import NodeInstance
from wing_sim.realtime.lockstep import Lockstep
from wing_sim.realtime.pacing import (
    ExecutorPoll,
    Pacer,
    RingStats,
    enter_realtime,
    set_thread_priority,
    thread_count,
)
from wing_sim.realtime.parameters import (
    PACING_PARAMETERS,
    PARAMETER_TABLE,
    REBUILD_PARAMETERS,
    SENSOR_NOISE_PARAMETERS,
    TURBULENCE_PARAMETERS,
    build_simulator,
    linear_stability_speeds,
    plan_change,
    sensor_noise,
    turbulence_spec,
    validate_parameters,
)
from wing_sim.realtime.rerun_recording import RerunRecording
from wing_sim.realtime.sequence import SequenceGaps
from wing_sim.realtime.timing_log import TimingLog
from wing_sim.ros.commands import MAX_TAKE_PER_CALL, PolledGroup, WakingWhen, take_commands
from wing_sim.ros.parameters import declare_parameters, parameter_values
from wing_sim.ros.state_messages import StateMessages
from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import qos, topics

__all__ = ["WingSimNode", "run_node", "main"]


TAKE_BUDGET_PERIODS = 0.25  # commands are taken for at most this fraction of a tick period: a flood cannot starve the ticks
POLL_WHILE_IDLE_S = 0.01    # paused or in ERROR: commands are still taken (and counted) this often
DUPLICATE_WATCH_S = 10.0    # an older node of the same name seen this long after start: refuse
FREE_RUN_TAKE_TICKS = 10    # free running (not lockstep): commands taken every this many ticks while none arrive


class WingSimNode(Node):
    """The `wing_sim` node. Construct after rclpy.init(); drive with `run()` (or `run(until=...)`)."""

    def __init__(self, node_name: str = topics.NODE_NAME, *, record_timing: bool = False, **node_kwargs):
        super().__init__(node_name, **node_kwargs)
        declare_parameters(self)
        values = parameter_values(self)
        reason = validate_parameters(values)
        if reason:
            raise ValueError(f"wing_sim: invalid parameters: {reason}")
        self._values = values
        self._sim = build_simulator(values)          # raises with the library's message on a bad wing etc.
        self._rerun_recording = RerunRecording(values, self._sim, self.get_logger().info)
        self.counters = InputCounters()
        self.timing = TimingLog() if record_timing else None
        self._step_stats = RingStats()
        self._lag_stats = RingStats()
        self._collector = RealtimeCollector()
        self._dds_priority = 0                        # SCHED_FIFO priority given to the DDS threads (0: none)
        self._dds_threads_seen = -1                   # thread count when they were last looked at
        self.gc_pauses = GcPauses()                   # collections during run(), per diagnostics window
        self._pacer = Pacer(values["rate_hz"], values["real_time_factor"], values["max_catchup_ticks"])
        self._paused = bool(values["start_paused"])
        self._error: str | None = None
        self._kick_pending = 0.0
        self._stop = False
        self._lockstep = Lockstep()
        self.refused: str | None = None               # why run() gave up at start-up (duplicate name)
        self.duplicate: str | None = None             # another node of this name seen (its diagnostics)
        self._identity = NodeInstance(self.get_fully_qualified_name())
        self.withheld_ticks = 0                       # ticks whose non-finite state was not published
        self._pacing = PacingMonitor()
        self._reset_inputs()
        self._model_changed()

        self._pub = {e.name: self.create_publisher(cv.message_class(e.type), e.name, qos.profile(e),
                                                   event_callbacks=qos.publisher_events())
                     for e in topics.PUBLICATIONS if e is not topics.CLOCK}
        self._clock_pub = None
        self._set_clock_publisher(values["publish_clock"])
        polled = PolledGroup()
        self._commands = [  # (subscription, handler, counter of dropped messages, sequence gaps)
            (self.create_subscription(Float64, topics.AIRSPEED.name, self._on_airspeed, qos.profile(topics.AIRSPEED),
                                      callback_group=polled), self._on_airspeed, "dropped_airspeed", SequenceGaps()),
            (self.create_subscription(Float64MultiArray, topics.CONTROL_SURFACES.name, self._on_control_surfaces,
                                      qos.profile(topics.CONTROL_SURFACES), callback_group=polled),
             self._on_control_surfaces, "dropped_flaps", SequenceGaps()),
            (self.create_subscription(Float64, topics.GUST.name, self._on_gust, qos.profile(topics.GUST),
                                      callback_group=polled), self._on_gust, "dropped_gust", SequenceGaps())]
        # a controller's stamped commands are taken with the polled ones at every tick (paced ticks serve
        # the executor only every EXECUTOR_POLL_S; a catch-up tick applies the newest one); in lockstep
        # they also wake the executor (the wait for the answer ends on its arrival). Not waited on
        # otherwise: a command ready at every poll would be the executor's first pick each time and
        # starve the services. Both paths count the sequence gaps (one SequenceGaps).
        stamped_gaps = SequenceGaps()
        stamped = self.create_subscription(
            JointState, topics.CONTROL_SURFACES_STAMPED.name,
            lambda msg, info: self._count_gap(stamped_gaps, "dropped_flaps", info, self._on_control_surfaces_stamped, msg),
            qos.profile(topics.CONTROL_SURFACES_STAMPED), event_callbacks=qos.subscription_events(),
            callback_group=WakingWhen(lambda: self._values["lockstep"]))
        self._commands.append((stamped, self._on_control_surfaces_stamped, "dropped_flaps", stamped_gaps))
        self._stamped = stamped
        self._recorders = RecorderProgress()
        self._match_wait = MatchWait()
        self.create_subscription(cv.message_class(topics.RECORDER_PROGRESS.type), topics.RECORDER_PROGRESS.name,
                                 self._on_recorder_progress, qos.profile(topics.RECORDER_PROGRESS),
                                 event_callbacks=qos.subscription_events())
        service_qos = qos.profile("service")
        self.create_service(Trigger, topics.RESET.name, self._on_reset, qos_profile=service_qos)
        self.create_service(SetBool, topics.PAUSE.name, self._on_pause, qos_profile=service_qos)
        self.create_service(Trigger, topics.KICK.name, self._on_kick, qos_profile=service_qos)
        self.create_service(Trigger, topics.TRIGGER_GUST.name, self._on_trigger_gust, qos_profile=service_qos)
        self.create_subscription(cv.message_class(topics.DIAGNOSTICS.type), topics.DIAGNOSTICS.name,
                                 self._on_diagnostics, qos.profile(topics.DIAGNOSTICS),
                                 event_callbacks=qos.subscription_events())
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._diag_window = (time.monotonic(), self._sim.state().time_s)
        self.get_logger().info(
            f"wing '{values['wing']}' {values['aero_model']} P={values['bending_modes']} Q={values['torsion_modes']}, "
            f"{values['rate_hz']} Hz, real_time_factor {values['real_time_factor']}, {self._sim.n_flaps} flap(s)")

    # ------------------------------------------------------------------ parameters
    def _on_set_parameters(self, params) -> SetParametersResult:
        """Validate the whole would-be parameter set; rebuild the model if needed (on this thread,
        between ticks); refuse with a reason if anything does not apply."""
        change = plan_change(self._values, {p.name: p.value for p in params})
        if not change.changed:
            return SetParametersResult(successful=True)
        reason = change.reason
        if reason is None and change.rebuild:
            reason = self._rebuild(change.new, change.changed)
        if reason is not None:
            self.get_logger().warning(f"parameter change refused: {reason}")
            return SetParametersResult(successful=False, reason=reason)
        self._values = change.new
        self._apply_live(change.new, change.changed)
        return SetParametersResult(successful=True)

    def _rebuild(self, new: dict, changed: set) -> str | None:
        """Build the model of the parameter set `new` and reset to rest on it; returns why it was not
        rebuilt (the running model is then untouched), or None."""
        try:
            sim = build_simulator(new)
        except Exception as exc:  # any failure to build leaves the running model untouched
            return f"model not rebuilt ({', '.join(sorted(changed & set(REBUILD_PARAMETERS)))}): {exc}"
        self._sim = sim
        self._error = None
        self._values = new
        self._rerun_recording.restart(new, sim)   # new modes and time from 0: a new recording, next file
        self._reset_inputs()
        self._collector.refreeze()       # the old model's reference cycles are freed
        self._model_changed()
        self.get_logger().info(f"model rebuilt for {sorted(changed)}; state reset to rest")
        return None

    def _apply_live(self, new: dict, changed: set) -> None:
        """Apply the accepted live changes of `changed` (the parameter set is already `new`)."""
        if changed & set(TURBULENCE_PARAMETERS):   # the generator restarts from its seed at this tick
            self._gust_input = GustInput(1.0 / new["rate_hz"], turbulence_spec(new), self._gust_input.gusts)
        if changed & set(PACING_PARAMETERS):
            old = self._pacer
            self._pacer = Pacer(new["rate_hz"], new["real_time_factor"], new["max_catchup_ticks"])
            self._pacer.overruns, self._pacer.resyncs = old.overruns, old.resyncs
            self._pacer.anchor(time.monotonic(), self._ticks)
        if changed & set(SENSOR_NOISE_PARAMETERS):
            self._sensors = SensorModel(self._sim.model, sensor_noise(new))
        if "publish_clock" in changed:
            self._set_clock_publisher(new["publish_clock"])
        if "airspeed_limits" in changed:
            lo, hi = new["airspeed_limits"]
            self._airspeed_target = float(np.clip(self._airspeed_target, lo, hi))

    def set_parameters_atomically(self, parameter_list):
        """rclpy's own refusal of an undeclared name reads 'undeclared parameter(s): []' (it loses the
        names); refuse it here naming them."""
        unknown = [p.name for p in parameter_list if not self.has_parameter(p.name)]
        if unknown:
            reason = (f"unknown parameter(s) {', '.join(unknown)}; wing_sim_node has: "
                      f"{', '.join(PARAMETER_TABLE)}")
            self.get_logger().warning(f"parameter change refused: {reason}")
            return SetParametersResult(successful=False, reason=reason)
        return super().set_parameters_atomically(parameter_list)

    def _set_clock_publisher(self, on: bool) -> None:
        if on and self._clock_pub is None:
            self._clock_pub = self.create_publisher(Clock, topics.CLOCK.name, qos.profile(topics.CLOCK),
                                                    event_callbacks=qos.publisher_events())
        elif not on and self._clock_pub is not None:
            self.destroy_publisher(self._clock_pub)
            self._clock_pub = None

    # ------------------------------------------------------------------ model state helpers
    @property
    def simulator(self):
        """The library Simulator this node steps (read-only use, e.g. by tests)."""
        return self._sim

    @property
    def ticks(self) -> int:
        return self._ticks

    @property
    def lockstep_timeouts(self) -> int:
        """Lockstep waits that ended without the command."""
        return self._lockstep.timeouts

    @property
    def _rerun(self):
        """The open rerun stream (None when the rerun parameter is off)."""
        return self._rerun_recording.stream

    @property
    def error(self) -> str | None:
        """Why the node is in ERROR (None when it is not)."""
        return self._error

    def _reset_inputs(self) -> None:
        u0 = float(self._values["initial_airspeed"])
        self._airspeed_target = u0
        self._airspeed = u0
        self._airspeed_rate = 0.0
        self._flap_command = np.zeros(self._sim.n_flaps)
        self._kick_pending = 0.0
        self._ticks = int(self._sim.state().ticks)
        self._lockstep.reset()
        if hasattr(self, "_sensors"):
            self._sensors.reset()
        self._gust_external = 0.0                    # the last accepted ~/gust, m/s
        self._gust_input = GustInput(1.0 / self._values["rate_hz"], turbulence_spec(self._values))

    def _model_changed(self) -> None:
        s_m, _, _ = self._sim.shape(2)
        self._span_m = float(s_m[-1])
        self._n_bending = int(self._values["bending_modes"])
        self._flap_limits = np.asarray(self._sim.flap_limits_rad, dtype=float).ravel()
        self._flutter_speed, self._divergence_speed = linear_stability_speeds(self._sim.model)
        self._sensors = SensorModel(self._sim.model, sensor_noise(self._values))
        self._state_messages = StateMessages(n_bending=self._n_bending, n_modes=self._sim.state().eta.size,
                                             n_flaps=self._sim.n_flaps, span_m=self._span_m)
        if hasattr(self, "_pacer"):
            self._pacer.anchor(time.monotonic(), self._ticks)
            self._restart_diag_window()

    # ------------------------------------------------------------------ inputs
    def take_commands(self, limit: int = MAX_TAKE_PER_CALL) -> int:
        """Take the queued command messages (at most `limit`, and for at most TAKE_BUDGET_PERIODS of
        a tick period), check and apply them in arrival order (per topic, topics in turn); count the messages lost before each
        (sequence gaps). What is left stays queued for the next call. Returns how many were taken."""
        return take_commands(self._commands, self.counters, limit, TAKE_BUDGET_PERIODS / self._values["rate_hz"])

    def _count_gap(self, gaps: SequenceGaps, dropped: str, info, handler, msg) -> None:
        """A command the executor took: count the messages lost before it (as take_commands), apply it."""
        lost = gaps.observe(info.get("publication_sequence_number"))
        if lost:
            setattr(self.counters, dropped, getattr(self.counters, dropped) + lost)
        handler(msg)

    def _refuse(self, what: str, kind: str, reason: str) -> None:
        getattr(self.counters, what)[kind] += 1
        self.get_logger().warning(f"refused {what} command ({reason}); last valid command kept "
                                  f"[{self.counters.rejected} refused so far]", throttle_duration_sec=1.0)

    def _on_airspeed(self, msg: Float64) -> None:
        value = cv.airspeed_from_msg(msg)
        kind, reason = check_airspeed(value, self._values["airspeed_limits"])
        if kind is not None:
            self._refuse("airspeed", kind, reason)
            return
        self.counters.accepted_airspeed += 1
        self._airspeed_target = value

    def _on_control_surfaces(self, msg: Float64MultiArray) -> None:
        self._accept_flaps(cv.control_surfaces_from_msg(msg))

    def _on_control_surfaces_stamped(self, msg: JointState) -> None:
        """A controller's command, stamped with the measurement it answers (lockstep waits for it)."""
        time_s, command = cv.control_surfaces_stamped_from_msg(msg)
        if not self._accept_flaps(command):
            return
        self._lockstep.answered(int(round(time_s * self._values["rate_hz"])), time.monotonic())

    def _accept_flaps(self, values) -> bool:
        """Check a flap command; keep it for the next tick (True) or refuse it (False, counted)."""
        kind, reason, command, saturated = check_flaps(values, self._sim.n_flaps, self._flap_limits)
        if kind is not None:
            self._refuse("flaps", kind, reason)
            return False
        if saturated:
            self.counters.flaps_saturated += 1
            self.get_logger().warning(f"flap command saturated to +-{self._flap_limits.tolist()} rad",
                                      throttle_duration_sec=1.0)
        self.counters.accepted_flaps += 1
        self._flap_command = command
        return True

    def _on_gust(self, msg: Float64) -> None:
        value = cv.gust_from_msg(msg)
        kind, reason = check_gust(value)
        if kind is not None:
            self._refuse("gust", kind, reason)
            return
        self.counters.accepted_gust += 1
        self._gust_external = value
    def _on_recorder_progress(self, msg) -> None:
        report = cv.recorder_progress_from_msg(msg)
        written = None if report.written_time_s is None else round(report.written_time_s * self._values["rate_hz"])
        self._recorders.report(report.source, written, time.monotonic(), self._ticks)

    def _ticks_allowed(self, n: int, now: float) -> int:
        """At most n ticks; when free running, none before the recorders' (and a lockstep
        controller's) subscriptions have matched, and no more than the recorders' window allows."""
        if not self._pacer.free_running:
            return n
        recorders, lockstep = self._recorders.recorders(now), bool(self._values["lockstep"])
        patience = max(DEFAULT_MATCH_PATIENCE_S, self._values["lockstep_timeout_s"] if lockstep else 0.0)
        if not self._match_wait.ready((recorders, lockstep), lambda: self._matched(recorders, lockstep), now, patience):
            return 0
        room = self._recorders.allowed(self._ticks, now)
        return n if room is None else min(n, room)

    def _matched(self, recorders: int, lockstep: bool) -> bool:
        """Writer-side matching: every per-tick publisher has matched every subscription this node's
        discovery knows of (and at least one per recorder heard: other subscribers, e.g. a driver's,
        must not stand in for a recorder), and so has the wing-shape publisher (a recorder subscribes
        to it first, so that its subscription is known by the time its per-tick ones are); in lockstep
        the controller's sensor topics have a subscriber and its command publisher is seen."""
        for e in topics.PER_TICK_TOPICS:
            pub = self._pub.get(e.name)
            if pub is not None and pub.get_subscription_count() < max(recorders, self.count_subscribers(pub.topic_name)):
                return False
        shape = self._pub.get(topics.WING_SHAPE.name)     # not every recorder records it: only those seen
        if shape is not None and shape.get_subscription_count() < self.count_subscribers(shape.topic_name):
            return False
        sensors = (topics.TIP_IMU, topics.ROOT_LOADS, topics.APPLIED_INPUTS)
        return not lockstep or (self._stamped.get_publisher_count() > 0
                                and all(self._pub[e.name].get_subscription_count() > 0 for e in sensors))

    # ------------------------------------------------------------------ services
    def _on_reset(self, request, response):
        self._sim.reset()
        self._error = None
        self._reset_inputs()
        self._pacer.anchor(time.monotonic(), self._ticks)
        self._restart_diag_window()
        response.success, response.message = True, f"reset to rest at {self._airspeed} m/s"
        self.get_logger().info(response.message)
        return response

    def _on_pause(self, request, response):
        was = self._paused
        self._paused = bool(request.data)
        if was and not self._paused:
            self._pacer.anchor(time.monotonic(), self._ticks)   # resume without a catch-up burst
        if was != self._paused:
            self._restart_diag_window()
        response.success = True
        response.message = "paused" if self._paused else "running"
        return response

    def _on_kick(self, request, response):
        if self._error is not None:
            response.success, response.message = False, f"in ERROR ({self._error}); call ~/reset first"
            return response
        self._kick_pending = float(self._values["kick_tip_velocity"])
        response.success = True
        response.message = f"tip-velocity kick of {self._kick_pending} m/s at the next tick; {self._airspeed_status()}"
        return response

    def _on_trigger_gust(self, request, response):
        if self._error is not None:
            response.success, response.message = False, f"in ERROR ({self._error}); call ~/reset first"
            return response
        gust = OneMinusCosineGust(float(self._values["gust_amplitude_mps"]), float(self._values["gust_gradient_m"]),
                                  start_s=self._sim.time_s)
        self._gust_input.add_gust(gust)
        response.success = True
        response.message = (f"1-cos gust of {gust.amplitude_mps} m/s, gradient {gust.gradient_m} m, from "
                            f"t = {gust.start_s:.3f} s")
        return response

    def _airspeed_status(self) -> str:
        """The airspeed now, and whether (and how long) it is still slewing toward the command."""
        now, target, rate = self._airspeed, self._airspeed_target, self._values["airspeed_slew_rate"]
        if abs(target - now) < 1e-9 or rate <= 0:
            return f"airspeed {now:.2f} m/s"
        return (f"airspeed {now:.2f} m/s, still slewing to {target:.2f} m/s at {rate:g} m/s^2 "
                f"({abs(target - now) / rate:.1f} s of simulated time to go)")

    # ------------------------------------------------------------------ stepping
    def tick(self) -> bool:
        """Advance the model by one tick (1/rate_hz s) with the current commands and publish.
        Returns False (and enters ERROR) if the model cannot go on."""
        sim = self._sim
        dt = 1.0 / self._values["rate_hz"]
        previous = self._airspeed
        self._airspeed = slew(previous, self._airspeed_target, self._values["airspeed_slew_rate"] * dt)
        self._airspeed_rate = (self._airspeed - previous) / dt
        kick = self._kick_pending
        self._kick_pending = 0.0
        t0 = tick_start = time.perf_counter()
        c0 = time.thread_time() if self.timing is not None else 0.0
        try:
            if kick:
                sim.kick(tip_velocity_mps=kick)
            gusts = self._gust_input
            if gusts.active:                       # turbulence and 1-cos gusts on the simulator's clock
                gusts.ticks = sim.ticks
                sim.step(self._airspeed, self._flap_command, gusts.pair(self._airspeed, self._gust_external))
            else:
                sim.step(self._airspeed, self._flap_command, self._gust_external)
            step_s = time.perf_counter() - t0     # Simulator.step alone; reading the state out is publishing
            step_cpu_s = time.thread_time() - c0 if self.timing is not None else 0.0
            st = sim.state()
            reading = self._sensors.measure(sim)     # every tick: the noise sequence follows the ticks
        except Exception as exc:  # the model refused to go on: hold in ERROR, never crash
            self._enter_error(f"model step failed: {type(exc).__name__}: {exc}")
            return False
        self._step_stats.add(step_s)
        self._ticks += 1
        if not st.valid:
            self._enter_error(st.reason or "model state invalid")
        if not state_is_finite(st):          # never publish NaN/inf: the tick is counted, not sent
            self.withheld_ticks += 1
            self._enter_error(st.reason or "non-finite model state")
            return False
        if self._ticks % self._values["state_decimation"] == 0 or self._error:
            self._publish_state(st, kick, reading)
        if self._clock_pub is not None:
            self._clock_pub.publish(self._state_messages.clock(st.time_s))
        rate = self._values["shape_rate_hz"]
        if rate > 0 and self._ticks % max(1, round(self._values["rate_hz"] / rate)) == 0:
            s_m, v_m, _ = sim.shape(int(self._values["shape_points"]))
            self._pub[topics.WING_SHAPE.name].publish(cv.wing_shape_msg(st.time_s, s_m, v_m))
        if self._rerun is not None:          # buffered; draws the 3D wing at its own rate
            self._rerun_recording.log_tick(st, sim.gust_mps, self._gust_input)
        if self.timing is not None:
            self.timing.step_s.append(step_s)
            self.timing.step_cpu_s.append(step_cpu_s)
            self.timing.tick_s.append(time.perf_counter() - tick_start)
            self.timing.tick_cpu_s.append(time.thread_time() - c0)
        return self._error is None

    def _publish_state(self, st, kick: float, reading) -> None:
        self._state_messages.publish(self._pub, st, reading, self._sensors.noise, airspeed_mps=self._airspeed,
                                     airspeed_rate_mps2=self._airspeed_rate, flap_command_rad=self._flap_command,
                                     kick_mps=kick, gust_mps=self._sim.gust_mps)
        self._lockstep.published(self._ticks, time.monotonic())

    def _enter_error(self, reason: str) -> None:
        if self._error is None:
            self._error = reason
            self.get_logger().error(f"simulation halted: {reason}; call ~/reset to continue")
            self.publish_diagnostics()

    # ------------------------------------------------------------------ diagnostics
    def diagnostic_values(self) -> tuple[int, str, dict]:
        """(level, message, values) of the current /diagnostics status."""
        st = self._sim.state()
        now = time.monotonic()
        wall0, sim0 = self._diag_window
        achieved = (st.time_s - sim0) / (now - wall0) if now > wall0 else float("nan")
        self._diag_window = (now, st.time_s)
        p50, p99, pmax = (1e6 * x for x in self._step_stats.percentiles())
        l50, l99, lmax = (1e3 * x for x in self._lag_stats.percentiles())
        values = {
            "sim_time_s": st.time_s, "ticks": self._ticks, "rate_hz": self._values["rate_hz"],
            "real_time_factor_set": self._values["real_time_factor"], "real_time_factor": achieved,
            "step_time_us_p50": p50, "step_time_us_p99": p99, "step_time_us_max": pmax,
            "lag_ms_p50": l50, "lag_ms_p99": l99, "lag_ms_max": lmax,
            "overruns": self._pacer.overruns, "schedule_resyncs": self._pacer.resyncs,
            "recorders": self._recorders.recorders(now), "recorder_waits": self._recorders.waits,
            "stale_recorders": self._recorders.stale_recorders,
            "match_wait_max_s": round(self._match_wait.waited_s, 3), "match_wait_gave_up": self._match_wait.gave_up,
            "paused": self._paused, "model_valid": self._error is None, "error": self._error or "",
            "airspeed_mps": self._airspeed, "airspeed_command_mps": self._airspeed_target,
            "linear_flutter_speed_mps": self._flutter_speed, "linear_divergence_speed_mps": self._divergence_speed,
            "flutter_margin": (self._flutter_speed - self._airspeed) / self._flutter_speed,
            "withheld_ticks": self.withheld_ticks, **self._identity.as_values(),
            "lockstep": bool(self._values["lockstep"]), "lockstep_timeouts": self.lockstep_timeouts,
        }
        c50, c99, cmax = (1e3 * x for x in self._lockstep.latency.percentiles())
        values.update(command_latency_ms_p50=c50, command_latency_ms_p99=c99, command_latency_ms_max=cmax)
        values.update(self.counters.as_values())
        values.update(self.gc_pauses.as_values())
        values = {k: finite_or_none(v) for k, v in values.items()}
        pacing = self._pacing.verdict(float(self._values["real_time_factor"]), not self._paused and self._error is None,
                                      achieved, now - wall0)
        level, message = status(self._error, pacing, self.counters.rejected, self._airspeed, self._flutter_speed,
                                self._paused)
        self._step_stats.clear()
        self._lag_stats.clear()
        self._lockstep.latency.clear()
        self.gc_pauses.clear()
        return level, message, values

    def _restart_diag_window(self) -> None:
        """Pause, resume, reset and rebuild start a new achieved-rate window (no false pacing alarm)."""
        self._diag_window = (time.monotonic(), self._sim.state().time_s)

    def publish_diagnostics(self) -> None:
        level, message, values = self.diagnostic_values()
        t = self._sim.state().time_s
        self._pub[topics.DIAGNOSTICS.name].publish(cv.diagnostics_msg(t, level, message, values, node_name=self.get_name()))
        if self._rerun is not None:
            self._rerun.log_diagnostics(t, dict(values, level=level))   # 'none' values are skipped

    def destroy_node(self):
        if getattr(self, "_rerun_recording", None) is not None:
            self._rerun_recording.finish()
        return super().destroy_node()

    # ------------------------------------------------------------------ the loop
    def request_stop(self) -> None:
        """Make `run` return after the current wake-up."""
        self._stop = True

    def _on_diagnostics(self, msg) -> None:
        """/diagnostics from the graph: a status with this node's fully-qualified name from another
        instance means a second node of the same name is running. The younger one (later
        `started_unix_s`; ties: the larger instance id) is the duplicate (`duplicate` set); the older
        one logs a warning and goes on."""
        for record in cv.diagnostics_from_msg(msg):
            other = self._identity.other(record.values)
            if other is None:
                continue
            older = other[1]
            if older and self.duplicate is None:
                self.duplicate = self._identity.duplicate_message(*other)
                self.get_logger().warning(self.duplicate)
            elif not older:
                self.get_logger().warning(self._identity.duplicate_message(*other), throttle_duration_sec=10.0)

    def _command_arrived(self) -> bool:
        """Lockstep: the stamped command answering the last published tick is here (or no tick ran yet)."""
        return self._lockstep.arrived(self._ticks)

    def _lockstep_deadline(self, now: float) -> float:
        return self._lockstep.deadline(now, self._values["lockstep_timeout_s"])

    def _lockstep_due(self, now: float) -> int:
        """Lockstep: 1 tick when the command answering the last tick arrived or the wait timed out
        (counted in lockstep_timeouts; the last command is then kept, with a warning), else 0."""
        n, timed_out = self._lockstep.due(now, self._ticks, self._values["lockstep_timeout_s"])
        if timed_out:
            self.get_logger().warning(f"lockstep: no command for tick {self._ticks} within "
                                      f"{self._values['lockstep_timeout_s']} s; stepping with the last one "
                                      f"[{self.lockstep_timeouts} timeouts]", throttle_duration_sec=1.0)
        return n

    def run(self, until=None) -> None:
        """Serve callbacks and run due ticks until shutdown, `request_stop()`, or `until(node)` is true
        (checked after every wake-up). Returns normally on SIGINT/SIGTERM (rclpy's handlers).

        If an older node of the same fully-qualified name shows itself (its /diagnostics status)
        during the first DUPLICATE_WATCH_S of the run, this one sets `refused` and returns (run_node
        exits 2); later it only logs the warning (`duplicate`)."""
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        poll = ExecutorPoll()
        if not getattr(self, "_priority_set", False):
            self._priority_set = True
            self._dds_priority = enter_realtime(self._values["realtime_priority"], self.get_logger().warning)
        self._raise_dds_threads()
        self._sim.warm_up()              # numba's code loaded now, not at the first tick
        self._sensors.warm_up(self._airspeed)
        self._collector.enter()          # start-up heap frozen, no automatic collection in the loop
        self.gc_pauses.install()
        self._pacer.anchor(time.monotonic(), self._ticks)
        self._restart_diag_window()
        next_diag = time.monotonic()
        watch_until = next_diag + DUPLICATE_WATCH_S
        try:
            while self.context.ok() and not self._stop:
                now = time.monotonic()
                if self.duplicate and now < watch_until:
                    self.refused = self.duplicate
                    break
                wake = self._next_wake_s(now, next_diag)
                if self._paced():                # sleep to the next tick; the executor every EXECUTOR_POLL_S
                    if poll.due(now):
                        executor.spin_once(timeout_sec=0.0)
                    time.sleep(max(0.0, wake - time.monotonic()))
                else:
                    if wake == float("inf") and self._ticks_allowed(1, now) == 0:
                        wake = now + 0.001       # held by a recorder (backpressure): wait for its progress
                    executor.spin_once(timeout_sec=max(0.0, wake - now) if wake != float("inf") else 0.0)
                taken = self.take_commands()
                now = time.monotonic()
                if not self._paused and self._error is None:
                    n = self._ticks_allowed(self._lockstep_due(now) if self._values["lockstep"]
                                            else self._pacer.due(now, self._ticks), now)
                    every = FREE_RUN_TAKE_TICKS if self._pacer.free_running and not self._values["lockstep"] else 1
                    for k in range(n):
                        if k and (taken or k % every == 0):
                            taken = self.take_commands()   # catching up: commands are still served
                        if not self.context.ok() or not self.tick():
                            break
                        done = time.monotonic()
                        scheduled = self._pacer.scheduled_s(self._ticks)
                        self._lag_stats.add(max(0.0, done - scheduled) if not self._pacer.free_running else 0.0)
                        if self.timing is not None:
                            self.timing.done_s.append(done)
                            self.timing.scheduled_s.append(scheduled)
                            self.timing.batch.append(n)
                if now >= next_diag:
                    self.publish_diagnostics()
                    self._raise_dds_threads()      # threads DDS started since (new participants)
                    next_diag = now + 1.0 / self._values["diagnostics_rate_hz"]
                now = time.monotonic()
                self._collector.idle(now, self._next_wake_s(now, next_diag))
                if until is not None and until(self):
                    break
        except (ExternalShutdownException, KeyboardInterrupt):
            pass
        except Exception:
            if self.context.ok():
                raise
            # a signal shut the context down mid-tick (rclpy's handler): the publish failed; just stop
        finally:
            self.gc_pauses.remove()
            self._collector.exit()
            executor.remove_node(self)
            executor.shutdown(timeout_sec=0.1)

    def _raise_dds_threads(self) -> None:
        """Under realtime_priority P the DDS threads of this process run SCHED_FIFO at P - 1: above
        every ordinary process, so that one holding a writer mutex the stepping thread waits for is
        not preempted (priority inversion), and below the stepping thread. The threads are looked
        at again only when their number changed (new participants start threads)."""
        if self._dds_priority:
            count = thread_count()
            if count == self._dds_threads_seen:
                return
            self._dds_threads_seen = count
            changed = set_thread_priority(self._dds_priority)
            if changed:
                self.get_logger().info(f"{changed} DDS thread(s) put under SCHED_FIFO {self._dds_priority}")

    def _paced(self) -> bool:
        """Whether the loop steps on the wall-clock schedule now (not paused, in ERROR, in lockstep or
        free running): it then sleeps between ticks instead of waiting in the executor."""
        return not (self._paused or self._error is not None or self._values["lockstep"]
                    or self._pacer.free_running)

    def _next_wake_s(self, now: float, next_diag: float) -> float:
        """Wall time (monotonic s) of the loop's next duty: the next tick when stepping in real time
        (free running: infinity, no wait; in lockstep the arrival of the awaited command), else the
        next command poll; never past the next status."""
        if self._paused or self._error is not None:
            return min(next_diag, now + POLL_WHILE_IDLE_S)
        if self._values["lockstep"] and not self._command_arrived():
            # lockstep: wait for the command answering the last tick (a callback ends the wait) or its timeout
            return min(next_diag, now + POLL_WHILE_IDLE_S, self._lockstep_deadline(now))
        if self._pacer.free_running:
            return float("inf")
        return min(next_diag, self._pacer.next_deadline_s(self._ticks))


def run_node(args=None) -> int:
    """Run the node until SIGINT/SIGTERM; returns the exit code (2: refused parameters or wing)."""
    try:
        rclpy.init(args=sys.argv if args is None else args)
    except Exception as exc:  # rcl refused the ROS arguments (e.g. a parameter file it cannot parse)
        print(f"wing_sim_node: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    node = None
    try:
        node = WingSimNode()
        node.run()
        if node.refused:
            print(f"wing_sim_node: {node.refused}", file=sys.stderr)
            return 2
        return 0
    except (ExternalShutdownException, KeyboardInterrupt):
        return 0
    except Exception as exc:  # bad parameters / wing file: one clear line, non-zero exit
        if not rclpy.ok():
            return 0          # shut down by a signal while starting
        print(f"wing_sim_node: {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def main(args=None) -> int:
    """Entry point of `wing_sim_node` (ROS arguments: --ros-args --params-file config/wing_sim.yaml).

    After the node, its publishers and the ROS context are shut down, the process ends with
    os._exit: the interpreter's own teardown of the numerical and DDS libraries takes 0.3-1 s on
    this machine and would break the 1 s stop budget; nothing of ours is left to flush by then."""
    argv = list(sys.argv if args is None else args)
    code = command_line(argv)
    if code is not None:
        return code
    code = run_node(argv)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    sys.exit(main())
