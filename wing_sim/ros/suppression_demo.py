"""`wing_sim_demo --scenario flutter-suppression`: flutter suppression and gust-load alleviation with
wing_sim_controller in the loop of wing_sim_node, in lockstep (deterministic: tick k+1 waits for
the command answering tick k), recorded to a bag and a rerun recording.

Phases (simulated time; `Phases` holds the durations):
1. open loop at 36 m/s (above the 32.66 m/s flutter speed): a 0.5 m/s tip kick at t = 0 grows
   into the limit-cycle oscillation (LCO), controller off (it answers every tick with zero);
2. controller on (its ~/enable service) in the developed LCO, just after a tip-twist peak: the LCO
   is captured. Switched on cold (the controller's state reset, as `simulate --controller-on`)
   while the twist moves fast, it is not: the saturated flap drives a larger 9-19 deg
   oscillation (offline, switch-on times 4.00..4.95 s in 0.05 s steps: 7 of 20 captured, each
   within 0.05 s after a peak; `PEAK_FRACTION`);
3. 25 m/s, controller on, `settle_s`; then Dryden turbulence (sigma 0.1 m/s, L 533.4 m, seed 0)
   for `turbulence_s` with the controller on,
4. then the same turbulence again (the generator restarted from its seed) for `turbulence_s` with
   the controller off: the two segments see the same gust series.

Summary (printed, summary.json): LCO tip twist amplitude before the controller (half peak-to-peak
over the last 2 s of phase 1), tip twist amplitude over the last 2 s of phase 2 and when the twist
first stayed under 1 % of the LCO amplitude, the flap peak and the controller's saturated commands,
and the RMS root bending moment (about the segment mean) with and without the controller, with
the flap RMS deflection and rate. Rerun: out/demo/flutter_suppression.rrd, the wing layout with
a Controller tab (flap command and angle, on/off) and a Sensors tab (the controller's inputs).
"""
from __future__ import annotations

import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from wing_sim.presets import params_file

__all__ = ["Phases", "run_scenario", "summarize_scenario", "print_scenario_summary"]

LCO_AIRSPEED_MPS = 36.0
GUST_AIRSPEED_MPS = 25.0
PEAK_FRACTION = 0.8   # a twist extremum counts as an LCO peak above this fraction of the largest |twist| so far
TURBULENCE = {"turbulence_sigma_mps": 0.1, "turbulence_length_scale_m": 533.4, "turbulence_seed": 0}


@dataclass(frozen=True)
class Phases:
    """Durations (simulated s) of the scenario's phases (module docstring)."""

    open_loop_s: float = 6.0
    controller_on_s: float = 8.0
    settle_s: float = 2.0
    turbulence_s: float = 30.0

    def __post_init__(self):
        for name, value in asdict(self).items():
            if not value > 0:
                raise ValueError(f"{name}: must be > 0 s, got {value}")
        if self.open_loop_s < 2.0 or self.controller_on_s < 2.0:
            raise ValueError("open_loop_s and controller_on_s: need >= 2 s (the amplitudes are taken over 2 s)")

    @property
    def switch_times_s(self) -> tuple[float, float, float, float, float]:
        """Nominal ends of phases 1, 2, the settling, and the two turbulence segments (s)."""
        t1 = self.open_loop_s
        t2 = t1 + self.controller_on_s
        t3 = t2 + self.settle_s
        return t1, t2, t3, t3 + self.turbulence_s, t3 + 2 * self.turbulence_s


def _controller_file() -> Path:
    """The shipped flutter controller (designed at 36 m/s, dynamic-pressure scheduled)."""
    from wing_sim.presets import config_dir

    return config_dir() / "controllers" / "flutter_lqg_36.npz"


class _Log:
    """What the driver receives, per topic: rows of floats appended by the callbacks."""

    def __init__(self):
        self.lock = threading.Lock()
        self.tip, self.inputs, self.imu, self.loads, self.modal = [], [], [], [], []
        self.latest_t = -1.0
        self.n_bending = 0


