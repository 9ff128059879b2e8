"""Peters-He 3D finite-state inflow for a fixed cantilever wing (seed §2.2.2, Eqs. 21-25; docs/model.md).

Peters & He (1991, 1995), "Finite state induced flow models II: three-dimensional rotor disk";
Nibbelink (1992) / Nibbelink & Peters (1993) for the fixed wing.

The inflow operator (`inflow_operator`)
---------------------------------------
On a disk of radius R the induced flow (positive down, per unit reference speed) is

    lambda(x, psi) = sum_{m=0..M} sum_{j=m+1, m+3, .. <= N} phi_j^m(x) [alpha_j^m cos m psi + beta_j^m sin m psi]

(seed Eq. 21), with the radial shapes phi_j^m(x) = Pbar_j^m(nu) / nu, nu = sqrt(1 - x^2), Pbar the
associated Legendre function normalised so that int_0^1 Pbar_j^m Pbar_n^m d nu = delta_jn and
without the Condon-Shortley phase (seed Eq. 22). The states obey (seed Eqs. 23-24)

    [K] {alpha}' + [L^c]^-1 {alpha} = 1/2 {tau^c},    [K] {beta}' + [L^s]^-1 {beta} = 1/2 {tau^s}

with ' = d/d(t V/R), K = diag(2/pi H_j^m) the apparent mass, H_n^m = (n+m-1)!!(n-m-1)!!/((n+m)!!(n-m)!!),
and Peters-He's closed-form gains for wake skew chi, X = tan(chi/2):

    [L^c]^{0m}_{jn} = X^m Gamma^{0m}_{jn},
    [L^c]^{rm}_{jn} = (X^|m-r| + (-1)^min(r,m) X^(m+r)) Gamma^{rm}_{jn},
    [L^s]^{rm}_{jn} = (X^|m-r| - (-1)^min(r,m) X^(m+r)) Gamma^{rm}_{jn},
    Gamma^{rm}_{jn} = (-1)^((n+j-2r)/2) 2 sqrt((2n+1)(2j+1)) / (sqrt(H_n^m H_j^r) (n+j)(n+j+2)((n-j)^2-1))   (r+m even)
                    = pi sgn(r-m) / (2 sqrt(H_n^m H_j^r) sqrt((2n+1)(2j+1)))        (r+m odd, |n-j| = 1; else 0).

The pressure coefficients (seed Eq. 25) of blades q at azimuths psi_q carrying a lift per unit span
l_q(x) (made dimensionless on rho V^2 R) are

    tau_n^{0c} = 1/(2 pi) sum_q int_0^1 l_q phi_n^0 dx,
    tau_n^{mc}, tau_n^{ms} = 1/pi sum_q int_0^1 l_q phi_n^m {cos, sin}(m psi_q) dx.

`state_count` enumerates the states of the seed's Table 1 (M = 8, N = 9: 25 cosine + 20 sine = 45).

The fixed wing (`FixedWingInflow`)
----------------------------------
The cantilever of semi-span L is a blade at psi = pi/2 of a disk of radius R = L in edgewise flow:
no rotation, the free stream U is the only velocity scale (mass-flow parameter V = U), the wake lies in
the disk plane (skew chi = 90 deg, X = 1), time is t U / R and lambda is the induced downwash over U.
With `reflection=True` (default) the root is a plane of symmetry: an image blade at psi = 3 pi / 2
carries the same lift, so the model is the full wing of span 2L and aspect ratio AR = L / b. Only the
cosine states are then forced (sum of sin m psi_q = 0), so the sine states are dropped: 25 states for
M = 8, N = 9. `reflection=False` is the seed's literal "one blade" (a half wing with a free root
end): all 45 states of Table 1.

With `chord_average=True` (default) the blade has its chord: the lift acts over the chord with the
chordwise weight 1/(pi sqrt(1 - xi^2)) and the section reads the inflow with the same weight (Peters'
lambda_0 of thin-airfoil theory). At station x the chord subtends an angle 2 b / (x R) of the disk,
so every harmonic m of both the pressure and the inflow is multiplied by J0(m b / (x R)): the seed's
Eq. 21 factor. This symmetric averaging cancels the bound vortex's own induction exactly and cuts the
shed wake off at the chord instead of at the resolution R/M of the expansion (with point loads the
unsteady inflow at the blade grows like log M; docs/peters3d.md). `chord_average=False` is the
classical lifting line (point loads, point reading).

Sectional loads (strip theory, `wing_sim.aero.strip`): L_c = 2 pi rho U b (w - U lambda_0(x)),
M_c = b (1/2 + a) L_c, plus the non-circulatory loads; the circulatory lift drives tau.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import block_diag
from scipy.special import eval_jacobi, gammaln, j0

from wing_sim.aero.base import AeroModel, check_count
from wing_sim.aero.strip import strip_geometry, strip_systems
from wing_sim.structure.galerkin import Structure
from wing_sim.wing import Flap

__all__ = [
    "DEFAULT_HARMONICS", "DEFAULT_RADIAL", "MAX_HARMONICS",
    "inflow_states", "state_count", "shape_norm", "radial_shape",
    "InflowOperator", "inflow_operator", "FixedWingInflow", "fixed_wing_inflow",
    "HarmonicInflow", "harmonic_response", "peters3d_model",
]

DEFAULT_HARMONICS = 8  # the seed's M = 8, N = 9 (§3.6, Tables 6-7)
DEFAULT_RADIAL = 9
MAX_HARMONICS = 80     # closed forms checked to M = 64 (docs/peters3d.md); beyond, untested




def _check_pair(harmonics, radial) -> tuple[int, int]:
    m = check_count("harmonics", harmonics, 0, MAX_HARMONICS)
    n = check_count("radial", radial, 1, MAX_HARMONICS + 1)
    return m, n


def inflow_states(harmonics: int, radial: int) -> tuple[tuple[int, int], ...]:
    """Cosine states (m, j): m = 0..M, j = m+1, m+3, ... <= N (highest power of x: N - 1).

    The sine states are the same list without m = 0.
    """
    M, N = _check_pair(harmonics, radial)
    return tuple((m, j) for m in range(M + 1) for j in range(m + 1, N + 1, 2))


def state_count(harmonics: int, radial: int, sine: bool = True) -> int:
    """Number of inflow states (seed Table 1: M = N - 1 = 8 gives 45 with the sine states)."""
    states = inflow_states(harmonics, radial)
    return len(states) + (sum(1 for m, _ in states if m > 0) if sine else 0)


def _log_double_factorial(k):
    """log(k!!) for integers k >= -1 (array), through the gamma function."""
    k = np.asarray(k, dtype=float)
    odd = np.mod(k, 2.0) == 1.0
    return 0.5 * k * math.log(2.0) + gammaln(0.5 * k + 1.0) + odd * 0.5 * (math.log(2.0) - math.log(math.pi))


def shape_norm(m, n):
    """H_n^m = (n+m-1)!! (n-m-1)!! / ((n+m)!! (n-m)!!) for n > m >= 0 (array broadcasting)."""
    m, n = np.asarray(m), np.asarray(n)
    ldf = _log_double_factorial
    return np.exp(ldf(n + m - 1) + ldf(n - m - 1) - ldf(n + m) - ldf(n - m))


def radial_shape(m: int, j: int, x) -> np.ndarray:
    """phi_j^m(x) = Pbar_j^m(nu)/nu (seed Eq. 22), x = r/R in [0, 1]; j - m odd, j > m >= 0.

    Evaluated stably as x^m P_p^(m, 1/2)(1 - 2 x^2) (Jacobi, p = (j - m - 1)/2) with the constant of
    Peters-He's power series sqrt((2j+1) H_j^m) sum_q x^q (-1)^((q-m)/2) (j+q)!!/((q-m)!!(q+m)!!(j-q-1)!!).
    """
    if j <= m or (j - m) % 2 == 0 or m < 0:
        raise ValueError(f"radial_shape: need j > m >= 0 with j - m odd, got m={m}, j={j}")
    x = np.asarray(x, dtype=float)
    p = (j - m - 1) // 2
    ldf = _log_double_factorial
    log_lead = 0.5 * math.log((2 * j + 1) * float(shape_norm(m, j))) + float(ldf(j + m) - ldf(2 * m) - ldf(j - m - 1))
    log_binom = float(gammaln(p + m + 1) - gammaln(p + 1) - gammaln(m + 1))
    return math.exp(log_lead - log_binom) * x**m * eval_jacobi(p, m, 0.5, 1.0 - 2.0 * x * x)


def _gamma_matrix(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Gamma^{rm}_{jn} for row states (r, j) and column states (m, n) (Peters & He 1995)."""
    r, j = rows[:, 0][:, None].astype(float), rows[:, 1][:, None].astype(float)
    m, n = cols[:, 0][None, :].astype(float), cols[:, 1][None, :].astype(float)
    root_h = np.sqrt(shape_norm(m, n) * shape_norm(r, j))
    root_2 = np.sqrt((2 * n + 1) * (2 * j + 1))
    even = np.mod(r + m, 2.0) == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        sign_even = np.where(np.mod((n + j - 2 * r) / 2.0, 2.0) == 0.0, 1.0, -1.0)
        g_even = sign_even * 2.0 * root_2 / (root_h * (n + j) * (n + j + 2) * ((n - j) ** 2 - 1))
        g_odd = np.where(np.abs(n - j) == 1.0, np.pi * np.sign(r - m) / (2.0 * root_h * root_2), 0.0)
    return np.where(even, g_even, g_odd)


