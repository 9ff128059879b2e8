"""Exact frequency-domain flutter with Theodorsen's C(k): typical section and strip-theory wing.

The independent check of the state-space aerodynamic models. Nothing here uses the time-domain
code (wing_sim/aero/strip.py, wagner.py): the sectional loads are written directly from
Theodorsen (NACA Report 496) in the seed's convention (docs/model.md): lift L up, moment M
about the elastic axis nose up, v up, phi nose up, a = elastic axis aft of mid-chord (semichords),
w = -v_t + U phi + b (1/2 - a) phi_t the downwash at 3/4 chord:

    L = rho pi b^2 (-v_tt + U phi_t - b a phi_tt) + 2 pi rho U b C(k) w
    M = rho pi b^3 (-a v_tt + (a - 1/2) U phi_t - b (a^2 + 1/8) phi_tt) + b (1/2 + a) L_c

For motion eta(t) = eta_hat e^{s t} along the span, v = heave eta, phi = pitch eta (the basis
maps), the generalized loads Q = int (heave^T L + pitch^T M) ds are

    Q(s, U) = s^2 Mnc + U s (Cnc + C Cc) + U^2 C Kc                         (StripAero)

and the flutter condition is det D(s, U) = 0 at s = i omega, omega real, with

    D(s, U) = s^2 (M - Mnc) + s (Cs - U (Cnc + C Cc)) + K - U^2 C Kc,  C = C(omega b / U).

Two solution methods share only that operator:
- p-k (`flutter_pk`, `flutter_speed(method="pk")`): at each U a quadratic eigenproblem in p with
  C frozen at k = Im(p) b / U, iterated to a fixed point per mode, modes tracked in U, and the
  flutter speed found by root finding (Brent) on Re p of the critical mode. Off the neutral line
  the damping is the usual p-k approximation; at Re p = 0 it is the exact Theodorsen solution.
- V-g / k-method (`flutter_vg`, `flutter_speed(method="vg")`): at each reduced frequency k the
  linear eigenproblem K (1 + i g) eta = omega^2 A(k) eta, flutter where the artificial damping g
  of a branch crosses zero (Brent on g(k)); exact there, needs zero viscous structural damping.
`flutter_determinant` polishes (U, omega) by Newton on the smallest eigenvalue of K^-1 D(i omega, U).

`ck` selects the lift-deficiency function: `theodorsen_c` (exact) or `jones_wagner_c` (the C(k)
implied by Jones' two-term Wagner approximation, whose neutral point equals that of the Wagner
state-space model exactly). Units SI: U m/s, omega rad/s, rho kg/m^3, b m, k dimensionless.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.linalg import eig, eigh
from scipy.optimize import brentq, root

from wing_sim.aero.theodorsen import jones_wagner_c, theodorsen_c
from wing_sim.structure.galerkin import Structure

__all__ = [
    "StripAero",
    "strip_aero",
    "flutter_matrix",
    "PkResult",
    "flutter_pk",
    "VgResult",
    "flutter_vg",
    "FlutterPoint",
    "flutter_speed",
    "flutter_determinant",
    "divergence_speed",
    "theodorsen_c",
    "jones_wagner_c",
]

LiftDeficiency = Callable[[float], complex]


@dataclass(frozen=True)
class StripAero:
    """Generalized strip-theory loads Q(s, U) = s^2 Mnc + U s (Cnc + C Cc) + U^2 C Kc (n x n each).

    mass_nc: apparent mass (kg-like, the dual units of eta); damping_nc: non-circulatory term per
    unit U; damping_c and stiffness_c: circulatory terms per unit U and U^2, multiplied by C(k).
    """

    semi_chord_m: float
    mass_nc: np.ndarray
    damping_nc: np.ndarray
    damping_c: np.ndarray
    stiffness_c: np.ndarray

    def loads(self, s: complex, airspeed_mps: float, c: complex) -> np.ndarray:
        """Generalized load matrix Q(s, U) with lift deficiency c (complex n x n)."""
        u = airspeed_mps
        return s * s * self.mass_nc + u * s * (self.damping_nc + c * self.damping_c) + u * u * c * self.stiffness_c


def strip_aero(structure: Structure, density_kg_m3: float) -> StripAero:
    """Project Theodorsen's sectional loads on the structure's basis (strip theory, constant chord).

    Uses basis.heave / basis.pitch (v, phi per unit eta) and basis.integrate; for a typical section
    the basis is one station of unit width, so the loads are per unit span.
    """
    if not np.isfinite(density_kg_m3) or density_kg_m3 <= 0:
        raise ValueError(f"density_kg_m3: must be positive and finite, got {density_kg_m3!r}")
    basis = structure.basis
    rho, b, a = float(density_kg_m3), basis.semi_chord_m, basis.elastic_axis_a
    h, p = basis.heave, basis.pitch
    hh, hp = basis.integrate(h, h), basis.integrate(h, p)
    ph, pp = basis.integrate(p, h), basis.integrate(p, p)
    nc = np.pi * rho * b * b
    mass_nc = nc * (-hh - b * a * hp) + nc * b * (-a * ph - b * (a * a + 0.125) * pp)
    damping_nc = nc * hp + nc * b * (a - 0.5) * pp
    # circulatory lift 2 pi rho U b C w acts through the test function heave + b (1/2 + a) pitch
    lift_hh = hh + b * (0.5 + a) * ph      # int (h + b(1/2+a) p)^T h
    lift_hp = hp + b * (0.5 + a) * pp      # int (h + b(1/2+a) p)^T p
    circ = 2.0 * np.pi * rho * b
    damping_c = circ * (-lift_hh + b * (0.5 - a) * lift_hp)
    stiffness_c = circ * lift_hp
    return StripAero(b, mass_nc, damping_nc, damping_c, stiffness_c)


def _lift_deficiency(ck: LiftDeficiency, k: float) -> complex:
    """C(k) for k >= 0, with the steady limit C(0) = 1."""
    if k <= 0.0:
        return 1.0 + 0.0j
    return complex(np.asarray(ck(k)).item())


def flutter_matrix(structure: Structure, aero: StripAero, omega_rad_s: float, airspeed_mps: float,
                   ck: LiftDeficiency = theodorsen_c) -> np.ndarray:
    """D(i omega, U) (complex n x n) for harmonic motion; det D = 0 at a flutter point."""
    s = 1j * omega_rad_s
    c = _lift_deficiency(ck, omega_rad_s * aero.semi_chord_m / airspeed_mps) if airspeed_mps > 0 else 1.0
    return s * s * structure.mass + s * structure.damping + structure.stiffness - aero.loads(s, airspeed_mps, c)


# ----------------------------------------------------------------------------------------- p-k
def _quadratic_roots(structure: Structure, aero: StripAero, u: float, c: complex) -> np.ndarray:
    """The 2n roots p (rad/s) of det[p^2 (M - Mnc) + p (Cs - U(Cnc + c Cc)) + K - U^2 c Kc] = 0."""
    n = structure.n_modes
    m = structure.mass - aero.mass_nc
    d = structure.damping - u * (aero.damping_nc + c * aero.damping_c)
    k = structure.stiffness - u * u * c * aero.stiffness_c
    minv = np.linalg.inv(m)
    companion = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ k, -minv @ d]])
    return np.linalg.eigvals(companion)


def _pk_root(structure: Structure, aero: StripAero, u: float, guess: complex, ck: LiftDeficiency,
             tol: float = 1e-13, max_iter: int = 100) -> complex:
    """Converged p-k root (Im p >= 0) at airspeed u nearest the guess (rad/s, complex).

    Fixed point k -> Im p(C(k)) b / U, accelerated by Aitken's delta-squared (Steffensen), so that
    heavily damped modes, where the plain iteration contracts slowly, converge too.
    """
    b = aero.semi_chord_m
    ref = complex(guess)

    def step(k: float) -> tuple[complex, float]:
        nonlocal ref
        c = _lift_deficiency(ck, k)
        roots = _quadratic_roots(structure, aero, u, c)
        roots = roots[roots.imag >= -1e-9 * np.abs(roots)]  # Im p < 0 are the mirror roots of C(-k)
        ref = complex(roots[np.argmin(np.abs(roots - ref))])
        return ref, abs(ref.imag) * b / u

    def done(k_old: float, k_new: float) -> bool:
        # a non-oscillatory root (k below 1e-9, C(k) = 1 to 1e-8) is converged as such
        return abs(k_new - k_old) <= tol * max(k_new, 1e-3) or max(k_old, k_new) < 1e-9

    k = abs(ref.imag) * b / u
    for _ in range(max_iter):
        p1, k1 = step(k)
        if done(k, k1):
            return p1
        p2, k2 = step(k1)
        if done(k1, k2):
            return p2
        denom = k2 - 2.0 * k1 + k
        k_acc = k2 - (k2 - k1) ** 2 / denom if denom != 0.0 else k2
        k = k_acc if np.isfinite(k_acc) and k_acc >= 0.0 else k2
    raise RuntimeError(f"p-k iteration did not converge at U = {u} m/s (last p = {ref})")


@dataclass(frozen=True)
class PkResult:
    """p-k sweep: roots[i, j] (rad/s, complex) of mode j at speeds_mps[i], modes ordered by their
    still-air (in-vacuo plus apparent mass) frequency. frequency_rad_s = Im p, damping_ratio = -Re p / |p|,
    reduced_frequency = Im p b / U."""

    speeds_mps: np.ndarray
    roots: np.ndarray
    frequency_rad_s: np.ndarray
    damping_ratio: np.ndarray
    reduced_frequency: np.ndarray


def _vacuum_roots(structure: Structure) -> np.ndarray:
    w2 = eigh(structure.stiffness, structure.mass, eigvals_only=True)
    return 1j * np.sqrt(np.maximum(w2, 0.0))


def _still_air_roots(structure: Structure, aero: StripAero) -> np.ndarray:
    """Roots i omega at U = 0: structure plus the apparent mass of the air (ascending)."""
    w2 = eigh(structure.stiffness, structure.mass - aero.mass_nc, eigvals_only=True)
    return 1j * np.sqrt(np.maximum(w2, 0.0))


def _check_speeds(speeds_mps) -> np.ndarray:
    speeds = np.asarray(speeds_mps, dtype=float).ravel()
    if speeds.size == 0 or not np.all(np.isfinite(speeds)) or np.any(speeds <= 0):
        raise ValueError("speeds_mps: need one or more finite airspeeds > 0 m/s")
    if np.any(np.diff(speeds) <= 0):
        raise ValueError("speeds_mps: airspeeds must be strictly increasing")
    return speeds


def _merged(roots: np.ndarray) -> bool:
    gap = np.abs(roots[:, None] - roots[None, :])
    np.fill_diagonal(gap, np.inf)
    return bool(np.any(gap <= 1e-9 * np.abs(roots)[:, None]))


def _continue(structure: Structure, aero: StripAero, u0: float, roots0: np.ndarray, u1: float,
              ck: LiftDeficiency, max_move: float = 0.25, depth: int = 0) -> np.ndarray:
    """p-k roots of every mode at u1 by continuation from their roots at u0.

    The step is halved (recursively, up to 2^-12) while a root moves by more than max_move of its
    distance to the nearest other mode's root, or two modes land on the same root, so the branches
    stay tracked on any speed grid.
    """
    new = np.array([_pk_root(structure, aero, u1, g, ck) for g in roots0])
    gap = np.abs(roots0[:, None] - roots0[None, :])
    np.fill_diagonal(gap, np.inf)
    separation = np.minimum(gap.min(axis=1), np.abs(roots0)) if roots0.size > 1 else np.abs(roots0)
    move = np.abs(new - roots0) / np.maximum(separation, 1e-300)
    if (np.any(move > max_move) or _merged(new)) and depth < 12:
        um = 0.5 * (u0 + u1)
        mid = _continue(structure, aero, u0, roots0, um, ck, max_move, depth + 1)
        return _continue(structure, aero, um, mid, u1, ck, max_move, depth + 1)
    if _merged(new):
        raise RuntimeError(f"p-k: two modes merged into one root at U = {u1} m/s")
    return new


def flutter_pk(structure: Structure, density_kg_m3: float, speeds_mps, ck: LiftDeficiency = theodorsen_c) -> PkResult:
    """p-k roots of every structural mode over increasing airspeeds (m/s, each > 0).

    Each mode starts from its still-air root at U = 0 (in-vacuo order) and is continued in U (adaptive
    sub-steps between the given speeds), so the result does not depend on the grid spacing.
    """
    speeds = _check_speeds(speeds_mps)
    aero = strip_aero(structure, density_kg_m3)
    u0, current = 0.0, _still_air_roots(structure, aero)
    roots = np.empty((speeds.size, current.size), dtype=complex)
    for i, u in enumerate(speeds):
        current = _continue(structure, aero, u0, current, u, ck)
        roots[i], u0 = current, u
    mag = np.maximum(np.abs(roots), 1e-300)
    return PkResult(speeds, roots, roots.imag, -roots.real / mag, roots.imag * aero.semi_chord_m / speeds[:, None])


# ----------------------------------------------------------------------------------------- V-g
@dataclass(frozen=True)
class VgResult:
    """k-method branches at reduced_frequency[i] (descending): g[i, j] artificial structural damping
    needed for neutral motion (g > 0: unstable without it), frequency_rad_s and speeds_mps = omega b / k."""

    reduced_frequency: np.ndarray
    speeds_mps: np.ndarray
    frequency_rad_s: np.ndarray
    g: np.ndarray


def _vg_lambdas(structure: Structure, aero: StripAero, k: float, ck: LiftDeficiency) -> np.ndarray:
    """Eigenvalues lambda = (1 + i g) / omega^2 (s^2) of K^-1 A(k), A = M - Mnc + i b/k (Cnc + C Cc) + b^2/k^2 C Kc.

    From D(i omega, U = omega b / k) = K - omega^2 A(k); K (1 + i g) eta = omega^2 A eta.
    """
    b, c = aero.semi_chord_m, _lift_deficiency(ck, k)
    a = structure.mass - aero.mass_nc + 1j * (b / k) * (aero.damping_nc + c * aero.damping_c) \
        + (b / k) ** 2 * c * aero.stiffness_c
    return eig(a, structure.stiffness, right=False)


def _require_no_viscous_damping(structure: Structure) -> None:
    if np.any(structure.damping != 0.0):
        raise ValueError("structure: the V-g (k) method needs zero viscous structural damping; use method='pk'")


def _track(previous: np.ndarray, current: np.ndarray) -> np.ndarray:
    """Reorder current eigenvalues to follow previous ones (greedy nearest, relative distance)."""
    out = np.empty_like(previous)
    free = list(range(current.size))
    order = np.argsort(np.abs(previous))
    for j in order:
        dist = [abs(current[i] - previous[j]) / max(abs(previous[j]), 1e-300) for i in free]
        out[j] = current[free.pop(int(np.argmin(dist)))]
    return out


def flutter_vg(structure: Structure, density_kg_m3: float, reduced_frequencies, ck: LiftDeficiency = theodorsen_c) -> VgResult:
    """V-g (k-method) branches over the given reduced frequencies k = omega b / U (> 0, any order;
    evaluated from high to low k, i.e. from low to high airspeed, branches tracked by continuity)."""
    _require_no_viscous_damping(structure)
    ks = np.sort(np.asarray(reduced_frequencies, dtype=float).ravel())[::-1]
    if ks.size == 0 or not np.all(np.isfinite(ks)) or np.any(ks <= 0):
        raise ValueError("reduced_frequencies: need one or more finite values > 0")
    aero = strip_aero(structure, density_kg_m3)
    lam = np.empty((ks.size, structure.n_modes), dtype=complex)
    prev = 1.0 / -(_still_air_roots(structure, aero) ** 2)  # k -> infinity: 1/omega^2, low mode first
    for i, k in enumerate(ks):
        prev = _track(prev, _vg_lambdas(structure, aero, k, ck))
        lam[i] = prev
    omega = 1.0 / np.sqrt(np.maximum(lam.real, 1e-300))
    omega[lam.real <= 0] = np.nan
    return VgResult(ks, omega * aero.semi_chord_m / ks[:, None], omega, lam.imag / lam.real)


# ------------------------------------------------------------------------------- flutter point
@dataclass(frozen=True)
class FlutterPoint:
    """Neutral-stability point: speed_mps, frequency_rad_s, reduced_frequency = omega b / U,
    mode (index of the unstable branch, in-vacuo order), method ('pk' | 'vg' | 'determinant')."""

    speed_mps: float
    frequency_rad_s: float
    reduced_frequency: float
    mode: int
    method: str


def _pk_flutter(structure, density, speeds, ck, xtol) -> FlutterPoint | None:
    aero = strip_aero(structure, density)
    sweep = flutter_pk(structure, density, speeds, ck)
    growth = sweep.roots.real
    best = None
    for j in range(structure.n_modes):
        # oscillatory crossings from stable (Re p <= 0) to unstable (Re p > 0)
        hits = np.nonzero((growth[:-1, j] <= 0) & (growth[1:, j] > 0) & (sweep.roots[1:, j].imag > 0))[0]
        if hits.size == 0:
            continue
        i = hits[0]
        lo, hi, start = speeds[i], speeds[i + 1], sweep.roots[i]
        f = lambda u: _continue(structure, aero, lo, start, u, ck)[j].real if u > lo else start[j].real
        u_f = brentq(f, lo, hi, xtol=xtol * lo, rtol=4 * np.finfo(float).eps, maxiter=200)
        p = _continue(structure, aero, lo, start, u_f, ck)[j]
        if abs(p.real) > 1e-6 * abs(p):  # Brent bracketed a jump between branches, not a crossing
            raise RuntimeError(f"p-k: no neutral root between {lo} and {hi} m/s (branch jump); use a finer grid")
        if best is None or u_f < best.speed_mps:
            best = FlutterPoint(float(u_f), float(p.imag), float(p.imag * aero.semi_chord_m / u_f), j, "pk")
    return best


def _vg_flutter(structure, density, ks, ck, xtol) -> FlutterPoint | None:
    aero = strip_aero(structure, density)
    sweep = flutter_vg(structure, density, ks, ck)
    g, ks = sweep.g, sweep.reduced_frequency
    best = None
    for j in range(structure.n_modes):
        ok = np.isfinite(sweep.speeds_mps[:, j])
        hits = np.nonzero(ok[:-1] & ok[1:] & (g[:-1, j] <= 0) & (g[1:, j] > 0))[0]
        if hits.size == 0:
            continue
        i = hits[0]
        k_hi, k_lo = ks[i], ks[i + 1]
        anchor = 1.0 / (sweep.frequency_rad_s[i, j] ** 2) * (1 + 1j * g[i, j])

        def branch(k):
            lam = _vg_lambdas(structure, aero, k, ck)
            return lam[np.argmin(np.abs(lam - anchor))]

        def g_of_k(k):
            lam = branch(k)
            return lam.imag / lam.real

        k_f = brentq(g_of_k, k_lo, k_hi, xtol=xtol * k_lo, rtol=4 * np.finfo(float).eps, maxiter=200)
        if abs(g_of_k(k_f)) > 1e-6:  # Brent bracketed a jump between branches, not a crossing
            raise RuntimeError(f"V-g: no neutral branch between k = {k_lo} and {k_hi}; use more points")
        omega = 1.0 / np.sqrt(branch(k_f).real)
        u_f = omega * aero.semi_chord_m / k_f
        if best is None or u_f < best.speed_mps:
            best = FlutterPoint(float(u_f), float(omega), float(k_f), j, "vg")
    return best


def flutter_speed(structure: Structure, density_kg_m3: float, speed_range_mps=(1.0, 200.0), n_points: int = 200,
                  ck: LiftDeficiency = theodorsen_c, method: str = "pk", xtol: float = 1e-12) -> FlutterPoint | None:
    """Lowest flutter point of the structure in strip theory (None if no mode goes unstable in range).

    method 'pk': p-k sweep over n_points speeds in speed_range_mps (m/s), then Brent on Re p.
    method 'vg': k-method over n_points reduced frequencies spanning the same speed range for the
    lowest and highest in-vacuo frequencies, then Brent on g(k) (zero viscous damping only).
    xtol: relative tolerance of the root finder. Returns a FlutterPoint (SI).
    """
    lo, hi = (float(v) for v in speed_range_mps)
    if not (0 < lo < hi and np.isfinite(hi)):
        raise ValueError(f"speed_range_mps: need 0 < low < high, got {speed_range_mps!r}")
    if n_points < 2:
        raise ValueError(f"n_points: need at least 2, got {n_points}")
    if method == "pk":
        return _pk_flutter(structure, density_kg_m3, np.linspace(lo, hi, n_points), ck, xtol)
    if method == "vg":
        w = np.abs(_vacuum_roots(structure))
        b = structure.basis.semi_chord_m
        # k range that covers every branch's frequency (bounded by 0.2..5x in vacuo) over [lo, hi]
        k_hi, k_lo = 5.0 * w.max() * b / lo, 0.2 * w.min() * b / hi
        ks = np.geomspace(k_hi, k_lo, n_points)
        return _vg_flutter(structure, density_kg_m3, ks, ck, xtol)
    raise ValueError(f"method: expected 'pk' or 'vg', got {method!r}")


def flutter_determinant(structure: Structure, density_kg_m3: float, speed_guess_mps: float,
                        frequency_guess_rad_s: float, ck: LiftDeficiency = theodorsen_c,
                        tol: float = 1e-13) -> FlutterPoint:
    """Solve det D(i omega, U) = 0 for real (U, omega) by Newton (scipy hybr) from a guess.

    Residual: the eigenvalue of K^-1 D of smallest modulus (dimensionless), real and imaginary parts.
    """
    if speed_guess_mps <= 0 or frequency_guess_rad_s <= 0:
        raise ValueError("speed_guess_mps, frequency_guess_rad_s: must be positive")
    aero = strip_aero(structure, density_kg_m3)
    kinv = np.linalg.inv(structure.stiffness)
    scale = np.array([speed_guess_mps, frequency_guess_rad_s])

    def residual(x):
        u, w = x * scale
        ev = np.linalg.eigvals(kinv @ flutter_matrix(structure, aero, w, u, ck))
        e = ev[np.argmin(np.abs(ev))]
        return [e.real, e.imag]

    sol = root(residual, [1.0, 1.0], method="hybr", tol=tol)
    if not sol.success:
        raise RuntimeError(f"determinant method did not converge: {sol.message}")
    u, w = sol.x * scale
    return FlutterPoint(float(u), float(w), float(w * aero.semi_chord_m / u), -1, "determinant")


def divergence_speed(structure: Structure, density_kg_m3: float) -> float | None:
    """Static divergence speed (m/s): lowest U with det(K - U^2 Kc) = 0 (C = 1, zero frequency)."""
    aero = strip_aero(structure, density_kg_m3)
    u2 = eig(aero.stiffness_c, structure.stiffness, right=False)  # K^-1 Kc eigenvalues = 1/U^2
    u2 = u2[(np.abs(u2.imag) <= 1e-9 * np.abs(u2)) & (u2.real > 0)].real
    return float(1.0 / np.sqrt(u2.max())) if u2.size else None


# ---------------------------------------------------------------------------------- report
SEED_SECTION_FLUTTER_MPS = 50.07  # seed §3.5, Wagner model, typical section of Table 2


def _report() -> None:  # pragma: no cover - prints the tables of docs/typical_section.md
    """python -m wing_sim.analysis.theodorsen_flutter: every Table 2 reading, and hale P = Q = 1..5."""
    from wing_sim.structure.galerkin import build_structure, natural_frequencies_rad_s
    from wing_sim.wing import PRESETS_DIR, load_wing

    print("reading          w1 w2 (rad/s)   U_f exact  w_f exact | U_f Jones  w_f Jones | U_div   | vs 50.07")
    for path in sorted(PRESETS_DIR.glob("typical_section*.yaml")):
        sec = load_wing(path)
        st = build_structure(sec)
        rho = sec.air_density_kg_m3
        w = natural_frequencies_rad_s(st)
        fe = flutter_speed(st, rho, (0.5, 300.0), 300)
        fj = flutter_speed(st, rho, (0.5, 300.0), 300, ck=jones_wagner_c)
        ud = divergence_speed(st, rho)
        print(f"{sec.spring_reading:15s} {w[0]:6.3f} {w[1]:6.3f}   {fe.speed_mps:9.4f} {fe.frequency_rad_s:9.4f}"
              f" | {fj.speed_mps:9.4f} {fj.frequency_rad_s:9.4f} | {ud:7.3f}"
              f" | {fe.speed_mps / SEED_SECTION_FLUTTER_MPS - 1:+.1%}")
    hale = load_wing("hale")
    print("hale P=Q   U_f exact  w_f exact | U_f Jones  w_f Jones")
    for n in range(1, 6):
        st = build_structure(hale, n, n)
        fe = flutter_speed(st, hale.air_density_kg_m3, (20.0, 45.0), 26)
        fj = flutter_speed(st, hale.air_density_kg_m3, (20.0, 45.0), 26, ck=jones_wagner_c)
        print(f"{n:8d}  {fe.speed_mps:9.4f} {fe.frequency_rad_s:9.4f} | {fj.speed_mps:9.4f} {fj.frequency_rad_s:9.4f}")


if __name__ == "__main__":  # pragma: no cover
    _report()
