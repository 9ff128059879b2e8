"""The one time-history record of a wing run (plain numpy, SI units): an offline run's samples
(`wing_sim.dynamics.runs.simulate`: tip outputs, modal state, actuator state, inputs) or a recorded
run's tip samples (`wing_sim.bags.analysis.tip_history`: the tip columns only, the rest None)."""
from __future__ import annotations

import csv
from dataclasses import dataclass, field

import numpy as np

__all__ = ["TimeHistory", "TIP_COLUMNS"]

TIP_COLUMNS = ("tip_deflection_m", "tip_twist_rad", "tip_deflection_rate_mps", "tip_twist_rate_rad_s")


@dataclass
class TimeHistory:
    """A sampled run (SI units). Arrays have one row per sample. Every history has the time and the
    tip columns (TIP_COLUMNS); the modal state eta (m, rad), its rates, the actuator states x_a, the
    airspeed (m/s), the flaps (rad, one column per flap), the gust w_g (m/s), its turbulence part
    (m/s) and the root bending moment EI v''(0) (N m) are None where the source did not have them (a bag's ~/tip_state).
    `source`: where the samples come from ('' for an offline run, the topic of a recorded one);
    `resampled`: gaps were filled by linear interpolation onto the median step, `missing_samples`
    of them; `info` records how an offline run was made."""

    time_s: np.ndarray
    tip_deflection_m: np.ndarray
    tip_twist_rad: np.ndarray
    tip_deflection_rate_mps: np.ndarray
    tip_twist_rate_rad_s: np.ndarray
    eta: np.ndarray | None = None
    eta_d: np.ndarray | None = None
    x_a: np.ndarray | None = None
    airspeed_mps: np.ndarray | None = None
    flap_rad: np.ndarray | None = None
    mode_names: tuple[str, ...] = ()
    valid: bool = True
    reason: str = ""
    info: dict = field(default_factory=dict)
    gust_mps: np.ndarray | None = None
    root_bending_moment_nm: np.ndarray | None = None
    turbulence_mps: np.ndarray | None = None  # the turbulence part of gust_mps (the shaping filter's output), m/s
    source: str = ""
    resampled: bool = False
    missing_samples: int = 0

    def tip(self) -> dict[str, np.ndarray]:
        """The tip view: time_s and the TIP_COLUMNS."""
        return {"time_s": self.time_s, **{name: getattr(self, name) for name in TIP_COLUMNS}}

    def columns(self) -> dict[str, np.ndarray]:
        """Named 1-D columns: time, airspeed, tip outputs, gust velocity and root bending moment (when
        recorded), flaps, modal amplitudes and rates, each name ending in its unit as in `wing-sim bag csv`
        (bending_1_m, bending_1_rate_mps, torsion_1_rad, ...); columns the history lacks are left out."""
        tip = self.tip()
        cols = {"time_s": tip.pop("time_s")}
        if self.airspeed_mps is not None:
            cols["airspeed_mps"] = self.airspeed_mps
        cols.update(tip)
        for name in ("gust_mps", "root_bending_moment_nm"):
            if getattr(self, name) is not None:
                cols["gust_velocity_mps" if name == "gust_mps" else name] = getattr(self, name)
        if self.flap_rad is not None:
            for f in range(self.flap_rad.shape[1]):
                cols[f"flap_{f + 1}_rad"] = self.flap_rad[:, f]
        units = [("m", "mps") if name.startswith("bending_") else ("rad", "rad_s") for name in self.mode_names]
        for values, suffix in ((self.eta, ""), (self.eta_d, "_rate")):
            if values is not None:
                for k, name in enumerate(self.mode_names):
                    cols[f"{name}{suffix}_{units[k][1 if suffix else 0]}"] = values[:, k]
        return cols

    def save(self, path: str) -> None:
        """Write .csv (columns above, with a header) or .npz (columns plus x_a and info)."""
        cols = self.columns()
        if str(path).endswith(".npz"):
            extra = {} if self.x_a is None else {"x_a": self.x_a}
            np.savez_compressed(path, mode_names=np.array(self.mode_names), valid=self.valid,
                                reason=self.reason, info=np.array(repr(self.info)), **extra, **cols)
        elif str(path).endswith(".csv"):
            with open(path, "w", newline="") as fh:
                writer = csv.writer(fh)
                writer.writerow(cols)
                writer.writerows(np.column_stack(list(cols.values())).tolist())
        else:
            raise ValueError(f"output: expected a .csv or .npz file name, got {path!r}")