def _skew_factors(r: np.ndarray, m: np.ndarray, X: float, sine: bool) -> np.ndarray:
    """X^|m-r| +/- (-1)^min(r,m) X^(m+r); the r = 0 rows of L^c are X^m (Peters & He 1995)."""
    r, m = r[:, None], m[None, :]
    sign = np.where(np.minimum(r, m) % 2 == 0, 1.0, -1.0)
    pw = lambda e: np.where(e == 0, 1.0, X ** e.astype(float))
    f = pw(np.abs(m - r)) + (-sign if sine else sign) * pw(m + r)
    if not sine:
        f = np.where(r == 0, pw(np.broadcast_to(m, f.shape)), f)
    return f


@dataclass(frozen=True)
class InflowOperator:
    """Peters-He matrices for M harmonics and radial index N (plain arrays, dimensionless).

    cosine_states, sine_states: (m, j) pairs; mass_cos, mass_sin: diagonal apparent mass K (vectors);
    gain_cos, gain_sin: L^c, L^s at skew chi (X = tan(chi/2)).
    """

    harmonics: int
    radial: int
    skew_rad: float
    cosine_states: tuple[tuple[int, int], ...]
    sine_states: tuple[tuple[int, int], ...]
    mass_cos: np.ndarray
    mass_sin: np.ndarray
    gain_cos: np.ndarray
    gain_sin: np.ndarray

    @property
    def n_states(self) -> int:
        return len(self.cosine_states) + len(self.sine_states)


