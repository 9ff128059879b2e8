"""What the running simulation's /diagnostics status says (no ROS): whether a tick's state may be
published, the pacing verdict against the requested real-time factor, and the status level and
message. Levels are the DiagnosticStatus integers of `wing_sim_msgs_py.topics` (OK, WARN, ERROR)."""
from __future__ import annotations

import math

import numpy as np

from wing_sim_msgs_py.topics import ERROR, OK, WARN

__all__ = ["PACING_WARN_RATIO", "PACING_ERROR_RATIO", "PACING_MIN_WINDOW_S", "finite_or_none", "state_is_finite",
           "PacingMonitor", "status"]

PACING_WARN_RATIO = 0.9     # achieved / requested real-time factor below which /diagnostics says WARN
PACING_ERROR_RATIO = 0.5    # ... and ERROR (the node keeps stepping: the level reports, it does not halt)
PACING_MIN_WINDOW_S = 0.5   # shorter diagnostics windows keep the previous pacing verdict


def finite_or_none(value):
    """Diagnostic values: a float that is not finite (no samples yet, no flutter speed) reads 'none'."""
    if isinstance(value, float) and not math.isfinite(value):
        return "none"
    return value


def state_is_finite(st) -> bool:
    """Every number a tick would publish from the SimState `st` is finite.

    Two checks instead of eleven (the node runs this every tick; 15 -> 3 us measured): a scalar
    times 0 is 0 when finite and NaN otherwise, so the sum of the seven scalars times 0 is finite
    exactly when every scalar is (no overflow: the products are 0); the four arrays are checked as
    one concatenation."""
    zero = (0.0 * st.tip_deflection_m + 0.0 * st.tip_twist_rad + 0.0 * st.tip_deflection_rate_mps
            + 0.0 * st.tip_twist_rate_rad_s + 0.0 * st.root_shear_n + 0.0 * st.root_bending_moment_nm
            + 0.0 * st.root_torsion_nm)
    return math.isfinite(zero) and bool(
        np.isfinite(np.concatenate((st.eta, st.eta_d, st.flap_rad, st.flap_rate_rad_s), axis=None)).all())


class PacingMonitor:
    """The pacing verdict of successive diagnostics windows: the achieved real-time factor against
    the requested one, kept from the last window at least PACING_MIN_WINDOW_S long."""

    def __init__(self):
        self.level, self.ratio = OK, 1.0

    def verdict(self, wanted: float, stepping: bool, achieved: float, window_s: float):
        """(level, message) when the achieved real-time factor is below PACING_WARN_RATIO (WARN) or
        PACING_ERROR_RATIO (ERROR) of `wanted`, else None. Only while stepping in real time
        (`wanted` > 0 and `stepping`: not paused, not in ERROR); windows of `window_s` (wall s)
        shorter than PACING_MIN_WINDOW_S keep the previous verdict."""
        if wanted == 0.0 or not stepping:
            self.level = OK
            return None
        if window_s >= PACING_MIN_WINDOW_S and math.isfinite(achieved):
            ratio = achieved / wanted
            self.level = ERROR if ratio < PACING_ERROR_RATIO else WARN if ratio < PACING_WARN_RATIO else OK
            self.ratio = ratio
        if self.level == OK:
            return None
        return self.level, (f"behind real time: achieved {self.ratio:.2f} of the requested "
                            f"real_time_factor {wanted:g} (still stepping, no tick skipped)")


def status(error: str | None, pacing, rejected: int, airspeed_mps: float, flutter_speed_mps: float,
           paused: bool) -> tuple[int, str]:
    """(level, message) of the status, first match wins: halted in `error`; the `pacing` verdict
    (PacingMonitor.verdict, or None); `rejected` inputs refused; airspeed above the linear flutter
    speed (m/s); else OK, running or paused."""
    if error is not None:
        return ERROR, f"halted: {error} (call ~/reset)"
    if pacing is not None:
        return pacing
    if rejected:
        return WARN, f"running; {rejected} input(s) refused"
    if airspeed_mps > flutter_speed_mps:
        return WARN, (f"airspeed {airspeed_mps:.2f} m/s above the linear flutter speed "
                      f"{flutter_speed_mps:.2f} m/s (limit-cycle oscillation)")
    return OK, "paused" if paused else "running"
