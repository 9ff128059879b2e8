"""wing_sim_controller: a discrete controller file (wing-sim control design) in a ROS 2 loop with wing_sim_node.

Subscribes to the wing node's `~/tip_imu`, `~/root_loads` and `~/applied_inputs` (for the airspeed
of a gain-scheduled controller); when all three of one tick (same stamp) are in, it runs one
controller step on the `sensors.SENSOR_NAMES` channels and publishes the command on the wing
node's `~/control_surfaces_stamped`, stamped with that tick, so that a wing node in `lockstep`
steps the next tick with it (docs/ros_interface.md). The first part of a tick to wake the executor
also takes the parts already waiting on the other two subscriptions: one executor round per tick,
not one per message (each round costs a wake-up and the rebuilding of rclpy's wait set, the larger
part of a lockstep tick); for the same reason these endpoints have no QoS-event handlers
(`qos.publisher_events`). Off (`~/enable` false, or parameter
`enabled` false at start-up): zero commands, still one per tick; switching on resets the
controller state. Diagnostics on /diagnostics (`<node>: controller`): commands sent, enabled,
compute time, saturated commands, incomplete ticks dropped.

Parameters: `controller_file` (path, required), `wing_node` (name of the wing node, default
`wing_sim`), `enabled` (default true), `realtime_priority` (SCHED_FIFO priority of the loop and,
one lower, of its DDS threads; 0 = normal scheduling, the default; needs root or CAP_SYS_NICE).

The loop keeps Python's cyclic garbage collector out of the ticks as the wing node does
(`wing_sim.realtime.collector.RealtimeCollector`: start-up heap frozen, collections between ticks,
bounded garbage); its pauses are in the diagnostics (`gc_collections_genN`, `gc_pause_ms_max_genN`).
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import SetBool

from wing_sim.control.controller import load_controller
from wing_sim.realtime.collector import GcPauses, RealtimeCollector
from wing_sim.realtime.pacing import RingStats, enter_realtime, set_thread_priority
from wing_sim_msgs_py import conversions as cv
from wing_sim_msgs_py import qos, topics

__all__ = ["ControllerNode", "main"]

_PARTS = ("imu", "loads", "inputs")
MAX_TAKE_PER_WAKE = 100      # rounds of takes per wake-up (a backlog is served, services are not starved)


class ControllerNode(Node):
    """The controller node (module docstring). Construct after rclpy.init(); spin it."""

    def __init__(self, node_name: str = topics.CONTROLLER_NODE_NAME, **node_kwargs):
        super().__init__(node_name, **node_kwargs)
        path = self.declare_parameter("controller_file", "").value
        wing = self.declare_parameter("wing_node", topics.NODE_NAME).value
        self.enabled = bool(self.declare_parameter("enabled", True).value)
        self.realtime_priority = int(self.declare_parameter("realtime_priority", 0).value)
        if not 0 <= self.realtime_priority <= 99:
            raise ValueError(f"realtime_priority: must be 0..99, got {self.realtime_priority}")
        if not path:
            raise ValueError("controller_file: the parameter is required (a .npz from wing-sim control design)")
        self.controller = load_controller(path)
        self._pending: dict[int, dict] = {}
        self.commands_sent = 0
        self.saturated = 0
        self.dropped = 0
        self._compute = RingStats()
        self.gc_pauses = GcPauses()
        self.last_answer_s = -float("inf")      # monotonic wall time of the last command sent
        name = lambda e: topics.fully_qualified(e, wing, self.get_namespace())
        self._pub = self.create_publisher(JointState, name(topics.CONTROL_SURFACES_STAMPED),
                                          qos.profile(topics.CONTROL_SURFACES_STAMPED),
                                          event_callbacks=qos.publisher_events())
        self._diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS.name, qos.profile(topics.DIAGNOSTICS),
                                           event_callbacks=qos.publisher_events())
        self._subs = {}
        for part, (kind, endpoint) in zip(_PARTS, ((Imu, topics.TIP_IMU), (WrenchStamped, topics.ROOT_LOADS),
                                                    (JointState, topics.APPLIED_INPUTS))):
            self._subs[part] = self.create_subscription(kind, name(endpoint), lambda msg, p=part: self._on_part(p, msg),
                                                        qos.profile(endpoint), event_callbacks=qos.subscription_events())
        self.create_service(SetBool, topics.ENABLE.name, self._on_enable)
        self.create_timer(1.0, self.publish_diagnostics)
        self.get_logger().info(f"controller {path}: {self.controller.n_states} states, {1 / self.controller.dt_s:g} Hz, "
                               f"schedule {self.controller.schedule}; wing node '{wing}'; "
                               f"{'enabled' if self.enabled else 'disabled'}")

    def _on_enable(self, request, response):
        if bool(request.data) and not self.enabled:
            self.controller.reset()
        self.enabled = bool(request.data)
        response.success, response.message = True, "enabled" if self.enabled else "disabled (zero commands)"
        return response

    def _on_part(self, part: str, msg) -> None:
        """A part woke the executor: keep it, then take what is already waiting on all three."""
        self._keep(part, msg)
        for _ in range(MAX_TAKE_PER_WAKE):
            taken = False
            for other, sub in self._subs.items():
                with sub.handle:
                    item = sub.handle.take_message(sub.msg_type, sub.raw)
                if item is not None:
                    taken = True
                    self._keep(other, item[0])
            if not taken:
                break

    def _keep(self, part: str, msg) -> None:
        """File one part under its stamp; a complete tick is answered (older incomplete ones dropped)."""
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        parts = self._pending.setdefault(stamp_ns, {})
        parts[part] = msg
        if len(parts) == len(_PARTS):
            del self._pending[stamp_ns]
            stale = [k for k in self._pending if k < stamp_ns]
            self.dropped += len(stale)
            for k in stale:
                del self._pending[k]
            self._answer(stamp_ns, parts)

    def _answer(self, stamp_ns: int, parts: dict) -> None:
        start = time.perf_counter()
        imu = cv.tip_imu_from_msg(parts["imu"])
        moment = cv.root_loads_from_msg(parts["loads"]).root_bending_moment_nm
        airspeed = cv.applied_inputs_from_msg(parts["inputs"]).airspeed_mps
        y = np.array([imu.linear_acceleration_mps2[2], imu.angular_velocity_rad_s[0], imu.angular_velocity_rad_s[1],
                      moment])
        n_out = len(self.controller.output_names)
        if self.enabled and np.all(np.isfinite(y)):
            command = self.controller.step(y, airspeed)
            self.saturated += int(np.any(np.abs(command) >= self.controller.command_limit_rad))
        else:
            command = np.zeros(n_out)
        self._pub.publish(cv.control_surfaces_stamped_msg(stamp_ns * 1e-9, command))
        self.commands_sent += 1
        self._compute.add(time.perf_counter() - start)
        self.last_answer_s = time.monotonic()

    def publish_diagnostics(self) -> None:
        p50, p99, pmax = (1e6 * x for x in self._compute.percentiles())
        values = {"enabled": self.enabled, "commands_sent": self.commands_sent, "saturated_commands": self.saturated,
                  "incomplete_ticks_dropped": self.dropped, "compute_time_us_p50": p50, "compute_time_us_p99": p99,
                  "compute_time_us_max": pmax, "controller_states": self.controller.n_states,
                  "design_airspeed_mps": self.controller.design_airspeed_mps, "schedule": self.controller.schedule,
                  **self.gc_pauses.as_values()}
        self.gc_pauses.clear()
        msg = cv.diagnostics_msg(0.0, cv.OK, "enabled" if self.enabled else "disabled", values, node_name=self.get_name())
        msg.status[0].name = f"{self.get_name()}: controller"
        self._diag.publish(msg)


def spin(node: ControllerNode, executor) -> None:
    """Serve the node until shutdown: under `realtime_priority` (SCHED_FIFO, DDS threads one lower),
    with the cyclic collector kept between ticks (`RealtimeCollector.idle`). In real time the next
    tick's sensors come about one controller period after an answer, so a collection (0.01-0.5 ms)
    is made only right after one; in lockstep as fast as possible the next tick waits for it, once
    a second at most (and once every 10 s at the latest when no tick comes at all)."""
    dds_priority = enter_realtime(node.realtime_priority, node.get_logger().warning)
    if dds_priority:
        set_thread_priority(dds_priority)
    collector = RealtimeCollector()
    collector.enter()
    node.gc_pauses.install()
    try:
        while rclpy.ok(context=node.context):
            executor.spin_once(timeout_sec=0.1)
            now = time.monotonic()
            collector.idle(now, max(now, node.last_answer_s + node.controller.dt_s))
    finally:
        node.gc_pauses.remove()
        collector.exit()


def main(args=None) -> int:
    """Entry point of `wing_sim_controller` (--ros-args -p controller_file:=FILE.npz)."""
    rclpy.init(args=sys.argv if args is None else args)
    node, code = None, 0
    try:
        node = ControllerNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        spin(node, executor)
    except (ExternalShutdownException, KeyboardInterrupt):
        pass
    except Exception as exc:  # bad parameters / controller file: one clear line, non-zero exit
        if rclpy.ok():
            print(f"wing_sim_controller: {exc}", file=sys.stderr)
            code = 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    main()