@lru_cache(maxsize=32)
def _operator(harmonics: int, radial: int, skew_rad: float) -> InflowOperator:
    cos_states = inflow_states(harmonics, radial)
    sin_states = tuple(s for s in cos_states if s[0] > 0)
    X = math.tan(0.5 * skew_rad)
    mats = []
    for states, sine in ((cos_states, False), (sin_states, True)):
        arr = np.array(states, dtype=int).reshape(-1, 2)
        gain = _gamma_matrix(arr, arr) * _skew_factors(arr[:, 0], arr[:, 0], X, sine) if arr.size else np.zeros((0, 0))
        mass = 2.0 / np.pi * shape_norm(arr[:, 0], arr[:, 1]) if arr.size else np.zeros(0)
        for a in (gain, mass):
            a.setflags(write=False)
        mats.append((mass, gain))
    return InflowOperator(harmonics, radial, skew_rad, cos_states, sin_states,
                          mats[0][0], mats[1][0], mats[0][1], mats[1][1])


def inflow_operator(harmonics: int = DEFAULT_HARMONICS, radial: int = DEFAULT_RADIAL,
                    skew_rad: float = 0.5 * np.pi) -> InflowOperator:
    """Peters-He operator; skew_rad = 0 is axial flow (hover), pi/2 edgewise flow (the fixed wing)."""
    M, N = _check_pair(harmonics, radial)
    if not (np.isfinite(skew_rad) and 0.0 <= skew_rad <= 0.5 * np.pi):
        raise ValueError(f"skew_rad: expected a wake skew angle in [0, pi/2] rad, got {skew_rad!r}")
    return _operator(M, N, float(skew_rad))