def _subscribe(driver, fq, log: _Log, take_all) -> None:
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import Imu, JointState

    from wing_sim_msgs_py import conversions as cv
    from wing_sim_msgs_py import qos, topics

    def on_tip(msg):
        s = cv.tip_state_from_msg(msg)
        with log.lock:
            log.tip.append((s.time_s, s.tip_twist_rad, s.tip_deflection_m))
            log.latest_t = max(log.latest_t, s.time_s)

    def on_inputs(msg):
        a = cv.applied_inputs_from_msg(msg)
        with log.lock:
            log.inputs.append((a.time_s, a.airspeed_mps, float(a.flap_command_rad[0]), float(a.flap_rad[0]),
                               float(a.flap_rate_rad_s[0]), a.gust_mps))

    def on_imu(msg):
        m = cv.tip_imu_from_msg(msg)
        with log.lock:
            log.imu.append((m.time_s, m.linear_acceleration_mps2[2], m.angular_velocity_rad_s[0],
                            m.angular_velocity_rad_s[1]))

    def on_loads(msg):
        r = cv.root_loads_from_msg(msg)
        with log.lock:
            log.loads.append((r.time_s, r.root_bending_moment_nm))

    def on_modal(msg):
        m = cv.modal_state_from_msg(msg)
        with log.lock:
            log.modal.append((m.time_s, *m.eta))
            log.n_bending = m.n_bending

    for endpoint, kind, callback in ((topics.TIP_STATE, JointState, on_tip), (topics.APPLIED_INPUTS, JointState, on_inputs),
                                     (topics.TIP_IMU, Imu, on_imu), (topics.ROOT_LOADS, WrenchStamped, on_loads),
                                     (topics.MODAL_STATE, JointState, on_modal)):
        take_all(driver.create_subscription(kind, fq(endpoint), callback, qos.profile("recording")))


