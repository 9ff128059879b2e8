"""The stateful fixed-step `Simulator` of the aeroelastic wing (offline runs over it: `wing_sim.dynamics.runs`).

`Simulator` is the library object the ROS node is a thin layer over: every `step(airspeed, flaps)`
advances the simulated time by exactly dt_s (time_s = ticks * dt_s) with classical RK4, split into
as many sub-steps as the stiffest retained mode needs (`integrators.stable_substeps`, decided from
the eigenvalues of the linearised A(U) up to `max_airspeed_mps`). Flap commands pass through the
2nd-order actuators (`actuator.FlapActuator`); the airspeed is held over a step.

Validity (third-order beam, seed §2.1): the expansion to 3rd order in the amplitudes holds for
moderate rotations; a state with |tip twist| > 30 deg or |tip deflection| > 40 % of the span (6.4 m
on the HALE wing) is outside it, and any non-finite state is invalid. An invalid state is held:
`step` does nothing until `reset()`, and `state().valid` / `.reason` say why.

Root loads (the load the wing carries into its clamp, in the undeformed root frame), from the
modal internal forces at s = 0 (mode-displacement method):
    bending moment  M = EI v''(0) (N m, positive for upward load), torsion T = GJ phi'(0) (N m, nose up),
    shear           V = -EI v'''(0) (N, positive up).
At the clamped root v' = phi = 0, so the exact curvatures reduce to v'' and phi' there: the moments
carry no third-order correction. This is chosen over summing the inertial and aerodynamic loads
along the span because the aerodynamic interface exposes only generalised (projected) loads, not
the station-wise lift. Its cost is modal truncation: for a uniform static load and P bending modes
the moment converges like P^-2 and the shear like P^-1 (test_simulator measures both).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wing_sim.dynamics.actuator import FlapActuator
from wing_sim.dynamics.integrators import StepStability, stable_substeps
from wing_sim.dynamics.kernel import FastRHS
from wing_sim.structure.beam_modes import bending_shapes, torsion_shapes

__all__ = ["Simulator", "SimState", "ValidityLimits"]


@dataclass(frozen=True)
class ValidityLimits:
    """Model-validity range of the third-order beam: |tip twist| (rad) and |tip deflection| / span."""

    max_tip_twist_rad: float = math.radians(30.0)
    max_tip_deflection_fraction: float = 0.4


@dataclass(frozen=True)
class SimState:
    """Snapshot of the simulator at one tick (copies; SI units). eta = [q (m), p (rad)], eta_d their
    rates. A run's samples are one `dynamics.history.TimeHistory`; the plain form of one ~/tip_state
    message is `wing_sim_msgs_py.conversions.TipState` (the contract's per-message type)."""

    time_s: float
    ticks: int
    eta: np.ndarray
    eta_d: np.ndarray
    x_a: np.ndarray
    airspeed_mps: float
    flap_rad: np.ndarray
    flap_rate_rad_s: np.ndarray
    tip_deflection_m: float
    tip_twist_rad: float
    tip_deflection_rate_mps: float
    tip_twist_rate_rad_s: float
    root_shear_n: float
    root_bending_moment_nm: float
    root_torsion_nm: float
    valid: bool
    reason: str


class Simulator:
    """Fixed-step real-time simulator of one wing model (see the module docstring).

    model: an `AeroelasticModel` of a cantilever `Wing`; dt_s: the step (s); limits: validity range;
    stability_margin: RK4 sub-steps keep dt_sub |lambda| <= margin * stability radius;
    max_airspeed_mps: the sub-step count is sized for airspeeds up to this (re-sized if exceeded);
    min_substeps: at least this many RK4 sub-steps per step (accuracy, e.g. energy over long runs).
    """

    def __init__(self, model, dt_s: float = 0.001, limits: ValidityLimits = ValidityLimits(),
                 stability_margin: float = 0.5, max_airspeed_mps: float = 100.0, min_substeps: int = 1):
        from wing_sim.wing import Wing

        if not isinstance(model.model, Wing):
            raise ValueError(f"model: Simulator needs a cantilever Wing model, got {type(model.model).__name__}")
        if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s: must be a positive finite step in s, got {dt_s!r}")
        if not max_airspeed_mps > 0:
            raise ValueError(f"max_airspeed_mps: must be positive, got {max_airspeed_mps!r}")
        if isinstance(min_substeps, bool) or not isinstance(min_substeps, (int, np.integer)) or min_substeps < 1:
            raise ValueError(f"min_substeps: must be an integer >= 1, got {min_substeps!r}")
        self.min_substeps = int(min_substeps)
        self.model = model
        self.dt_s = float(dt_s)
        self.limits = limits
        self.stability_margin = float(stability_margin)
        self.kernel = FastRHS(model)  # the compiled right-hand side and RK4 of every run
        self._inputs: dict[int, np.ndarray] = {}
        # at most 29 instance attributes: CPython 3.11 shares the attribute keys of instances (fast self.x
        # loads and stores, ~30 per step) only below 30; the gust input had brought it to 31. Caches and
        # rarely read operands are grouped (test_simulator checks the count).
        self._cache: dict[tuple, object] = {}  # ("fractions", substeps), ("shape", n_points): see their users
        self._gust_index = model.gust_input
        self.gust_mps = 0.0  # the vertical gust velocity at the end of the last tick, m/s
        self.actuator = FlapActuator(model.model.flaps)
        basis = model.structure.basis
        self._P, self._n = basis.n_bending, basis.n_modes
        self._span_m = basis.length_m
        self._tip_phi, self._tip_theta = basis.tip_phi.copy(), basis.tip_theta.copy()
        zero = np.zeros(1)
        wing = model.model
        self._root_modes = (wing.ei_flap_n_m2 * bending_shapes(zero, basis.length_m, self._P, 2)[0],   # moment
                            -wing.ei_flap_n_m2 * bending_shapes(zero, basis.length_m, self._P, 3)[0],  # shear
                            wing.gj_n_m2 * torsion_shapes(zero, basis.length_m, basis.n_torsion, 1)[0])  # torsion
        self.x = np.zeros(model.n_states)
        # the flap inputs (3F) first, then any further inputs; the w_g entry stays 0 outside advance/record
        self._u = np.zeros(self.kernel.n_inputs)
        self._n_flaps = self.actuator.n_flaps  # fixed with the model
        self._command = np.zeros(self.n_flaps)
        self._stability_speed = 0.0
        self._size_substeps(float(max_airspeed_mps))
        self.reset()

    @classmethod
    def from_params(cls, wing="hale", aero_model: str = "wagner", bending_modes: int = 5, torsion_modes: int = 5,
                    nonlinear_stiffness: bool = True, nonlinear_inertia: bool = True,
                    structural_damping: float | None = None, dt_s: float = 0.001, **options) -> Simulator:
        """Build the model from a wing preset/path (or a `Wing`) and wrap it.

        structural_damping: modal damping ratio (None: the wing file's). options: `limits`,
        `stability_margin`, `max_airspeed_mps`, `min_substeps` go to the constructor; anything else (e.g. states=8 for
        peters2d) to the aerodynamic model.
        """
        from wing_sim.dynamics.aeroelastic import build_model
        from wing_sim.wing import load_wing

        sim_keys = ("limits", "stability_margin", "max_airspeed_mps", "min_substeps")
        sim_options = {k: options.pop(k) for k in sim_keys if k in options}
        for name, value in (("bending_modes", bending_modes), ("torsion_modes", torsion_modes)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name}: must be an integer >= 1, got {value!r}")
        if structural_damping is not None and not 0 <= structural_damping < 1:
            raise ValueError(f"structural_damping: a damping ratio in [0, 1), got {structural_damping!r}")
        model_data = load_wing(wing) if isinstance(wing, (str, bytes)) or hasattr(wing, "__fspath__") else wing
        model = build_model(model_data, int(bending_modes), int(torsion_modes), aero_model=aero_model,
                            nonlinear_stiffness=bool(nonlinear_stiffness), nonlinear_inertia=bool(nonlinear_inertia),
                            damping_ratio=structural_damping, **options)
        return cls(model, dt_s=dt_s, **sim_options)

    # -- description -------------------------------------------------------------------------------
    @property
    def n_flaps(self) -> int:
        return self.actuator.n_flaps

    @property
    def flap_limits_rad(self) -> np.ndarray:
        """(F,) deflection limits, rad (symmetric: -limit .. +limit)."""
        return self.actuator.limit_rad.copy()

    @property
    def mode_names(self) -> tuple[str, ...]:
        return self.model.mode_names

    @property
    def n_states(self) -> int:
        return self.model.n_states

    @property
    def time_s(self) -> float:
        return self.ticks * self.dt_s

    @property
    def substeps(self) -> int:
        return self.stability.substeps

    def _size_substeps(self, airspeed_mps: float) -> None:
        speeds = np.linspace(0.0, airspeed_mps, 4)
        eig = np.concatenate([np.linalg.eigvals(self.model.linear_system(u).A) for u in speeds])
        st = stable_substeps(eig, self.dt_s, self.stability_margin)
        if st.substeps < self.min_substeps:
            k = self.min_substeps
            st = StepStability(st.dt_s, k, st.lambda_max_abs, st.h_lambda_max * st.substeps / k,
                               st.limiting_ratio * st.substeps / k, st.margin)
        self.stability: StepStability = st
        self._h = self.dt_s / self.stability.substeps
        self._stability_speed = airspeed_mps

    # -- state changes -----------------------------------------------------------------------------
    def reset(self) -> None:
        """Undeformed wing at rest, zero time, actuators at zero, airspeed 0, valid."""
        self.x[:] = 0.0
        self.ticks = 0
        self.airspeed_mps = 0.0
        self.actuator.reset()
        self._command[:] = 0.0
        self._u[:] = 0.0
        self.gust_mps = 0.0
        self.valid, self.reason = True, ""

    def kick(self, tip_velocity_mps: float = 0.5, x: np.ndarray | None = None) -> None:
        """Add a first-bending-mode velocity giving the tip an upward velocity of tip_velocity_mps (m/s).

        An impulse from rest: the wing then flutters above the flutter speed. Ignored while invalid.
        x: kick this state vector (its first n_states entries) instead of the simulator's own.
        """
        v = float(tip_velocity_mps)
        if not math.isfinite(v):
            raise ValueError(f"tip_velocity_mps: must be finite, got {tip_velocity_mps!r}")
        if x is not None:
            x[self._n] += v / self._tip_phi[0]
        elif self.valid:
            self.x[self._n] += v / self._tip_phi[0]

    def set_state(self, eta=None, eta_d=None, x_a=None) -> None:
        """Overwrite parts of the state (initial conditions for offline runs); checks validity."""
        n, na = self._n, self.model.n_aero_states
        for value, lo, size, name in ((eta, 0, n, "eta"), (eta_d, n, n, "eta_d"), (x_a, 2 * n, na, "x_a")):
            if value is None:
                continue
            arr = np.asarray(value, dtype=float)
            if arr.shape != (size,):
                raise ValueError(f"{name}: expected shape ({size},), got {arr.shape}")
            self.x[lo:lo + size] = arr
        self._check_validity()

    def _check_command(self, airspeed_mps, flap_command_rad) -> None:
        try:
            U = float(airspeed_mps)
        except (TypeError, ValueError):
            raise ValueError(f"airspeed_mps: expected a number, got {airspeed_mps!r}") from None
        if not math.isfinite(U) or U < 0:
            raise ValueError(f"airspeed_mps: must be finite and non-negative, got {airspeed_mps!r}")
        if flap_command_rad is None:
            self._command[:] = 0.0
            return
        cmd = np.asarray(flap_command_rad, dtype=float).reshape(-1)
        if cmd.shape != (self.n_flaps,):
            raise ValueError(f"flap_command_rad: expected {self.n_flaps} value(s), one per flap, got {cmd.size}")
        if not all(math.isfinite(v) for v in cmd.tolist()):
            raise ValueError(f"flap_command_rad: must be finite, got {cmd.tolist()}")
        self._command[:] = cmd

    def _gust_ends(self, gust_mps) -> tuple[float, float]:
        """(w_g at the tick's start, at its end), m/s, from one value held over the tick or a (start, end) pair."""
        kind = type(gust_mps)
        if kind is float or kind is int:
            w0 = w1 = float(gust_mps)
        elif kind is tuple and len(gust_mps) == 2 and type(gust_mps[0]) is float and type(gust_mps[1]) is float:
            w0, w1 = gust_mps   # the node's (start, end) pair every tick: no conversion
        elif isinstance(gust_mps, (float, int)) and not isinstance(gust_mps, bool):
            w0 = w1 = float(gust_mps)
        else:
            try:
                w = np.asarray(gust_mps, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise ValueError(f"gust_mps: expected a number or (start, end) in m/s, got {gust_mps!r}") from None
            if w.size not in (1, 2):
                raise ValueError(f"gust_mps: expected one value or (start, end) in m/s, got {gust_mps!r}")
            w0, w1 = float(w[0]), float(w[-1])
        if not (math.isfinite(w0) and math.isfinite(w1)):
            raise ValueError(f"gust_mps: must be finite, got {gust_mps!r}")
        return w0, w1

    def _fractions_of(self, substeps: int) -> np.ndarray:
        """The 3 * substeps RK4 input points of a tick (start, middle, end of each sub-step), in units of dt_s."""
        fractions = self._cache.get(("fractions", substeps))
        if fractions is None:
            j = np.arange(substeps)
            fractions = self._cache["fractions", substeps] = np.column_stack([j, j + 0.5, j + 1.0]).ravel() / substeps
        return fractions

    def _write_gust(self, column: np.ndarray, w0: float, w1: float, substeps: int) -> None:
        """w_g (m/s) at the tick's 3 * substeps RK4 input points into column: held, or linear from w0 to w1."""
        if w0 == w1:
            column[:] = w0
        elif substeps == 1:  # start, middle, end of the tick: three element writes cost less than two array calls
            dw = w1 - w0  # the arithmetic of the branch below and of record_gust: w0 + dw * fraction
            column[0], column[1], column[2] = w0 + dw * 0.0, w0 + dw * 0.5, w0 + dw * 1.0
        else:  # linear within the tick, at the sub-step points
            np.multiply(self._fractions_of(substeps), w1 - w0, out=column)
            column += w0

    def step(self, airspeed_mps: float, flap_command_rad: np.ndarray | None = None, gust_mps=0.0) -> bool:
        """Advance exactly dt_s at airspeed U (m/s) with flap commands (rad, saturated by the actuators)
        and the vertical gust velocity gust_mps (m/s, up; one value held over the tick, or the values at
        the tick's start and end, linearly interpolated: `wing_sim.aero.gust`).

        Returns the validity after the step. Bad input (non-finite or negative airspeed, wrong-length
        or non-finite flap array, non-finite gust) raises ValueError before anything changes. No-op while invalid.
        """
        self._check_command(airspeed_mps, flap_command_rad)
        if gust_mps.__class__ is float and gust_mps == 0.0:  # no gust (the default; the node's without one):
            gust, w1 = False, gust_mps                        # no call, and w_g = 0 comes with u's rows
        else:
            gust, (w0, w1) = True, self._gust_ends(gust_mps)
        if not self.valid:
            return False
        U = float(airspeed_mps)
        if U > self._stability_speed:
            self._size_substeps(max(U, 1.25 * self._stability_speed))
        self.airspeed_mps = U
        act, h, u, k = self.actuator, self._h, self._u, self.stability.substeps
        inputs = self._inputs.get(k)
        if inputs is None:
            inputs = self._inputs[k] = np.zeros((3 * k, self.kernel.n_inputs))
        if self._n_flaps and act.settled_on(self._command):
            inputs[:] = act.inputs(u)  # servos at rest on their commands: constant inputs
        elif self._n_flaps:  # actuator outputs at the start, middle and end of every sub-step
            inputs[0] = act.inputs(u)
            for j in range(k):
                act.advance(self._command, 0.5 * h)
                inputs[3 * j + 1] = act.inputs(u)
                act.advance(self._command, 0.5 * h)
                inputs[3 * j + 2] = act.inputs(u)
                if j + 1 < k:
                    inputs[3 * j + 3] = inputs[3 * j + 2]
        if gust:
            self._write_gust(inputs[:, self._gust_index], w0, w1, k)
        elif not self._n_flaps:  # rows not filled from u: an earlier gust may be left in them
            inputs[:, self._gust_index] = 0.0
        self.gust_mps = w1
        self.kernel.step(self.x, U, inputs, self.dt_s, k)
        self.ticks += 1
        return self._check_validity()

    def warm_up(self) -> None:
        """Load the compiled step before a real-time loop starts: one zero-length FastRHS step on a
        copy of the state. numba loads (or compiles) its machine code at the first call of a process
        (~0.5 s, and ~57 000 Python objects that live on); after that this costs ~20 us. The state,
        time and later results are unchanged (the operands are formed again for the next airspeed)."""
        k = self.stability.substeps
        self.kernel.step(self.x.copy(), self.airspeed_mps, np.zeros((3 * k, self.kernel.n_inputs)), 0.0, k)

    def advance(self, n_ticks: int, airspeed_mps: float, flap_command_rad: np.ndarray | None = None,
                gust_mps: float = 0.0) -> bool:
        """n_ticks steps at a constant airspeed, flap command and gust velocity (m/s), in one compiled call
        where possible.

        Identical arithmetic to n_ticks calls of `step` while the servos rest on their command (the
        inputs are then constant); otherwise it is those calls. Validity is checked at the end of the
        batch (so a run may pass the limits by up to n_ticks - 1 ticks before it is held).
        """
        self._check_command(airspeed_mps, flap_command_rad)
        if self.n_flaps and not self.actuator.settled_on(self._command):
            for _ in range(n_ticks):
                if not self.step(airspeed_mps, flap_command_rad, gust_mps):
                    return False
            return True
        w = self._gust_ends(gust_mps)[0]
        if not self.valid or n_ticks < 1:
            return self.valid
        U = float(airspeed_mps)
        if U > self._stability_speed:
            self._size_substeps(max(U, 1.25 * self._stability_speed))
        self.airspeed_mps = U
        self.gust_mps = w
        self.kernel.step(self.x, U, self._inputs_with_gust(w), n_ticks * self.dt_s, n_ticks * self.stability.substeps)
        self._u[self._gust_index] = 0.0
        self.ticks += n_ticks
        return self._check_validity()

    def record(self, n_samples: int, every: int, airspeed_mps: float, gust_mps: float = 0.0) -> np.ndarray:
        """n_samples x every ticks at constant airspeed and gust velocity (m/s) with the servos at rest,
        one compiled call.

        Returns the states after every `every` ticks (n_samples, n_states), cut at the first sample
        outside the validity range (where the simulator is then held, like `step`).
        """
        U = float(airspeed_mps)
        w = self._gust_ends(gust_mps)[0]
        if U > self._stability_speed:
            self._size_substeps(max(U, 1.25 * self._stability_speed))
        self.airspeed_mps = U
        self.gust_mps = w
        out = np.empty((n_samples, self.n_states))
        k = self.stability.substeps
        self.kernel.record(self.x, U, self._inputs_with_gust(w), every * self.dt_s, every * k, out)
        self._u[self._gust_index] = 0.0
        return self._keep_valid(out, every)

    def record_gust(self, gust_ticks_mps: np.ndarray, every: int, airspeed_mps: float) -> np.ndarray:
        """len(gust_ticks_mps) - 1 ticks at constant airspeed with the servos at rest, w_g given at the tick
        times (m/s; linearly interpolated within each tick, as `step` with (start, end)), one compiled call.

        The same arithmetic as those `step` calls. Returns the states after every `every` ticks,
        cut at the first sample outside the validity range (then held, like `step`).
        """
        U = float(airspeed_mps)
        gust = np.ascontiguousarray(gust_ticks_mps, dtype=float)
        if gust.ndim != 1 or gust.size < 2 or not np.isfinite(gust).all():
            raise ValueError("gust_ticks_mps: expected at least two finite values (m/s), one per tick time")
        if not self.valid:
            return np.empty((0, self.n_states))
        if U > self._stability_speed:
            self._size_substeps(max(U, 1.25 * self._stability_speed))
        self.airspeed_mps = U
        k = self.stability.substeps
        n_samples = (gust.size - 1) // every
        out = np.empty((n_samples, self.n_states))
        self.kernel.record_gust(self.x, U, self.inputs(), self._gust_index, gust[:n_samples * every + 1],
                                self._fractions_of(k), self.dt_s, k, every, out)
        self.gust_mps = float(gust[n_samples * every])
        return self._keep_valid(out, every)

    def _keep_valid(self, out: np.ndarray, every: int) -> np.ndarray:
        """Recorded rows up to the first invalid one (the state then set to it), ticks counted."""
        n_samples = out.shape[0]
        bad = self._invalid_rows(out)
        if bad < n_samples:
            out = out[:bad + 1]
            self.x[:] = out[-1]
        self.ticks += every * out.shape[0]
        self._check_validity()
        return out

    def inputs(self) -> np.ndarray:
        """The kernel's input vector u now (an internal buffer): the actuators' [beta, beta_t, beta_tt] first,
        w_g = 0 (a tick's gust goes into its input rows, not here)."""
        return self.actuator.inputs(self._u)

    def _inputs_with_gust(self, gust_mps: float) -> np.ndarray:
        """`inputs()` with w_g = gust_mps held (m/s), for one compiled call; the caller sets it back to 0."""
        u = self.actuator.inputs(self._u)
        u[self._gust_index] = gust_mps
        return u

    def _invalid_rows(self, rows: np.ndarray) -> int:
        """Index of the first row outside the validity range (or non-finite), len(rows) if none."""
        P, n, lim = self._P, self._n, self.limits
        finite = np.isfinite(rows).all(axis=1)
        with np.errstate(invalid="ignore"):
            twist = np.abs(rows[:, P:n] @ self._tip_theta)
            deflection = np.abs(rows[:, :P] @ self._tip_phi)
            bad = ~finite | (twist > lim.max_tip_twist_rad) | (deflection > lim.max_tip_deflection_fraction * self._span_m)
        hits = np.flatnonzero(bad)
        return int(hits[0]) if hits.size else rows.shape[0]

    def limit_margins(self, x: np.ndarray) -> tuple[float, float]:
        """How far state x is inside the validity range: (twist margin rad, deflection margin m), > 0 inside."""
        P, n, lim = self._P, self._n, self.limits
        return (lim.max_tip_twist_rad - abs(float(self._tip_theta @ x[P:n])),
                lim.max_tip_deflection_fraction * self._span_m - abs(float(self._tip_phi @ x[:P])))

    def _check_validity(self) -> bool:
        x, P, n = self.x, self._P, self._n
        if not math.isfinite(x.sum()):  # a NaN or inf anywhere (or values so large the sum overflows)
            self.valid, self.reason = False, f"non-finite state at t = {self.time_s:.6f} s"
            return False
        twist = float(self._tip_theta @ x[P:n])
        deflection = float(self._tip_phi @ x[:P])
        lim = self.limits
        if abs(twist) > lim.max_tip_twist_rad:
            self.valid = False
            self.reason = (f"tip twist {math.degrees(twist):.1f} deg beyond the third-order model's validity "
                           f"limit {math.degrees(lim.max_tip_twist_rad):.1f} deg at t = {self.time_s:.3f} s")
        elif abs(deflection) > lim.max_tip_deflection_fraction * self._span_m:
            self.valid = False
            self.reason = (f"tip deflection {deflection:.2f} m beyond the third-order model's validity limit "
                           f"{lim.max_tip_deflection_fraction * self._span_m:.2f} m "
                           f"({100 * lim.max_tip_deflection_fraction:.0f} % of span) at t = {self.time_s:.3f} s")
        return self.valid

    # -- outputs -----------------------------------------------------------------------------------
    def tip(self, x: np.ndarray | None = None) -> tuple[float, float, float, float]:
        """(tip deflection m, tip twist rad, their rates m/s, rad/s) of state x (default: current)."""
        x = self.x if x is None else x
        P, n = self._P, self._n
        return (float(self._tip_phi @ x[:P]), float(self._tip_theta @ x[P:n]),
                float(self._tip_phi @ x[n:n + P]), float(self._tip_theta @ x[n + P:2 * n]))

    def outputs(self, states: np.ndarray) -> np.ndarray:
        """(N, 7) of each row of states (rows of n_states): `tip` (deflection m, twist rad, their rates
        m/s, rad/s) then `root_loads` (shear N, bending moment N m, torsion N m). Summed term by term in
        mode order, which here gives `tip`'s and `root_loads`' dot products bit for bit (a matrix
        product would not: another summation order)."""
        x = np.asarray(states, dtype=float)
        P, n = self._P, self._n
        moment, shear, torsion = self._root_modes
        out = np.empty((x.shape[0], 7))
        for k, (first, vector) in enumerate(((0, self._tip_phi), (P, self._tip_theta), (n, self._tip_phi),
                                             (n + P, self._tip_theta), (0, shear), (0, moment), (P, torsion))):
            column = x[:, first] * vector[0]
            for j in range(1, vector.size):
                column = column + x[:, first + j] * vector[j]
            out[:, k] = column
        return out

    def root_bending_moments(self, states: np.ndarray) -> np.ndarray:
        """Root bending moment EI v''(0) (N m) of each row of states (rows of n_states), as `root_loads`."""
        return np.asarray(states)[:, :self._P] @ self._root_modes[0]

    def root_loads(self, x: np.ndarray | None = None) -> tuple[float, float, float]:
        """(shear N, bending moment N m, torsion N m) at the root, module docstring's convention."""
        x = self.x if x is None else x
        P, n = self._P, self._n
        moment, shear, torsion = self._root_modes
        return float(shear @ x[:P]), float(moment @ x[:P]), float(torsion @ x[P:n])

    def state(self) -> SimState:
        """A snapshot (copies of the arrays) of the current state."""
        n = self._n
        tip = self.tip()
        loads = self.root_loads()
        return SimState(
            time_s=self.time_s, ticks=self.ticks, eta=self.x[:n].copy(), eta_d=self.x[n:2 * n].copy(),
            x_a=self.x[2 * n:].copy(), airspeed_mps=self.airspeed_mps, flap_rad=self.actuator.beta.copy(),
            flap_rate_rad_s=self.actuator.beta_t.copy(), tip_deflection_m=tip[0], tip_twist_rad=tip[1],
            tip_deflection_rate_mps=tip[2], tip_twist_rate_rad_s=tip[3], root_shear_n=loads[0],
            root_bending_moment_nm=loads[1], root_torsion_nm=loads[2], valid=self.valid, reason=self.reason)

    def shape(self, n_points: int = 33, x: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Deformed elastic axis of state x (default: current) at n_points equally spaced stations:
        (s_m, v_m up, phi_rad nose up)."""
        if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) or n_points < 2:
            raise ValueError(f"n_points: must be an integer >= 2, got {n_points!r}")
        cached = self._cache.get(("shape", int(n_points)))
        if cached is None:
            basis = self.model.structure.basis
            s = np.linspace(0.0, basis.length_m, int(n_points))
            cached = (s, bending_shapes(s, basis.length_m, basis.n_bending), torsion_shapes(s, basis.length_m, basis.n_torsion))
            if len(self._cache) > 16:
                self._cache.clear()
            self._cache["shape", int(n_points)] = cached
        s, phi, theta = cached
        P, n = self._P, self._n
        x = self.x if x is None else x
        return s.copy(), phi @ x[:P], theta @ x[P:n]


def __getattr__(name: str):
    """`simulate` and `TimeHistory` moved to wing_sim.dynamics.runs; the old import path still works."""
    if name in ("simulate", "TimeHistory"):
        from wing_sim.dynamics import runs

        return getattr(runs, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
