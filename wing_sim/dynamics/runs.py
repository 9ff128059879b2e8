"""Offline runs of the aeroelastic wing over the `Simulator`: `simulate` and its `TimeHistory`.

`simulate(model, duration, airspeed, flap_command)` marches from rest (or a given displacement) with
a tip-velocity kick and further kicks at given times, by one of two integrators:

- 'fixed': the `Simulator` itself (the compiled RK4 of the real-time node, dt_s per tick; also with
  vertical gusts and turbulence, `wing_sim.disturbances`), airspeed
  and flap command sampled at mid-tick and held over the tick, the command through the discrete
  actuators. Constant inputs are batched: whole stretches between kicks run in one compiled call,
  with the same arithmetic as tick-by-tick stepping.
- 'reference': scipy's solve_ivp on the same compiled right-hand side together with the
  continuous-time actuator law, airspeed and command evaluated at every solver time.

A run stops early (valid = False, with the reason) when the state leaves the validity range.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from wing_sim.disturbances.gust_input import GustInput
from wing_sim.dynamics.history import TimeHistory
from wing_sim.dynamics.simulator import Simulator, ValidityLimits

__all__ = ["TimeHistory", "simulate"]


def _constant(value) -> Callable[[float], object]:
    f = lambda t: value
    f.constant = True  # lets the fixed-step run batch ticks into one compiled call
    return f


def _as_function(value, name: str, size: int | None = None) -> Callable[[float], object]:
    if callable(value):
        return value
    if size is None:
        v = float(value)
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"{name}: must be finite and non-negative, got {value!r}")
        return _constant(v)
    return _constant(np.zeros(size) if value is None else np.broadcast_to(np.asarray(value, float), (size,)).copy())


def simulate(model, duration_s: float, airspeed_mps, flap_command_rad=None, kick_tip_velocity_mps: float = 0.5,
             kicks: tuple[tuple[float, float], ...] = (), eta0=None, integrator: str = "fixed", dt_s: float = 0.001,
             sample_dt_s: float = 0.005, limits: ValidityLimits = ValidityLimits(), method: str = "DOP853",
             rtol: float = 1e-10, atol: float = 1e-12, min_substeps: int = 1, gusts=(),
             turbulence=None, on_progress=None) -> TimeHistory:
    """Time response of `model` over [0, duration_s] (SI units), sampled every sample_dt_s.

    airspeed_mps: a number or a function of time t (s); flap_command_rad: None, a (F,) array or a
    function of t giving one; kick_tip_velocity_mps: the initial perturbation (tip velocity through
    the first bending mode, `Simulator.kick`); kicks: further (time_s, tip_velocity_mps) impulses;
    eta0: an initial displacement (n,) instead of/with the kick; min_substeps: RK4 sub-steps per dt_s
    at least (fixed integrator); gusts: `OneMinusCosineGust`s, turbulence: a `TurbulenceSpec` or None
    (wing_sim.disturbances; w_g sampled at the ticks and linearly interpolated within each, as in the
    node, fixed integrator only).
    integrator 'fixed': the `Simulator` (RK4, dt_s; airspeed and flap command sampled at mid-tick and
    held over the tick, the command through the discrete actuators); 'reference': solve_ivp (method,
    rtol, atol) on the wing together with the continuous-time actuator law
    (`FlapActuator.derivative`), airspeed and command evaluated at every solver time.
    The run stops early (valid = False) when the state leaves the validity limits.
    on_progress(t_s), if given, is called with the simulated time reached, about every
    PROGRESS_INTERVAL_S of simulated time (fixed integrator without gusts; a progress bar).
    """
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise ValueError(f"duration_s: must be positive, got {duration_s!r}")
    if integrator not in ("fixed", "reference"):
        raise ValueError(f"integrator: expected 'fixed' or 'reference', got {integrator!r}")
    if not (sample_dt_s > 0 and dt_s > 0):
        raise ValueError(f"sample_dt_s / dt_s: must be positive, got {sample_dt_s!r}, {dt_s!r}")
    every = max(1, int(round(sample_dt_s / dt_s)))
    if abs(every * dt_s - sample_dt_s) > 1e-9 * sample_dt_s:
        raise ValueError(f"sample_dt_s: must be a multiple of dt_s ({dt_s} s), got {sample_dt_s}")
    sim = Simulator(model, dt_s=dt_s, limits=limits, min_substeps=min_substeps)
    speed = _as_function(airspeed_mps, "airspeed_mps")
    flaps = _as_function(flap_command_rad, "flap_command_rad", sim.n_flaps)
    n_ticks = int(round(duration_s / dt_s))
    kick_ticks = sorted((int(round(t / dt_s)), float(v)) for t, v in kicks)
    if eta0 is not None:
        sim.set_state(eta=eta0)
    sim.kick(kick_tip_velocity_mps)
    start = time.perf_counter()
    gust_input = GustInput(dt_s, turbulence, gusts)
    if gust_input.active and integrator != "fixed":
        raise ValueError("gusts / turbulence: need the fixed-step integrator (w_g is given per tick)")
    if gust_input.active:
        history = _run_gust(sim, n_ticks, every, speed, flaps, kick_ticks, gust_input)
    elif integrator == "fixed":
        history = _run_fixed(sim, n_ticks, every, speed, flaps, kick_ticks, on_progress)
    else:
        history = _run_reference(sim, n_ticks, every, speed, flaps, kick_ticks, method, rtol, atol)
    history.info.update(integrator=integrator, dt_s=dt_s, sample_dt_s=every * dt_s, duration_s=n_ticks * dt_s,
                        substeps=sim.substeps, h_lambda_max=sim.stability.h_lambda_max,
                        lambda_max_abs=sim.stability.lambda_max_abs, wall_time_s=time.perf_counter() - start,
                        kick_tip_velocity_mps=kick_tip_velocity_mps,
                        nonlinear_stiffness=bool(model.nonlinear is not None and model.nonlinear.stiffness),
                        nonlinear_inertia=bool(model.nonlinear is not None and model.nonlinear.inertia))
    return history


def _history(sim: Simulator, times, states, speeds, flaps, valid, reason, gust=None) -> TimeHistory:
    X = np.array(states).reshape(len(times), -1)
    n = sim.model.n_modes
    tip = np.array([sim.tip(x) for x in X]).reshape(len(times), 4)
    return TimeHistory(time_s=np.array(times), eta=X[:, :n], eta_d=X[:, n:2 * n], x_a=X[:, 2 * n:],
                       airspeed_mps=np.array(speeds), flap_rad=np.array(flaps).reshape(len(times), sim.n_flaps),
                       tip_deflection_m=tip[:, 0], tip_twist_rad=tip[:, 1], tip_deflection_rate_mps=tip[:, 2],
                       tip_twist_rate_rad_s=tip[:, 3], mode_names=sim.mode_names, valid=valid, reason=reason,
                       gust_mps=None if gust is None else np.array(gust, dtype=float),
                       root_bending_moment_nm=sim.root_bending_moments(X))


def _run_gust(sim: Simulator, n_ticks, every, speed, flaps, kick_ticks, gust: GustInput,
              chunk_ticks: int = 200_000) -> TimeHistory:
    """_run_fixed with a vertical gust: w_g from `gust` at the ticks. Constant airspeed and command:
    stretches between kicks in compiled calls (`Simulator.record_gust`, the same arithmetic as
    tick-by-tick `step`s, validity checked on the samples); otherwise tick by tick."""
    dt = sim.dt_s
    logs = [0.0], [sim.x.copy()], [float(speed(0.0))], [sim.actuator.beta.copy()], [], []
    times, states, speeds, flap_log, w_log, turb_log = logs
    pending = list(kick_ticks)
    batched = getattr(speed, "constant", False) and getattr(flaps, "constant", False)
    k = 0
    while k < n_ticks and sim.valid:
        while pending and pending[0][0] <= k:
            sim.kick(pending.pop(0)[1])
        U = float(speed((k + 0.5) * dt))
        if not w_log:
            w_log.append(float(gust.series(0, U)[0])), turb_log.append(gust.turbulence_mps)
        if batched and k % every == 0 and sim.actuator.settled_on(np.asarray(flaps(0.0), float)):
            stop = min(n_ticks, pending[0][0] if pending else n_ticks, k + chunk_ticks)
            n = (stop - k) // every * every
            if n > 0:
                w = gust.series(n, U)
                block = sim.record_gust(w, every, U)
                for j, row in enumerate(block):
                    times.append((k + (j + 1) * every) * dt), states.append(row), speeds.append(U)
                    flap_log.append(sim.actuator.beta.copy()), w_log.append(float(w[(j + 1) * every]))
                    turb_log.append(float(gust.turbulence_series[(j + 1) * every]))
                k += n
                continue
        if not sim.step(U, flaps((k + 0.5) * dt), gust.pair(U)):
            break
        k += 1
        if k % every == 0:
            times.append(sim.time_s), states.append(sim.x.copy()), speeds.append(U)
            flap_log.append(sim.actuator.beta.copy()), w_log.append(sim.gust_mps), turb_log.append(gust.turbulence_mps)
    history = _history(sim, times, states, speeds, flap_log, sim.valid, sim.reason, w_log[:len(times)])
    if gust.turbulence is not None:
        history.turbulence_mps = np.array(turb_log[:len(times)])
    return history


PROGRESS_INTERVAL_S = 1.0   # simulated time between on_progress calls of `simulate`


def _run_fixed(sim: Simulator, n_ticks, every, speed, flaps, kick_ticks, on_progress=None) -> TimeHistory:
    dt = sim.dt_s
    times, states, speeds, flap_log = [0.0], [sim.x.copy()], [float(speed(0.0))], [sim.actuator.beta.copy()]
    pending = list(kick_ticks)
    if getattr(speed, "constant", False) and getattr(flaps, "constant", False):
        return _run_fixed_batched(sim, n_ticks, every, speed(0.0), flaps(0.0), pending, (times, states, speeds, flap_log),
                                  on_progress)
    report = max(1, int(round(PROGRESS_INTERVAL_S / dt)))
    for k in range(n_ticks):
        if on_progress is not None and k % report == 0:
            on_progress(k * dt)
        while pending and pending[0][0] <= k:
            sim.kick(pending.pop(0)[1])
        t_mid = (k + 0.5) * dt
        if not sim.step(speed(t_mid), flaps(t_mid)):
            break
        if sim.ticks % every == 0:
            times.append(sim.time_s)
            states.append(sim.x.copy())
            speeds.append(sim.airspeed_mps)
            flap_log.append(sim.actuator.beta.copy())
    return _history(sim, times, states, speeds, flap_log, sim.valid, sim.reason)


def _run_fixed_batched(sim: Simulator, n_ticks, every, speed, flaps, pending, logs, on_progress=None) -> TimeHistory:
    """_run_fixed for constant airspeed and command: whole stretches between kicks in one compiled call.

    The kernel records the state every `every` ticks; validity is then checked on the samples (the
    run is held at the first invalid one, as `_run_fixed` would be within `every` ticks). The same
    arithmetic as tick-by-tick stepping while the servos rest on their command.
    """
    times, states, speeds, flap_log = logs
    k = 0
    while k < n_ticks and sim.valid:
        while pending and pending[0][0] <= k:
            sim.kick(pending.pop(0)[1])
        if not sim.actuator.settled_on(np.asarray(flaps, float)) or k % every:
            stop = min(n_ticks, (k // every + 1) * every)  # servos still moving: tick by tick to the next sample
            if not sim.advance(stop - k, speed, flaps):
                break
            k = stop
            if sim.ticks % every == 0:
                times.append(sim.time_s), states.append(sim.x.copy()), speeds.append(sim.airspeed_mps)
                flap_log.append(sim.actuator.beta.copy())
            continue
        stop = min(n_ticks, pending[0][0] if pending else n_ticks)
        if on_progress is not None:   # compiled stretches of about PROGRESS_INTERVAL_S, reported between them
            on_progress(k * sim.dt_s)
            stop = min(stop, k + every * max(1, int(round(PROGRESS_INTERVAL_S / (every * sim.dt_s)))))
        n_samples = (stop - k) // every
        if n_samples == 0:
            sim.advance(stop - k, speed, flaps)
            k = stop
            continue
        block = sim.record(n_samples, every, speed)
        for row in block:
            times.append((k + every) * sim.dt_s)
            states.append(row)
            speeds.append(sim.airspeed_mps)
            flap_log.append(sim.actuator.beta.copy())
            k += every
        if not sim.valid:
            break
    return _history(sim, times, states, speeds, flap_log, sim.valid, sim.reason)


def _run_reference(sim: Simulator, n_ticks, every, speed, flaps, kick_ticks, method, rtol, atol) -> TimeHistory:
    dt, kernel, act = sim.dt_s, sim.kernel, sim.actuator
    F, N = sim.n_flaps, sim.n_states
    u = np.zeros(kernel.n_inputs)

    def fun(t, y):  # y = [x (aeroelastic), beta (F), beta_t (F)]: the actuators integrated with the wing
        out = np.empty_like(y)
        if F:
            servo = act.derivative(y[N:N + F], y[N + F:], np.asarray(flaps(t), float).reshape(-1))
            u[:F], u[F:2 * F], u[2 * F:3 * F] = y[N:N + F], servo[:F], servo[F:]
            out[N:] = servo
        kernel.derivative(y[:N], float(speed(t)), u, out[:N])
        return out

    twist_event = lambda t, x: sim.limit_margins(x)[0]
    deflection_event = lambda t, x: sim.limit_margins(x)[1]
    for event in (twist_event, deflection_event):
        event.terminal = True
    sample_ticks = np.arange(0, n_ticks + 1, every)
    boundaries = [k for k, _ in kick_ticks if 0 < k < n_ticks] + [n_ticks]
    kicks = dict(kick_ticks)
    x = np.concatenate([sim.x, act.beta, act.beta_t])
    if 0 in kicks:
        sim.kick(kicks[0], x)
    times, states = [], []
    lo, nfev, valid, reason = 0, 0, True, ""
    from scipy.integrate import solve_ivp

    for hi in boundaries:
        ticks = sample_ticks[(sample_ticks >= lo) & (sample_ticks <= hi)]
        sol = solve_ivp(fun, (lo * dt, hi * dt), x, method=method, t_eval=ticks * dt, rtol=rtol, atol=atol,
                        events=(twist_event, deflection_event))
        nfev += sol.nfev
        if sol.status == -1:
            valid, reason = False, f"reference integrator ({method}) failed: {sol.message}"
        keep = slice(None) if not times or sol.t.size == 0 or sol.t[0] > times[-1] else slice(1, None)
        times.extend(sol.t[keep])
        states.extend(sol.y.T[keep])
        if sol.status == 1:
            valid = False
            which = "tip twist" if sol.t_events[0].size else "tip deflection"
            t_end = (sol.t_events[0] if sol.t_events[0].size else sol.t_events[1])[0]
            reason = f"{which} beyond the third-order model's validity limit at t = {t_end:.3f} s"
        if not valid:
            break
        x = sol.y[:, -1].copy()
        if hi in kicks and hi < n_ticks:
            sim.kick(kicks[hi], x)
        lo = hi
    speeds = [float(speed(t)) for t in times]
    states = np.array(states).reshape(len(times), N + 2 * F)
    history = _history(sim, times, states[:, :N], speeds, states[:, N:N + F], valid, reason)
    history.info.update(nfev=nfev, method=method, rtol=rtol, atol=atol)
    return history