def run_scenario(out_dir: Path, phases: Phases, record: bool, rerun: bool, env: dict, take_all, stop) -> dict:
    """Run the scenario (module docstring) with the node, the controller and (record) the recorder;
    returns the summary. `take_all`, `stop`: the demo's subscription and process helpers."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from std_msgs.msg import Float64
    from std_srvs.srv import SetBool, Trigger

    from wing_sim.ros.demo import fresh_outputs
    from wing_sim_msgs_py import conversions as cv
    from wing_sim_msgs_py import qos, topics

    out_dir, bag_dir, rrd_path = fresh_outputs(out_dir, "bag_flutter_suppression", "flutter_suppression.rrd")
    controller_name = topics.CONTROLLER_NODE_NAME
    node_cmd = [sys.executable, "-m", "wing_sim.ros.node", "--ros-args", "--params-file", str(params_file()),
                "-p", "publish_clock:=true", "-p", "real_time_factor:=0.0", "-p", "lockstep:=true",
                "-p", "lockstep_timeout_s:=5.0", "-p", f"initial_airspeed:={LCO_AIRSPEED_MPS}",
                "-p", "airspeed_slew_rate:=0.0", "-p", "start_paused:=true", "-p", "diagnostics_rate_hz:=2.0"]
    ctrl_cmd = [sys.executable, "-m", "wing_sim.ros.controller", "--ros-args", "-p",
                f"controller_file:={_controller_file()}", "-p", "enabled:=false", "-r", f"__node:={controller_name}"]
    fq = lambda e: topics.fully_qualified(e)
    cfq = lambda e: topics.fully_qualified(e, controller_name)
    rclpy.init()
    driver = rclpy.create_node("wing_sim_demo")
    log = _Log()
    _subscribe(driver, fq, log, take_all)
    airspeed_pub = driver.create_publisher(Float64, fq(topics.AIRSPEED), qos.profile(topics.AIRSPEED))
    kick = driver.create_client(Trigger, fq(topics.KICK))
    pause = driver.create_client(SetBool, fq(topics.PAUSE))
    enable = driver.create_client(SetBool, cfq(topics.ENABLE))
    params = AsyncParameterClient(driver, topics.NODE_NAME)
    executor = SingleThreadedExecutor()
    executor.add_node(driver)
    procs: dict[str, subprocess.Popen] = {}
    switches: list[tuple[str, float]] = []

    def spin_until(condition, timeout_s: float, what: str) -> None:
        end = time.monotonic() + timeout_s
        while not condition():
            executor.spin_once(timeout_sec=0.01)
            for name, proc in procs.items():
                if proc.poll() is not None:
                    raise RuntimeError(f"{name} exited with code {proc.returncode} ({what})")
            if time.monotonic() > end:
                raise RuntimeError(f"demo: timed out after {timeout_s:g} s waiting for {what}")

    def call(client, request, what: str) -> None:
        future = client.call_async(request)
        spin_until(future.done, 30.0, what)
        if not future.result().success:
            raise RuntimeError(f"demo: {what} refused: {future.result().message}")
        switches.append((what, log.latest_t))

    def set_parameters(values: dict, what: str) -> None:
        future = params.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        spin_until(future.done, 30.0, what)
        refused = [r.reason for r in future.result().results if not r.successful]
        if refused:
            raise RuntimeError(f"demo: {what} refused: {refused}")
        switches.append((what, log.latest_t))

    def past_peak() -> bool:
        """The last tip states show an LCO peak of the twist just passed (module docstring, phase 2)."""
        with log.lock:
            if len(log.tip) < 3:
                return False
            (_, a, _), (_, b, _), (_, c, _) = log.tip[-3:]
            largest = max(abs(row[1]) for row in log.tip[-2000:])
        return (b - a) * (c - b) <= 0.0 and abs(b) >= PEAK_FRACTION * largest

    def run_until(t_s: float) -> None:
        with log.lock:
            start = log.latest_t
        spin_until(lambda: log.latest_t >= t_s, 120.0 + 60.0 * (t_s - max(start, 0.0)), f"simulated time {t_s:g} s")

    result: dict = {"phases": asdict(phases)}
    t1, t2, t3, t4, t5 = phases.switch_times_s
    wall0 = time.monotonic()
    try:
        print("demo: flutter suppression in lockstep: wing_sim_node + wing_sim_controller"
              + (" + wing_sim_recorder" if record else ""))
        procs["node"] = subprocess.Popen(node_cmd, env=env)
        procs["controller"] = subprocess.Popen(ctrl_cmd, env=env)
        if record:
            procs["recorder"] = subprocess.Popen([sys.executable, "-m", "wing_sim.ros.recorder", "-o", str(bag_dir),
                                                  "--use-sim-time"], env=env)
        spin_until(lambda: (pause.service_is_ready() and kick.service_is_ready() and enable.service_is_ready()
                            and params.services_are_ready()
                            and driver.count_publishers(fq(topics.CONTROL_SURFACES_STAMPED)) >= 1
                            and driver.count_subscribers(fq(topics.TIP_IMU)) >= 2 + int(record)
                            and (not record or driver.count_publishers(fq(topics.RECORDER_PROGRESS)) >= 1)),
                   90.0, "the node, the controller and the recorder to connect")
        time.sleep(1.0)   # the node's and the recorder's own matching of the controller/driver endpoints
        call(kick, Trigger.Request(), "kick")
        call(pause, SetBool.Request(data=False), "start")
        print(f"demo: phase 1: {LCO_AIRSPEED_MPS:g} m/s, controller off, kicked: the LCO develops over {t1:g} s")
        run_until(t1)
        spin_until(past_peak, 60.0, "a tip-twist peak of the LCO")
        call(enable, SetBool.Request(data=True), "controller on")
        print(f"demo: phase 2: controller on at t = {switches[-1][1]:.3f} s")
        run_until(t2)
        airspeed_pub.publish(cv.airspeed_msg(GUST_AIRSPEED_MPS))
        switches.append(("airspeed 25 m/s", log.latest_t))
        print(f"demo: phase 3: {GUST_AIRSPEED_MPS:g} m/s, then Dryden turbulence (sigma 0.1 m/s) with the controller on")
        run_until(t3)
        set_parameters(dict(TURBULENCE, turbulence_model="dryden"), "turbulence on")
        run_until(t4)
        call(enable, SetBool.Request(data=False), "controller off")
        set_parameters({"turbulence_model": "off"}, "turbulence restart (off)")
        set_parameters({"turbulence_model": "dryden"}, "turbulence restart (on)")
        print(f"demo: phase 4: the same turbulence with the controller off from t = {switches[-1][1]:.3f} s")
        run_until(t5)
        call(pause, SetBool.Request(data=True), "stop")
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        result["wall_time_s"] = round(time.monotonic() - wall0, 2)
    finally:
        codes = {name: stop(procs.get(name), name) for name in ("recorder", "controller", "node")}
        executor.shutdown(1.0)
        driver.destroy_node()
        rclpy.try_shutdown()
    result["exit_codes"] = codes
    result["switches"] = [{"event": e, "sim_time_s": round(t, 3)} for e, t in switches]
    data = {k: _sorted(getattr(log, k)) for k in ("tip", "inputs", "imu", "loads", "modal")}
    result.update(summarize_scenario(data, switches, phases))
    if record and bag_dir.exists():
        result["bag"] = str(bag_dir)
    if rerun:
        result["rrd"] = str(write_rrd(rrd_path, data, switches, log.n_bending))
    return result


def _sorted(rows: list) -> np.ndarray:
    """Rows (time first) as an array sorted by time, duplicates dropped."""
    if not rows:
        return np.zeros((0, 1))
    a = np.array(rows, dtype=float)
    _, first = np.unique(a[:, 0], return_index=True)
    return a[first]


def _switch(switches, event: str) -> float:
    return next(t for e, t in switches if e == event)


def summarize_scenario(data: dict, switches, phases: Phases) -> dict:
    """The scenario's numbers (module docstring) from the received arrays (columns as in _subscribe):
    amplitudes in degrees, moments in N m, flap in degrees and degrees/s."""
    t, twist = data["tip"][:, 0], np.degrees(data["tip"][:, 1])
    t_on, t_turb_on, t_ctrl_off = _switch(switches, "controller on"), _switch(switches, "turbulence on"), \
        _switch(switches, "turbulence restart (on)")
    t2 = phases.switch_times_s[1]
    before = (t > t_on - 2.0) & (t <= t_on)
    after = (t > t2 - 2.0) & (t <= t2)
    lco_deg = 0.5 * float(np.ptp(twist[before]))
    on_phase = (t > t_on) & (t <= t2)
    out = {"lco_airspeed_mps": LCO_AIRSPEED_MPS,
           "lco_tip_twist_amplitude_deg": lco_deg,
           "captured_tip_twist_amplitude_deg": 0.5 * float(np.ptp(twist[after])),
           "captured_tip_twist_mean_deg": float(np.mean(twist[after]))}
    # first time from which the twist oscillation (about its final mean) stays under 1 % of the LCO
    dev = np.abs(twist[on_phase] - out["captured_tip_twist_mean_deg"])
    above = np.nonzero(dev >= 0.01 * lco_deg)[0]
    out["time_to_1pct_of_lco_s"] = (None if above.size and above[-1] == dev.size - 1
                                    else float(t[on_phase][above[-1] + 1] - t_on) if above.size else 0.0)
    u = data["inputs"]
    ti = u[:, 0]
    flap_on = (ti > t_on) & (ti <= t2)
    out["flap_peak_after_on_deg"] = float(np.degrees(np.abs(u[flap_on, 3]).max())) if flap_on.any() else None
    out["flap_rate_peak_after_on_deg_s"] = float(np.degrees(np.abs(u[flap_on, 4]).max())) if flap_on.any() else None
    loads = data["loads"]
    tl, moment = loads[:, 0], loads[:, 1]
    segments = {"with_controller": (t_turb_on, t_turb_on + phases.turbulence_s),
                "without_controller": (t_ctrl_off, t_ctrl_off + phases.turbulence_s)}
    gla = {"airspeed_mps": GUST_AIRSPEED_MPS, **TURBULENCE}
    for name, (a, b) in segments.items():
        w = (tl > a) & (tl <= b)
        wi = (ti > a) & (ti <= b)
        gla[name] = {"window_s": [round(a, 3), round(b, 3)],
                     "rms_root_bending_moment_nm": float(np.std(moment[w])) if w.any() else None,
                     "mean_root_bending_moment_nm": float(np.mean(moment[w])) if w.any() else None,
                     "flap_rms_deg": float(np.degrees(np.sqrt(np.mean(u[wi, 3] ** 2)))) if wi.any() else None,
                     "flap_rate_rms_deg_s": float(np.degrees(np.sqrt(np.mean(u[wi, 4] ** 2)))) if wi.any() else None,
                     "gust_rms_mps": float(np.sqrt(np.mean(u[wi, 5] ** 2))) if wi.any() else None}
    with_, without = gla["with_controller"]["rms_root_bending_moment_nm"], gla["without_controller"]["rms_root_bending_moment_nm"]
    gla["rms_reduction"] = None if not (with_ and without) else 1.0 - with_ / without
    out["gust_load_alleviation"] = gla
    out["ticks_received"] = int(t.size)
    return out


def write_rrd(path: Path, data: dict, switches, n_bending: int) -> Path:
    """The run as a rerun recording: the wing layout with the Controller and Sensors tabs."""
    from wing_sim.viz import paths
    from wing_sim.viz.blueprint import wing_blueprint
    from wing_sim.viz.geometry import WingGeometry
    from wing_sim.viz.rerun_stream import WingStream
    from wing_sim.wing import load_wing

    modal = data["modal"]
    geometry = WingGeometry.from_model(load_wing("hale"), n_bending, modal.shape[1] - 1 - n_bending)
    stream = WingStream(f"save:{path}", geometry, blueprint=wing_blueprint(controller=True,
                                                                           semi_span_m=float(np.ptp(geometry.span_m))))
    tip, u, loads = data["tip"], data["inputs"], data["loads"]
    for k in range(modal.shape[0]):
        stream.log_state(modal[k, 0], float(np.interp(modal[k, 0], tip[:, 0], tip[:, 2])),
                         float(np.interp(modal[k, 0], tip[:, 0], tip[:, 1])), modal[k, 1:])
    stream.log_series(paths.AIRSPEED, u[:, 0], u[:, 1])
    stream.log_series(paths.CONTROL_FLAP, u[:, 0], u[:, 2:4], names=("command", "angle"))
    stream.log_series(paths.ROOT_BENDING, loads[:, 0], loads[:, 1])
    on = np.zeros(u.shape[0])
    for event, t in switches:
        if event in ("controller on", "controller off"):
            on[u[:, 0] > t] = 1.0 if event == "controller on" else 0.0
    stream.log_series(paths.CONTROL_ENABLED, u[:, 0], on)
    imu = data["imu"]
    stream.log_series(paths.SENSOR_TIP_ACCELERATION, imu[:, 0], imu[:, 1])
    stream.log_series(paths.SENSOR_TIP_RATES, imu[:, 0], imu[:, 2:4], names=("x", "y"))
    stream.log_series(paths.SENSOR_ROOT_MOMENT, loads[:, 0], loads[:, 1])
    stream.close()
    return path


def print_scenario_summary(result: dict) -> None:
    print("\n=== wing_sim demo: flutter suppression (lockstep, wing_sim_controller in the loop) ===")
    for s in result.get("switches", []):
        print(f"  t = {s['sim_time_s']:8.3f} s  {s['event']}")
    print(f"LCO at {result['lco_airspeed_mps']:g} m/s, controller off: tip twist amplitude "
          f"{result['lco_tip_twist_amplitude_deg']:.2f} deg")
    ttc = result["time_to_1pct_of_lco_s"]
    print(f"controller on: tip twist amplitude {result['captured_tip_twist_amplitude_deg']:.4f} deg over the last 2 s "
          f"(mean {result['captured_tip_twist_mean_deg']:+.3f} deg); "
          + ("not under 1 % of the LCO by the end of the phase" if ttc is None else
             f"under 1 % of the LCO from {ttc:.2f} s after switching on")
          + f"; flap peak {result['flap_peak_after_on_deg']:.2f} deg, "
            f"rate peak {result['flap_rate_peak_after_on_deg_s']:.1f} deg/s")
    g = result["gust_load_alleviation"]
    w, wo = g["with_controller"], g["without_controller"]
    red = g["rms_reduction"]
    print(f"turbulence at {g['airspeed_mps']:g} m/s (Dryden, sigma {g['turbulence_sigma_mps']} m/s, L "
          f"{g['turbulence_length_scale_m']} m, same series twice): RMS root bending moment "
          f"{w['rms_root_bending_moment_nm']:.1f} N m with the controller, {wo['rms_root_bending_moment_nm']:.1f} N m "
          f"without ({'n/a' if red is None else f'{abs(100 * red):.0f} % ' + ('lower' if red > 0 else 'higher')}); "
          f"flap RMS {w['flap_rms_deg']:.3f} deg, rate RMS {w['flap_rate_rms_deg_s']:.2f} deg/s")
    print(f"received {result['ticks_received']} ticks in {result.get('wall_time_s', float('nan')):.1f} s wall")
    for key in ("bag", "rrd"):
        if key in result:
            print(f"{key}: {result[key]}")
