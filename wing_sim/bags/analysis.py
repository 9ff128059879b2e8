"""Analysis of a recorded wing run: its tip history (the last run, optionally resampled onto a uniform
grid), the LCO analysis with the definitions of `wing-sim simulate --json`, and gust-response figures."""
from __future__ import annotations

import numpy as np

from wing_sim.bags.reading import find_topic, read_messages
from wing_sim.dynamics.history import TimeHistory
from wing_sim_msgs_py import topics

__all__ = ["tip_history", "analyze_lco", "gust_response"]


def tip_history(bag, topic: str | None = None, uniform: bool = False) -> TimeHistory:
    """The ~/tip_state samples of a bag (the last run if the stamps restart, e.g. after ~/reset), by
    header stamp (simulated time, s), as a TimeHistory with the tip columns only and `source` the topic.

    uniform: resample onto a uniform grid (median step) when samples are missing.
    """
    from wing_sim_msgs_py import conversions as cv

    topic = topic or find_topic(bag, topics.TIP_STATE)
    if topic is None:
        raise ValueError("bag: no ~/tip_state topic in the bag")
    rows = [cv.tip_state_from_msg(msg) for _, _, _, msg in read_messages(bag, [topic])]
    if not rows:
        raise ValueError(f"bag: {topic} has no messages")
    data = np.array([[r.time_s, r.tip_deflection_m, r.tip_twist_rad, r.tip_deflection_rate_mps,
                      r.tip_twist_rate_rad_s] for r in rows])
    restarts = np.flatnonzero(np.diff(data[:, 0]) <= 0)
    if restarts.size:
        data = data[restarts[-1] + 1:]
    missing, resampled = 0, False
    if uniform and data.shape[0] > 2:
        dt = float(np.median(np.diff(data[:, 0])))
        span = data[-1, 0] - data[0, 0]
        n = int(round(span / dt)) + 1
        missing = n - data.shape[0]
        steps = np.diff(data[:, 0])
        if missing > 0 or np.ptp(steps) > 1e-6 * dt:
            grid = data[0, 0] + dt * np.arange(n)
            data = np.column_stack([grid] + [np.interp(grid, data[:, 0], data[:, j]) for j in range(1, 5)])
            resampled = True
    return TimeHistory(*data.T, source=topic, resampled=resampled, missing_samples=max(missing, 0))


def _model_valid(bag) -> bool:
    """False if the last /diagnostics status of the bag says model_valid is false (else True)."""
    from wing_sim_msgs_py import conversions as cv

    name = find_topic(bag, topics.DIAGNOSTICS)
    if name is None:
        return True
    last = None
    for _, _, _, msg in read_messages(bag, [name]):
        for rec in cv.diagnostics_from_msg(msg):
            if "model_valid" in rec.values:
                last = rec.values["model_valid"]
    return last is None or str(last).lower() != "false"


def analyze_lco(bag, topic: str | None = None, window_fraction: float = 0.25, interpolate: bool = False) -> dict:
    """LCO analysis of the recorded tip deflection and twist, with the definitions and keys of
    `wing-sim simulate --json` (wing_sim.analysis.lco.lco_summary: settled final
    window, amplitude = half peak-to-peak, dominant FFT frequency, Poincare periodicity), plus
    "final_time_s", "topic", "samples", "resampled", "missing_samples", "valid" (last diagnostics),
    and "spectrum": {"frequency_hz", "tip_deflection_m", "tip_twist_rad"} of the window (arrays).

    A record with missing ticks (gaps in the stamps) is refused with their count unless
    `interpolate` is true (they are then filled by linear interpolation and counted in
    "missing_samples"): interpolated samples are not measurements and raise the spectrum's floor.
    """
    from wing_sim.analysis.lco import final_window, lco_summary, spectrum

    hist = tip_history(bag, topic, uniform=True)
    if hist.missing_samples and not interpolate:
        from wing_sim.bags.losses import stamp_gaps

        gaps = stamp_gaps(tip_history(bag, topic).time_s)
        raise ValueError(f"bag: {hist.source} lacks {hist.missing_samples} samples in {gaps.gaps} gaps (longest "
                         f"{gaps.longest_s * 1e3:.0f} ms); --interpolate fills them by linear interpolation")
    if hist.time_s.size < 16:
        raise ValueError(f"bag: {hist.source} has {hist.time_s.size} samples; the LCO analysis needs >= 16")
    valid = _model_valid(bag)
    result = lco_summary(hist.time_s, hist.tip_deflection_m, hist.tip_twist_rad, valid, window_fraction)
    win = final_window(hist.time_s, window_fraction, 10.0)
    spec_d = spectrum(hist.time_s[win], hist.tip_deflection_m[win])
    spec_t = spectrum(hist.time_s[win], hist.tip_twist_rad[win])
    result["gust_response"] = gust_response(bag, hist)
    result.update({"final_time_s": float(hist.time_s[-1]), "topic": hist.source, "samples": int(hist.time_s.size),
                   "resampled": hist.resampled, "missing_samples": hist.missing_samples, "valid": valid,
                   "spectrum": {"frequency_hz": spec_d.frequency_hz, "tip_deflection_m": spec_d.amplitude,
                                "tip_twist_rad": spec_t.amplitude}})
    return result


def gust_response(bag, hist: TimeHistory) -> dict:
    """Gust-response figures of a recorded run over its whole (last) record: peaks {max, t_max_s, min,
    t_min_s} and RMS of tip deflection (m), tip twist (rad) and root bending moment (N m, ~/root_loads),
    and of the applied vertical gust velocity (m/s, ~/applied_inputs' gust_velocity; None when absent)."""
    from wing_sim.analysis.gust_response import series_peaks
    from wing_sim_msgs_py import conversions as cv

    series = {"tip_deflection_m": (hist.time_s, hist.tip_deflection_m), "tip_twist_rad": (hist.time_s, hist.tip_twist_rad)}
    for endpoint, name, read in ((topics.ROOT_LOADS, "root_bending_moment_nm",
                                  lambda m: (lambda r: (r.time_s, r.root_bending_moment_nm))(cv.root_loads_from_msg(m))),
                                 (topics.APPLIED_INPUTS, "gust_velocity_mps",
                                  lambda m: (lambda r: (r.time_s, r.gust_mps))(cv.applied_inputs_from_msg(m)))):
        topic = find_topic(bag, endpoint)
        rows = np.array([read(msg) for _, _, _, msg in read_messages(bag, [topic])]) if topic else np.zeros((0, 2))
        rows = rows[rows[:, 0] >= hist.time_s[0]] if rows.size else rows  # the last run, as the tip history
        series[name] = (rows[:, 0], rows[:, 1]) if rows.shape[0] else None
    return {"peaks": {k: None if v is None else series_peaks(*v) for k, v in series.items()},
            "rms": {k: None if v is None else float(np.sqrt(np.mean(v[1] ** 2))) for k, v in series.items()}}
