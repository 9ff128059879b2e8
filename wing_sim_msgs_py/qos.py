"""QoS profile of each wing_sim topic (keys are `topics.Endpoint.qos`).

- command: RELIABLE, KEEP_LAST 1000, VOLATILE: 0.1 s of a 10 kHz flood, so that a node that takes
  its commands every tick never overflows its reader history; what is lost anyway shows as a gap in
  the publication sequence numbers and is counted (docs/ros_interface.md "Inputs").
- service: the node's services' request queues, RELIABLE KEEP_LAST 1000 (a burst of calls from many
  clients is queued, not overwritten; rclpy's default is 10).
- state: RELIABLE, KEEP_LAST 1000 (1 s of history at 1 kHz: a recorder that falls behind under load
  catches up instead of losing samples; ~1 MB per topic). A RELIABLE writer also serves
  BEST_EFFORT readers (e.g. a sensor-data subscriber in PlotJuggler).
- shape: RELIABLE, KEEP_LAST 50 (published at a lower rate; deep enough for a recorder under load).
- diagnostics: RELIABLE, KEEP_LAST 10 (what diagnostic_aggregator and rqt expect).
- clock: RELIABLE, KEEP_LAST 10 (rclpy's time source needs only the latest; a recorder wants them all).
- recording: what a recorder/probe subscribes with: RELIABLE, KEEP_LAST 2000.
- progress: a recorder's progress reports (~/recorder_progress): RELIABLE, KEEP_LAST 10.

`publisher_events()` / `subscription_events()`: the QoS-event callbacks of the per-tick endpoints
of the node and the controller: none. rclpy's defaults (a warning on an incompatible QoS or type)
add two event waitables per endpoint that every executor round rebuilds into its wait set: with 12
endpoints one wake-up costs 350 us instead of 177 us (SCHED_FIFO, this machine), and a lockstep
tick takes one or two such rounds in each process.
"""
from __future__ import annotations

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["PROFILES", "profile", "COMMAND", "SERVICE", "STATE", "SHAPE", "DIAGNOSTICS", "CLOCK", "RECORDING",
           "PROGRESS", "publisher_events", "subscription_events"]


def _reliable(depth: int) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


COMMAND = _reliable(1000)
SERVICE = _reliable(1000)
STATE = _reliable(1000)
SHAPE = _reliable(50)
DIAGNOSTICS = _reliable(10)
CLOCK = _reliable(10)
RECORDING = _reliable(2000)
PROGRESS = _reliable(10)

PROFILES = {"command": COMMAND, "service": SERVICE, "state": STATE, "shape": SHAPE, "diagnostics": DIAGNOSTICS,
            "clock": CLOCK, "recording": RECORDING, "progress": PROGRESS, "default": _reliable(10)}


def profile(key_or_endpoint) -> QoSProfile:
    """The QoS profile for a key of PROFILES or for a `topics.Endpoint`."""
    key = getattr(key_or_endpoint, "qos", key_or_endpoint)
    try:
        return PROFILES[key]
    except KeyError:
        raise ValueError(f"qos: unknown profile {key!r}; known: {sorted(PROFILES)}") from None


def publisher_events() -> PublisherEventCallbacks:
    """`event_callbacks` of a per-tick publisher: no QoS-event handlers (module docstring)."""
    return PublisherEventCallbacks(use_default_callbacks=False)


def subscription_events() -> SubscriptionEventCallbacks:
    """`event_callbacks` of a per-tick subscription: no QoS-event handlers (module docstring)."""
    return SubscriptionEventCallbacks(use_default_callbacks=False)
