"""Checks of the live commands of a running simulation (airspeed m/s, flap angles rad), the airspeed slew
limit, the counters of accepted / refused / saturated / dropped commands, and the detection of
dropped commands from gaps in the publishers' sequence numbers (no ROS)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["check_airspeed", "check_flaps", "check_gust", "slew", "InputCounters", "MAX_GUST_MPS"]

MAX_GUST_MPS = 50.0  # |w_g| accepted on ~/gust, m/s (CS-25's largest design gust is 17 m/s EAS)


def check_airspeed(value, limits_mps) -> tuple[str | None, str]:
    """Classify an airspeed command (m/s): (None, '') if acceptable, else (kind, reason) with kind in
    'nan', 'inf', 'negative', 'out_of_range'. limits_mps = (min, max), inclusive."""
    try:
        u = float(value)
    except (TypeError, ValueError):
        return "nan", f"airspeed {value!r} is not a number"
    if math.isnan(u):
        return "nan", "airspeed is NaN"
    if math.isinf(u):
        return "inf", f"airspeed is {u}"
    if u < 0.0:
        return "negative", f"airspeed {u} m/s is negative"
    lo, hi = limits_mps
    if not lo <= u <= hi:
        return "out_of_range", f"airspeed {u} m/s is outside airspeed_limits [{lo}, {hi}] m/s"
    return None, ""


def check_flaps(values, n_flaps: int, limits_rad) -> tuple[str | None, str, np.ndarray | None, bool]:
    """Classify a flap command array (rad): (kind, reason, command, saturated).

    kind None: accepted; command is `values` saturated to +-limits_rad (saturated tells whether any
    entry was clipped). kind 'wrong_length' or 'not_finite': refused, command None.
    """
    arr = np.asarray(values, dtype=float).ravel()
    if arr.size != n_flaps:
        return "wrong_length", f"control_surfaces has {arr.size} entries, the wing has {n_flaps} flap(s)", None, False
    if not np.all(np.isfinite(arr)):
        bad = [i for i in range(arr.size) if not math.isfinite(arr[i])]
        return "not_finite", f"control_surfaces entries {bad} are not finite", None, False
    limits = np.asarray(limits_rad, dtype=float).ravel()
    clipped = np.clip(arr, -limits, limits)
    return None, "", clipped, bool(np.any(clipped != arr))


def check_gust(value) -> tuple[str | None, str]:
    """Classify a ~/gust vertical velocity (m/s): (None, '') if acceptable, else (kind, reason) with kind
    in 'not_finite', 'out_of_range' (|w_g| > MAX_GUST_MPS)."""
    try:
        w = float(value)
    except (TypeError, ValueError):
        return "not_finite", f"gust {value!r} is not a number"
    if not math.isfinite(w):
        return "not_finite", f"gust is {w}"
    if abs(w) > MAX_GUST_MPS:
        return "out_of_range", f"gust {w} m/s is beyond +-{MAX_GUST_MPS} m/s"
    return None, ""


def slew(current: float, target: float, max_step: float) -> float:
    """Move `current` toward `target` by at most max_step (max_step <= 0: jump to target)."""
    if max_step <= 0.0:
        return float(target)
    return float(current + min(max(target - current, -max_step), max_step))


@dataclass
class InputCounters:
    """Refused/saturated command counts, by kind (reported in /diagnostics)."""

    airspeed: dict = field(default_factory=lambda: {"nan": 0, "inf": 0, "negative": 0, "out_of_range": 0})
    flaps: dict = field(default_factory=lambda: {"wrong_length": 0, "not_finite": 0})
    flaps_saturated: int = 0
    accepted_airspeed: int = 0
    accepted_flaps: int = 0
    dropped_airspeed: int = 0      # published but never taken (sequence gaps): lost in DDS or a full queue
    dropped_flaps: int = 0
    gust: dict = field(default_factory=lambda: {"not_finite": 0, "out_of_range": 0})
    accepted_gust: int = 0
    dropped_gust: int = 0

    @property
    def rejected(self) -> int:
        return sum(self.airspeed.values()) + sum(self.flaps.values()) + sum(self.gust.values())

    def as_values(self) -> dict:
        out = {"rejected_inputs": self.rejected}
        out.update({f"rejected_airspeed_{k}": v for k, v in self.airspeed.items()})
        out.update({f"rejected_flaps_{k}": v for k, v in self.flaps.items()})
        out.update({"saturated_flap_commands": self.flaps_saturated, "accepted_airspeed_commands": self.accepted_airspeed,
                    "accepted_flap_commands": self.accepted_flaps, "dropped_airspeed_commands": self.dropped_airspeed,
                    "dropped_flap_commands": self.dropped_flaps})
        out.update({f"rejected_gust_{k}": v for k, v in self.gust.items()})
        out.update({"accepted_gust_commands": self.accepted_gust, "dropped_gust_commands": self.dropped_gust})
        return out