@dataclass(frozen=True)
class FixedWingInflow:
    """The edgewise operator bound to span stations of a fixed wing (dimensionless, R = L).

    x, weight: stations r/R and quadrature weights (sum = 1 over [0, 1]); chord_ratio = b/R = 1/AR.
    States alpha = [cosine (m, j) ..., then sine ones unless reflection]. With lbar(x) = L_c/(rho U^2 R):

        mass alpha' + gain_inv alpha = forcing @ lbar,      lambda_0(x) / U = reading @ alpha

    with ' = d/d(t U/R). mass = K, gain_inv = L^-1 (block diagonal over cosine/sine).
    """

    operator: InflowOperator
    x: np.ndarray
    weight: np.ndarray
    chord_ratio: float
    reflection: bool
    chord_average: bool
    states: tuple[tuple[str, int, int], ...]  # ("cos"|"sin", m, j)
    mass: np.ndarray
    gain: np.ndarray
    reading: np.ndarray
    forcing: np.ndarray

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def gain_inv(self) -> np.ndarray:
        return np.linalg.inv(self.gain)


def fixed_wing_inflow(x, weight, chord_ratio: float, harmonics: int = DEFAULT_HARMONICS,
                      radial: int = DEFAULT_RADIAL, reflection: bool = True,
                      chord_average: bool = True) -> FixedWingInflow:
    """Reading and forcing maps of the fixed-wing operator at stations x (r/R) with weights (dx).

    chord_ratio = b / L (semi-chord over semi-span, 1/AR). See the module docstring.
    """
    x = np.asarray(x, dtype=float)
    weight = np.asarray(weight, dtype=float)
    if x.ndim != 1 or x.shape != weight.shape or x.size == 0:
        raise ValueError("x, weight: expected two 1-D arrays of the same non-zero length")
    if np.any(x <= 0.0) or np.any(x > 1.0) or np.any(weight <= 0.0):
        raise ValueError("x: stations must lie in (0, 1] (fraction of the semi-span) with positive weights")
    if not (np.isfinite(chord_ratio) and 0.0 < chord_ratio < 1.0):
        raise ValueError(f"chord_ratio: expected b/L in (0, 1) (aspect ratio L/b > 1), got {chord_ratio!r}")
    op = inflow_operator(harmonics, radial)
    blades = (0.5 * np.pi, 1.5 * np.pi) if reflection else (0.5 * np.pi,)
    groups = [("cos", op.cosine_states, op.mass_cos, op.gain_cos, np.cos)]
    if not reflection:
        groups.append(("sin", op.sine_states, op.mass_sin, op.gain_sin, np.sin))
    states, masses, gains, reads, forces = [], [], [], [], []
    for kind, group, mass, gain, trig in groups:
        if not group:
            continue
        mm = np.array([m for m, _ in group], dtype=float)
        shapes = np.column_stack([radial_shape(m, j, x) for m, j in group])           # (G, n)
        smear = j0(np.outer(chord_ratio / x, mm)) if chord_average else np.ones_like(shapes)
        at_blade = trig(mm * 0.5 * np.pi)
        blade_sum = sum(trig(mm * p) for p in blades)
        blade_sum = np.where(np.abs(blade_sum) < 1e-12, 0.0, blade_sum)
        at_blade = np.where(np.abs(at_blade) < 1e-12, 0.0, at_blade)
        f_m = np.where(mm == 0, 0.5, 1.0) / np.pi
        reads.append(shapes * smear * at_blade[None, :])
        forces.append((0.5 * f_m * blade_sum)[:, None] * (shapes * smear).T * weight[None, :])
        states += [(kind, m, j) for m, j in group]
        masses.append(np.diag(mass))
        gains.append(gain)
    return FixedWingInflow(op, x, weight, float(chord_ratio), bool(reflection), bool(chord_average), tuple(states),
                           block_diag(*masses), block_diag(*gains), np.hstack(reads), np.vstack(forces))


@dataclass(frozen=True)
class HarmonicInflow:
    """Complex amplitudes of a simple-harmonic response (time factor e^{i omega t}).

    x: stations r/L; circulatory_lift: L_c/(rho U^2 b) (the section lift coefficient c_l of the
    circulatory lift, chord 2b); inflow: lambda_0/U; states: alpha.
    """

    x: np.ndarray
    circulatory_lift: np.ndarray
    inflow: np.ndarray
    states: np.ndarray
    disk_frequency: float  # omega L / U = k AR


