"""Continuous vertical turbulence: Dryden and von Karman spectra and their seeded time-domain generator.

Spectra (one-sided, in rad/s of time, frozen turbulence at airspeed U; sigma the rms vertical
velocity m/s, L the length scale m, T = L / U s), after MIL-F-8785C §3.7 / MIL-HDBK-1797:

  Dryden      Phi_w(w) = sigma^2 (T / pi) (1 + 3 (T w)^2) / (1 + (T w)^2)^2
  von Karman  Phi_w(w) = sigma^2 (T / pi) (1 + (8/3) (1.339 T w)^2) / (1 + (1.339 T w)^2)^(11/6)

each with  int_0^inf Phi_w dw = sigma^2. The generator passes unit white noise through a rational
shaping filter F(s) = sigma sqrt(T) G(T s), G(0) = 1, whose output has Phi_w = |F(i w)|^2 / pi:

  Dryden      G(p) = (1 + sqrt(3) p) / (1 + p)^2                                   (exact)
  von Karman  G(p) = (1 + sqrt(8/3) s') / (1 + s')^2 * R(s'),  s' = 1.339 p, with R(s') Oustaloup's
              recursive approximation of (1 + s')^(1/6) (9 zero/pole pairs on 1 <= |s'| <= 1e5; Oustaloup
              et al., IEEE Trans. Circuits Syst. I 47 (2000) 25-39). MIL-HDBK-1797's 3rd-order fit rolls off
              as w^-2 from T w ~ 10 on: with T = 21 s (L = 533.4 m at 25 m/s) it is 50 % low at 10 rad/s.

In state space the filter is dx/dt = (a / T) x + (b / sqrt(T)) n(t), w_g = sigma c x, with n unit-
intensity white noise (E[n(t) n(t')] = delta(t - t')); the stationary covariance P0 of x solves
a P0 + P0 a^T + b b^T = 0 and does not depend on U, L or sigma (so an airspeed change keeps x in
its stationary distribution). The generator steps it EXACTLY at the tick dt (no discretisation
error): x_{k+1} = Phi x_k + Gd n_k, Phi = exp(a dt / T), Gd Gd^T = int_0^dt e^{a s/T} b b^T e^{a^T s/T} ds / T
(Van Loan), n_k ~ N(0, I) from a seeded numpy Generator (PCG64), x_0 ~ N(0, P0) (stationary start).
The draw order is fixed (x_0 first, then one row of n per tick), so a seed gives the same series
whether it is generated tick by tick (the node) or in blocks (offline runs).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.linalg import expm, solve_continuous_lyapunov

__all__ = ["TurbulenceSpec", "TurbulenceGenerator", "TURBULENCE_MODELS", "dryden_psd", "von_karman_psd",
           "turbulence_psd", "shaping_filter", "parse_turbulence"]

TURBULENCE_MODELS = ("dryden", "von_karman")
VON_KARMAN_A = 1.339  # MIL-F-8785C: the constant that makes int Phi_w = sigma^2
# von Karman's fractional factor (1 + s')^(1/6), s' = 1.339 T s: Oustaloup's recursive approximation of
# s'^(1/6) on the band 1 <= |s'| <= 1e5 with 2 N + 1 = 9 zero/pole pairs (flat below the band, as is
# (1 + s')^(1/6)); power error <= 1.3 % for |s'| <= 3e4 (test_turbulence), variance 0.5 % low
OUSTALOUP_BAND = (1.0, 1.0e5)
OUSTALOUP_ORDER = 4


@dataclass(frozen=True)
class TurbulenceSpec:
    """Plain data of a continuous-turbulence case: model ('dryden' | 'von_karman'), rms vertical
    velocity sigma_mps (m/s), length scale length_m (m), seed of the noise (int >= 0)."""

    model: str = "dryden"
    sigma_mps: float = 1.0
    length_m: float = 533.4
    seed: int = 0

    def __post_init__(self):
        if self.model not in TURBULENCE_MODELS:
            raise ValueError(f"turbulence model: expected one of {', '.join(TURBULENCE_MODELS)}, got {self.model!r}")
        if not (isinstance(self.sigma_mps, (int, float)) and math.isfinite(self.sigma_mps) and self.sigma_mps >= 0):
            raise ValueError(f"sigma: must be a finite rms velocity >= 0 m/s, got {self.sigma_mps!r}")
        if not (isinstance(self.length_m, (int, float)) and math.isfinite(self.length_m) and self.length_m > 0):
            raise ValueError(f"length: must be a positive finite length scale in m, got {self.length_m!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed: must be an integer >= 0, got {self.seed!r}")

    def psd(self, omega_rad_s, airspeed_mps: float) -> np.ndarray:
        """The exact one-sided spectrum Phi_w (m^2/s^2 per rad/s) at omega (rad/s), airspeed U (m/s)."""
        return turbulence_psd(self.model, omega_rad_s, self.sigma_mps, self.length_m, airspeed_mps)


def dryden_psd(omega_rad_s, sigma_mps: float, length_m: float, airspeed_mps: float) -> np.ndarray:
    """Dryden vertical spectrum, one-sided, rad/s (module docstring)."""
    T = length_m / airspeed_mps
    x2 = (T * np.asarray(omega_rad_s, float)) ** 2
    return sigma_mps**2 * (T / math.pi) * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2


def von_karman_psd(omega_rad_s, sigma_mps: float, length_m: float, airspeed_mps: float) -> np.ndarray:
    """von Karman vertical spectrum, one-sided, rad/s (module docstring)."""
    T = length_m / airspeed_mps
    x2 = (VON_KARMAN_A * T * np.asarray(omega_rad_s, float)) ** 2
    return sigma_mps**2 * (T / math.pi) * (1.0 + 8.0 / 3.0 * x2) / (1.0 + x2) ** (11.0 / 6.0)


def turbulence_psd(model: str, omega_rad_s, sigma_mps: float, length_m: float, airspeed_mps: float) -> np.ndarray:
    """Phi_w of the named model (exact spectrum, not its rational filter)."""
    return {"dryden": dryden_psd, "von_karman": von_karman_psd}[model](omega_rad_s, sigma_mps, length_m, airspeed_mps)


def _series(first, second):
    """State-space (A, B, C, D) of `first` followed by `second` (SISO)."""
    a1, b1, c1, d1 = first
    a2, b2, c2, d2 = second
    n1, n2 = a1.shape[0], a2.shape[0]
    a = np.block([[a1, np.zeros((n1, n2))], [b2 @ c1, a2]])
    return a, np.vstack([b1, b2 @ d1]), np.hstack([d2 @ c1, c2]), d2 @ d1


def _canonical(num, den):
    """Controllable canonical (A, B, C, D = 0) of a strictly proper num/den (ascending powers)."""
    num, den = np.asarray(num, float) / den[-1], np.asarray(den, float) / den[-1]
    m = den.size - 1
    a = np.zeros((m, m))
    a[:-1, 1:] = np.eye(m - 1)
    a[-1] = -den[:-1]
    b = np.zeros((m, 1))
    b[-1, 0] = 1.0
    c = np.zeros((1, m))
    c[0, :num.size] = num
    return a, b, c, np.zeros((1, 1))


def oustaloup_pairs(order: int = OUSTALOUP_ORDER, band=OUSTALOUP_BAND, alpha: float = 1.0 / 6.0):
    """Zeros and poles (rad per unit of s') of Oustaloup's approximation of s'^alpha on `band`."""
    lo, hi = band
    k = np.arange(-order, order + 1)
    zeros = lo * (hi / lo) ** ((k + order + 0.5 * (1.0 - alpha)) / (2 * order + 1))
    poles = lo * (hi / lo) ** ((k + order + 0.5 * (1.0 + alpha)) / (2 * order + 1))
    return zeros, poles


def _normalised_filter(model: str):
    """(a, b, c) of G(p), p = T s (time in units of T), strictly proper (no direct noise feed)."""
    if model == "dryden":
        a, b, c, _ = _canonical((1.0, math.sqrt(3.0)), (1.0, 2.0, 1.0))
        return a, b, c
    # (1 + sqrt(8/3) s') / (1 + s')^2, then the lead sections (1 + s'/z) / (1 + s'/p), all in s'
    system = _canonical((1.0, math.sqrt(8.0 / 3.0)), (1.0, 2.0, 1.0))
    for z, p in zip(*oustaloup_pairs()):
        one = np.ones((1, 1))
        system = _series(system, (-p * one, one, (p / z) * (z - p) * one, (p / z) * one))
    a, b, c, _ = system
    return a / VON_KARMAN_A, b / VON_KARMAN_A, c


def shaping_filter(spec: TurbulenceSpec, airspeed_mps: float):
    """Continuous (A 1/s, B, C m/s) of the shaping filter at U: dx/dt = A x + B n, w_g = C x, with n
    unit-intensity white noise; |C (iw - A)^-1 B|^2 = Phi_w of the filter (for linear augmentation)."""
    if not (math.isfinite(airspeed_mps) and airspeed_mps > 0):
        raise ValueError(f"airspeed_mps: turbulence needs a positive airspeed, got {airspeed_mps!r}")
    a, b, c = _normalised_filter(spec.model)
    T = spec.length_m / airspeed_mps
    return a / T, b / math.sqrt(T), spec.sigma_mps * c


def _stationary_covariance(model: str) -> np.ndarray:
    a, b, _ = _normalised_filter(model)
    return solve_continuous_lyapunov(a, -b @ b.T)


def _discretise(spec: TurbulenceSpec, airspeed_mps: float, dt_s: float):
    """Exact transition Phi and noise factor Gd (Gd Gd^T = discrete noise covariance) over dt_s."""
    A, B, _ = shaping_filter(spec, airspeed_mps)
    m = A.shape[0]
    van_loan = np.zeros((2 * m, 2 * m))
    van_loan[:m, :m] = -A
    van_loan[:m, m:] = B @ B.T
    van_loan[m:, m:] = A.T
    F = expm(van_loan * dt_s)
    phi = F[m:, m:].T
    q = phi @ F[:m, m:]
    q = 0.5 * (q + q.T)
    lam, vec = np.linalg.eigh(q)
    return phi, vec * np.sqrt(np.clip(lam, 0.0, None))


@njit(cache=True)
def _filter_rows(phi, gd, c, x0, noise, out, states):
    """From state x0: x <- phi x + gd n_k for each row n_k of noise; out[k] = c x, states[k] = x."""
    m = x0.shape[0]
    x = x0.copy()
    tmp = np.empty(m)
    for k in range(noise.shape[0]):
        for i in range(m):
            s = 0.0
            for j in range(m):
                s += phi[i, j] * x[j] + gd[i, j] * noise[k, j]
            tmp[i] = s
        w = 0.0
        for i in range(m):
            x[i] = tmp[i]
            states[k, i] = tmp[i]
            w += c[i] * tmp[i]
        out[k] = w


NOISE_ROWS = 1024  # noise rows drawn per call of the random generator
AHEAD_TICKS = 128  # most ticks filtered ahead per compiled call (fewer just after an airspeed change)


class TurbulenceGenerator:
    """Seeded vertical-gust series w_g (m/s) at tick times k dt_s, k = 0, 1, ... (module docstring).

    `value` is w_g at the current tick; `advance()` moves one tick on and returns the new value;
    `block(n)` returns the next n values (ticks k+1..k+n), the same numbers as n advance() calls.
    `set_airspeed(U)` re-discretises for a new airspeed keeping the state; `x` is the filter state.

    Per tick, `advance` only reads a buffer: the noise is drawn NOISE_ROWS rows at a time and filtered
    up to AHEAD_TICKS ticks ahead in one compiled call (a call per tick costs more than the filter
    itself). Values filtered ahead are recomputed from the current state after an airspeed change, so
    the series depends only on the seed, dt_s and the airspeed at each tick, not on the buffering.
    """

    def __init__(self, spec: TurbulenceSpec, airspeed_mps: float, dt_s: float):
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s: must be a positive finite tick in s, got {dt_s!r}")
        self.spec, self.dt_s = spec, float(dt_s)
        self._rng = np.random.Generator(np.random.PCG64(int(spec.seed)))
        p0 = _stationary_covariance(spec.model)
        lam, vec = np.linalg.eigh(0.5 * (p0 + p0.T))
        m = p0.shape[0]
        self._noise = np.empty((NOISE_ROWS, m))
        self._out = np.empty(NOISE_ROWS)
        self._states = np.empty((NOISE_ROWS, m))  # the state after each noise row
        self._states[-1] = (vec * np.sqrt(np.clip(lam, 0.0, None))) @ self._rng.standard_normal(m)  # x_0
        self._start = self._states[-1].copy()     # the state before noise row 0
        self._row = NOISE_ROWS   # the next noise row to use (NOISE_ROWS: draw new rows first)
        self._ready = NOISE_ROWS  # rows filtered at the current airspeed: [row, ready)
        self._ahead = 1           # ticks to filter in the next compiled call
        self.ticks = 0
        self.airspeed_mps = math.nan
        self.set_airspeed(airspeed_mps)
        self._value = float(self._c @ self._start)

    @property
    def x(self) -> np.ndarray:
        """The filter state at the current tick (a view: copy it to keep it)."""
        return self._states[self._row - 1] if self._row > 0 else self._start

    def set_airspeed(self, airspeed_mps: float) -> None:
        """Filter at airspeed U (m/s), state kept (it is U-independent); a no-op when U is unchanged."""
        U = float(airspeed_mps)
        if U == self.airspeed_mps:
            return
        self._phi, self._gd = _discretise(self.spec, U, self.dt_s)
        self._c = np.ascontiguousarray(shaping_filter(self.spec, U)[2][0])
        self.airspeed_mps = U
        if self._ready > self._row:   # values filtered ahead at the old airspeed: again from the current state
            self._ready, self._ahead = self._row, 1

    @property
    def value(self) -> float:
        """w_g (m/s) at the current tick."""
        return self._value

    def _fill(self, rows: int) -> None:
        """Filter the next `rows` noise rows after the ready ones (drawing new noise when used up)."""
        if self._row == NOISE_ROWS:
            self._start = self.x.copy()
            self._rng.standard_normal(out=self._noise)
            self._row = self._ready = 0
        lo = self._ready
        hi = min(NOISE_ROWS, lo + rows)
        x0 = self._states[lo - 1] if lo > 0 else self._start
        _filter_rows(self._phi, self._gd, self._c, x0, self._noise[lo:hi], self._out[lo:hi], self._states[lo:hi])
        self._ready = hi

    def advance(self) -> float:
        """One tick on; returns w_g (m/s) there."""
        if self._row == self._ready:
            self._fill(self._ahead)
            self._ahead = min(2 * self._ahead, AHEAD_TICKS)
        value = self._value = float(self._out[self._row])
        self._row += 1
        self.ticks += 1
        return value

    def block(self, n_ticks: int) -> np.ndarray:
        """w_g (m/s) at the next n_ticks ticks (advances the generator by n_ticks)."""
        n = int(n_ticks)
        out = np.empty(n)
        done = 0
        while done < n:
            if self._row == self._ready:
                self._fill(n - done)
            take = min(n - done, self._ready - self._row)
            out[done:done + take] = self._out[self._row:self._row + take]
            self._row += take
            done += take
        self.ticks += n
        if n:
            self._value = float(out[-1])
        return out


def parse_turbulence(text: str, option: str = "--turbulence") -> TurbulenceSpec:
    """'dryden:sigma=1,length=533.4,seed=7' (or von_karman:...) -> TurbulenceSpec; errors name the key."""
    model, _, rest = text.partition(":")
    model = model.strip().replace("-", "_")
    if model not in TURBULENCE_MODELS:
        raise ValueError(f"{option}: model must be one of {', '.join(TURBULENCE_MODELS)}, got {model!r}")
    keys = {"sigma": "sigma_mps", "length": "length_m", "seed": "seed"}
    values = {}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, eq, val = item.partition("=")
        if not eq or key.strip() not in keys:
            raise ValueError(f"{option}: unknown key {key.strip()!r} (known: {', '.join(keys)}) in {text!r}")
        try:
            values[keys[key.strip()]] = int(val) if key.strip() == "seed" else float(val)
        except ValueError:
            raise ValueError(f"{option}: {key.strip()} must be a number, got {val!r}") from None
    try:
        return TurbulenceSpec(model, **values)
    except ValueError as exc:
        raise ValueError(f"{option}: {exc}") from None
