"""Linear flutter analysis by eigenvalues of the state-space system (seed §2.3, Eq. 26, §3.3, §3.7).

`eigen_sweep` tracks the aeroelastic branches that start at the in-vacuo modes over an airspeed
range (V-g and V-omega data). `flutter_analysis` finds the flutter speed by root-finding on the
critical damping (largest real part of an oscillatory eigenvalue) and the divergence speed by
root-finding on det A(U) (a real eigenvalue through zero). Speeds in m/s, frequencies in rad/s.

Without a grid from the caller the search adapts to the wing: it starts on 1..100 m/s in 1 m/s
steps and extends in 50 m/s blocks until both the flutter and the divergence speed are found, up to
`SEARCH_LIMIT_MPS` = Mach 0.6 at sea level (204 m/s). The aerodynamic models are incompressible:
beyond Mach 0.6 the Prandtl-Glauert factor 1/sqrt(1 - M^2) exceeds 1.25, so a speed found there
would be no result of these models. Above `INCOMPRESSIBLE_LIMIT_MPS` (Mach 0.3, 102 m/s; factor
1.05) a result stands but compressibility, which these models leave out, starts to matter.
`FlutterResult.searched_mps` says which range was searched.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, linear_sum_assignment

from wing_sim.dynamics.aeroelastic import AeroelasticModel
from wing_sim.structure.galerkin import natural_frequencies_rad_s

__all__ = ["FlutterSweep", "FlutterResult", "eigen_sweep", "flutter_analysis", "critical_damping",
           "SEA_LEVEL_SOUND_SPEED_MPS", "INCOMPRESSIBLE_LIMIT_MPS", "SEARCH_LIMIT_MPS"]

SEA_LEVEL_SOUND_SPEED_MPS = 340.3          # ISA sea level, 15 degC
INCOMPRESSIBLE_LIMIT_MPS = 0.3 * SEA_LEVEL_SOUND_SPEED_MPS   # Mach 0.3: compressibility starts to matter
SEARCH_LIMIT_MPS = 0.6 * SEA_LEVEL_SOUND_SPEED_MPS           # Mach 0.6: the automatic search stops here
_FIRST_GRID_MPS = (1.0, 100.0, 1.0)        # start, stop, step of the first block of the automatic search
_BLOCK_MPS = 50.0                          # each extension of the automatic search


@dataclass(frozen=True)
class FlutterSweep:
    """Tracked branches: speeds (S,), eigenvalues (S, n) complex (1/s), one column per in-vacuo mode."""

    speeds_mps: np.ndarray
    eigenvalues: np.ndarray
    branch_labels: tuple[str, ...]

    @property
    def frequency_rad_s(self) -> np.ndarray:
        return np.abs(self.eigenvalues.imag)

    @property
    def damping_ratio(self) -> np.ndarray:
        """zeta = -Re / |lambda| (positive = damped)."""
        return -self.eigenvalues.real / np.maximum(np.abs(self.eigenvalues), 1e-300)

    @property
    def g(self) -> np.ndarray:
        """V-g structural-damping convention g = -2 zeta (positive = unstable)."""
        return -2.0 * self.damping_ratio

    def to_dict(self) -> dict:
        return {"speeds_mps": self.speeds_mps.tolist(), "branches": list(self.branch_labels),
                "frequency_rad_s": self.frequency_rad_s.T.tolist(), "damping_ratio": self.damping_ratio.T.tolist(),
                "real_part_1_s": self.eigenvalues.real.T.tolist()}


@dataclass(frozen=True)
class FlutterResult:
    """Flutter and divergence speeds (None where not found in the range) and the V-g sweep."""

    flutter_speed_mps: float | None
    flutter_frequency_rad_s: float | None
    divergence_speed_mps: float | None
    sweep: FlutterSweep | None
    unstable_at_lowest_speed: bool = False  # an oscillatory root already grows at the first grid speed
    searched_mps: tuple[float, float] = (float("nan"), float("nan"))  # lowest and highest grid speed, m/s
    adaptive: bool = False                  # the grid was the automatic search's (else the caller's)


def _eigenvalues(model: AeroelasticModel, airspeed_mps: float) -> np.ndarray:
    return np.linalg.eigvals(model.linear_system(airspeed_mps).A)


# A complex pair slower than this fraction of the lowest in-vacuo frequency is a real pair split by
# round-off or by a near-coalescence of static roots: divergence territory, not flutter.
STATIC_FREQUENCY_FRACTION = 0.01


def _static_floor_rad_s(model: AeroelasticModel) -> float:
    return STATIC_FREQUENCY_FRACTION * float(np.min(natural_frequencies_rad_s(model.structure)))


def critical_damping(model: AeroelasticModel, airspeed_mps: float,
                     static_floor_rad_s: float | None = None) -> tuple[float, float]:
    """(largest real part among oscillatory eigenvalues (1/s), its frequency (rad/s)) at U.

    Oscillatory: frequency above static_floor_rad_s (default: STATIC_FREQUENCY_FRACTION of the
    lowest in-vacuo natural frequency; pass it when calling in a loop). (-inf, 0.0) when none is.
    """
    ev = _eigenvalues(model, airspeed_mps)
    if static_floor_rad_s is None:
        static_floor_rad_s = _static_floor_rad_s(model)
    osc = ev[np.abs(ev.imag) > max(1e-8 * max(1.0, np.abs(ev).max()), static_floor_rad_s)]
    if osc.size == 0:
        return -np.inf, 0.0
    k = int(np.argmax(osc.real))
    return float(osc[k].real), float(abs(osc[k].imag))


def _divergence_sign(model: AeroelasticModel, airspeed_mps: float) -> float:
    sign, _ = np.linalg.slogdet(model.linear_system(airspeed_mps).A)
    return float(sign)


def eigen_sweep(model: AeroelasticModel, speeds_mps) -> FlutterSweep:
    """Eigenvalues of the branches born at the in-vacuo modes, tracked by nearest assignment."""
    speeds = np.asarray(speeds_mps, dtype=float)
    omega0 = natural_frequencies_rad_s(model.structure)
    current = 1j * omega0
    tracked = np.empty((speeds.size, omega0.size), dtype=complex)
    for i, U in enumerate(speeds):
        ev = _eigenvalues(model, U)
        candidates = ev[ev.imag >= 0.0]
        cost = np.abs(current[:, None] - candidates[None, :])
        rows, cols = linear_sum_assignment(cost)
        current = current.copy()
        current[rows] = candidates[cols]
        tracked[i] = current
    labels = _branch_labels(model, omega0)
    return FlutterSweep(speeds, tracked, labels)


def _branch_labels(model: AeroelasticModel, omega0: np.ndarray) -> tuple[str, ...]:
    """Name each in-vacuo mode after the generalized coordinate that dominates it."""
    from scipy.linalg import eigh

    s = model.structure
    _, vecs = eigh(s.stiffness, s.mass)
    names = model.mode_names
    return tuple(f"{names[int(np.argmax(np.abs(vecs[:, k])))]} ({w:.3g} rad/s)" for k, w in enumerate(omega0))


def _first_crossing(f, speeds: np.ndarray, values: np.ndarray, tol: float, accept=None) -> float | None:
    """First speed where f goes from negative to >= 0 on the grid, refined by Brent's method.

    accept(root) -> bool, if given, vets each refined root; a rejected one lets the search go on.
    A bracket whose lower end is not finite (f = -inf: nothing to cross there) is skipped.
    """
    for i in range(speeds.size - 1):
        if values[i] < 0.0 <= values[i + 1]:
            if not np.isfinite(values[i]):
                continue
            root = brentq(f, speeds[i], speeds[i + 1], xtol=tol, rtol=1e-12)
            if accept is None or accept(root):
                return root
    return None


def _automatic_grid(stop_mps: float) -> np.ndarray:
    start, _, step = _FIRST_GRID_MPS
    return np.arange(start, stop_mps + 0.5 * step, step)


def flutter_analysis(model: AeroelasticModel, speeds_mps=None, tol_mps: float = 1e-4,
                     track: bool = True, on_speed=None) -> FlutterResult:
    """Flutter (complex pair crossing) and divergence (real root crossing) speeds over the range.

    speeds_mps: the coarse grid that brackets the crossings; None: the automatic search of the
    module docstring (1..100 m/s, extended in 50 m/s blocks up to SEARCH_LIMIT_MPS until both
    are found). Each crossing is refined by Brent's method to tol_mps (> 0). track=False skips the
    V-g sweep. on_speed(U), if given, is called after each grid speed is evaluated (progress).
    """
    if not (tol_mps > 0 and np.isfinite(tol_mps)):
        raise ValueError(f"tol_mps: must be a positive speed tolerance, got {tol_mps!r}")
    adaptive = speeds_mps is None
    speeds = _automatic_grid(_FIRST_GRID_MPS[1]) if adaptive else np.asarray(speeds_mps, dtype=float)
    floor = _static_floor_rad_s(model)
    growth = lambda U: critical_damping(model, U, floor)[0]
    # a real pair that merges into a complex pair with a positive real part makes the critical damping
    # jump up at its birth, with a frequency at the floor: that is not an oscillation crossing zero
    oscillating = lambda U: critical_damping(model, U + tol_mps, floor)[1] > 2.0 * floor
    sign0 = _divergence_sign(model, speeds[0])
    flipped = lambda U: -sign0 * _divergence_sign(model, U)  # -1 before a real root crosses zero, +1 after
    g, d = [], []
    while True:
        for U in speeds[len(g):]:
            g.append(growth(U))
            d.append(flipped(U))
            if on_speed is not None:
                on_speed(float(U))
        flutter = _first_crossing(growth, speeds, np.array(g), tol_mps, accept=oscillating)
        divergence = _first_crossing(flipped, speeds, np.array(d), tol_mps)
        if not adaptive or (flutter is not None and divergence is not None):
            break
        wider = _automatic_grid(min(float(speeds[-1]) + _BLOCK_MPS, SEARCH_LIMIT_MPS))
        if wider.size == speeds.size:
            break                                  # the search limit is reached
        speeds = wider
    frequency = critical_damping(model, flutter, floor)[1] if flutter is not None else None
    sweep = eigen_sweep(model, speeds) if track else None
    return FlutterResult(flutter, frequency, divergence, sweep, bool(g[0] >= 0.0),
                         (float(speeds[0]), float(speeds[-1])), adaptive)
