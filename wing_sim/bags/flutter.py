"""Flight-flutter-test identification on a recorded run (`wing-sim bag flutter`; no rclpy).

Reads ~/tip_state (tip twist and deflection) and ~/applied_inputs (airspeed given to the model,
kicks) of a bag, takes the kick instants from the inputs (the ticks whose `kick` joint is not zero),
and runs wing_sim.analysis.flight_flutter on the windows between them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wing_sim.analysis.flight_flutter import FlutterEstimate, flight_flutter
from wing_sim.bags.losses import stamp_gaps
from wing_sim_msgs_py import topics

__all__ = ["RampRecord", "ramp_record", "bag_flutter", "plot_damping"]


@dataclass(frozen=True)
class RampRecord:
    """Tip twist (rad) and deflection (m), airspeed (m/s) at the same stamps (s), kick instants (s)."""

    time_s: np.ndarray
    tip_twist_rad: np.ndarray
    tip_deflection_m: np.ndarray
    airspeed_mps: np.ndarray
    kick_times_s: np.ndarray


def ramp_record(bag) -> RampRecord:
    """The ramp of a bag (the last run if the stamps restart). Raises ValueError naming what is
    missing, or how many samples the stamps lack (the windows need every tick)."""
    from wing_sim.bags.reading import find_topic, read_messages
    from wing_sim_msgs_py import conversions as cv

    names = {e: find_topic(bag, e) for e in (topics.TIP_STATE, topics.APPLIED_INPUTS)}
    for endpoint, name in names.items():
        if name is None:
            raise ValueError(f"bag: no {endpoint.name} topic (bag flutter needs tip_state and applied_inputs)")
    tip, inputs = {}, {}
    for topic, _, _, msg in read_messages(bag, list(names.values())):
        if topic == names[topics.TIP_STATE]:
            s = cv.tip_state_from_msg(msg)
            tip[round(s.time_s * 1e9)] = (s.tip_twist_rad, s.tip_deflection_m)
        else:
            a = cv.applied_inputs_from_msg(msg)
            inputs[round(a.time_s * 1e9)] = (a.airspeed_mps, a.kick_mps)
    stamps = np.array(sorted(set(tip) & set(inputs)), dtype=np.int64)
    if stamps.size < 100:
        raise ValueError(f"bag: {stamps.size} ticks with both tip_state and applied_inputs; bag flutter needs a ramp")
    restarts = np.flatnonzero(np.diff(stamps) <= 0)
    stamps = stamps[restarts[-1] + 1:] if restarts.size else stamps
    t = stamps * 1e-9
    gaps = stamp_gaps(t)
    if gaps.missing:
        raise ValueError(f"bag: {gaps.missing} ticks missing in {gaps.gaps} gaps (longest {gaps.longest_s * 1e3:.0f} ms); "
                         "the free-decay windows need every tick")
    twist, deflection = np.array([tip[k] for k in stamps]).T
    airspeed, kick = np.array([inputs[k] for k in stamps]).T
    return RampRecord(t, twist, deflection, airspeed, t[kick != 0.0])


def bag_flutter(bag, **options) -> tuple[FlutterEstimate, RampRecord]:
    """Flutter speed estimate of a recorded kicked ramp (options: wing_sim.analysis.flight_flutter)."""
    rec = ramp_record(bag)
    if rec.kick_times_s.size < 3:
        raise ValueError(f"bag: {rec.kick_times_s.size} kicks in ~/applied_inputs; bag flutter needs kicks along a ramp")
    est = flight_flutter(rec.time_s, [rec.tip_twist_rad, rec.tip_deflection_m], rec.airspeed_mps, rec.kick_times_s,
                         **options)
    return est, rec


def plot_damping(est: FlutterEstimate, path, title: str = "", linear_flutter_speed_mps: float | None = None) -> None:
    """Damping ratio and frequency of the tracked mode vs airspeed, the fit and the estimate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    w = [x for x in est.windows if np.isfinite(x.damping_ratio)]
    u = np.array([x.airspeed_mps for x in w])
    used = np.isin(u, est.fit_airspeeds_mps)
    fig, (ax_z, ax_f) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    ax_z.plot(u[used], [x.damping_ratio for x, k in zip(w, used) if k], "o", color="C0", label="fitted windows")
    ax_z.plot(u[~used], [x.damping_ratio for x, k in zip(w, used) if not k], "o", mfc="none", color="C0",
              label="other windows")
    if np.isfinite(est.flutter_speed_mps):
        grid = np.linspace(min(est.fit_airspeeds_mps), max(max(est.fit_airspeeds_mps), est.flutter_speed_mps), 50)
        ax_z.plot(grid, np.polyval(est.fit_coefficients, grid), "-", color="C1", label="fit")
        two_sigma = 2 * est.flutter_speed_std_mps
        ax_z.axvspan(est.flutter_speed_mps - two_sigma, est.flutter_speed_mps + two_sigma, color="C1", alpha=0.2,
                     label=f"estimate {est.flutter_speed_mps:.2f} ± {two_sigma:.2f} m/s (2σ)")
    if linear_flutter_speed_mps is not None:
        for ax in (ax_z, ax_f):
            ax.axvline(linear_flutter_speed_mps, color="k", ls="--", lw=0.8)
        ax_z.plot([], [], "k--", lw=0.8, label=f"linear flutter speed {linear_flutter_speed_mps:.2f} m/s")
    ax_z.axhline(0.0, color="grey", lw=0.6)
    ax_z.set_ylabel("damping ratio of the critical mode")
    ax_z.legend(fontsize=7)
    ax_f.plot(u, [x.frequency_rad_s for x in w], "s", color="C2")
    ax_f.set_ylabel("frequency (rad/s)")
    ax_f.set_xlabel("airspeed (m/s), mean over the window between kicks")
    ax_z.set_title(title or "flutter identified from the recording (matrix pencil between kicks)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