def harmonic_response(wing: FixedWingInflow, reduced_frequency: float, downwash) -> HarmonicInflow:
    """Circulatory lift and inflow of the 3D model for a prescribed 3/4-chord downwash w(x)/U.

    reduced_frequency k = omega b / U (>= 0); downwash: complex amplitudes of w/U at wing.x.
    Solves (i k AR K + L^-1 + 2 pi b/L F R) alpha = 2 pi (b/L) F w/U (multiplied through by L), with
    L_c/(rho U^2 b) = 2 pi (w/U - lambda_0/U).
    """
    if not (np.isfinite(reduced_frequency) and reduced_frequency >= 0.0):
        raise ValueError(f"reduced_frequency: expected k >= 0, got {reduced_frequency!r}")
    w = np.asarray(downwash, dtype=complex)
    if w.shape != wing.x.shape:
        raise ValueError(f"downwash: expected {wing.x.size} station values, got shape {w.shape}")
    omega_disk = reduced_frequency / wing.chord_ratio
    gain = 2.0 * np.pi * wing.chord_ratio
    system = 1j * omega_disk * wing.gain @ wing.mass + np.eye(wing.n_states) + gain * wing.gain @ wing.forcing @ wing.reading
    alpha = np.linalg.solve(system, gain * wing.gain @ (wing.forcing @ w))
    inflow = wing.reading @ alpha
    return HarmonicInflow(wing.x, 2.0 * np.pi * (w - inflow), inflow, alpha, float(omega_disk))


def _state_labels(wing: FixedWingInflow) -> tuple[str, ...]:
    return tuple(f"peters3d_{'alpha' if k == 'cos' else 'beta'}_m{m}_j{j}" for k, m, j in wing.states)


def peters3d_model(structure: Structure, flaps: tuple[Flap, ...], rho_kg_m3: float,
                   harmonics: int = DEFAULT_HARMONICS, radial: int = DEFAULT_RADIAL,
                   reflection: bool = True, chord_average: bool = True) -> AeroModel:
    """Peters-He 3D inflow with strip-theory sections, projected on the modes of a cantilever wing.

    harmonics M, radial N (j <= N): seed's M = 8, N = 9 by default. reflection, chord_average: see
    the module docstring. States alpha (dimensionless inflow coefficients):

        alpha_t = (U/L) K^-1 [ -L^-1 alpha + F lbar ],   lbar = 2 pi (b/L) (w/U - R alpha)

    so A ~ U, B0 ~ U, B1 ~ 1, Bu ~ 1 and U; loads add E ~ U^2 (the inflow's lift) to the quasi-steady
    circulatory lift (fraction 1) and the non-circulatory loads of `strip`.
    """
    basis = structure.basis
    if basis.s_m.size < 2:
        raise ValueError("peters3d: the 3D inflow needs a wing (span stations), not a typical section")
    R, b = basis.length_m, basis.semi_chord_m
    wing = fixed_wing_inflow(basis.s_m / R, basis.weight_m / R, b / R, harmonics, radial, reflection, chord_average)
    geometry = strip_geometry(basis, flaps, rho_kg_m3)

    # alpha_t = (U/R) K^-1 L^-1 [ -alpha + L F lbar ];  lbar = 2 pi (b/R) (w/U - reading alpha)
    kinv = np.diag(1.0 / np.diag(wing.mass))
    kinv_linv = kinv @ np.linalg.inv(wing.gain)
    gain = 2.0 * np.pi * b / R
    drive = kinv @ wing.forcing * (gain / R)          # (na, G): alpha_t += drive @ w  (w in m/s)
    A1 = -(kinv_linv + gain * kinv @ wing.forcing @ wing.reading) / R

    E2 = -geometry.circulation_gain * geometry.lift_projection @ wing.reading   # L_c -= 2 pi rho b U^2 lambda_0/U
    states = [dict(B0=drive @ geometry.downwash_eta[p], B1=drive @ geometry.downwash_eta_d[p],
                   Bu=drive @ geometry.downwash_u[p]) for p in range(3)]
    states[1]["A"], states[2]["E"] = A1, E2
    coeffs = strip_systems(geometry, flaps, 1.0, wing.n_states, states)
    return AeroModel("peters3d", coeffs, _state_labels(wing))
