"""hale flutter speed from lifting-surface theory: frequency-domain vortex-lattice GAFs (issue 4).

A 3D flutter speed that shares nothing with the Peters-He inflow model (wing_sim.aero.peters3d):
the generalized aerodynamic forces of the hale's in-vacuo modes come from the vortex lattice of
studies/peters3d_vlm.py (vortex rings, wake rings with delayed strength, unsteady Bernoulli loads),
solved on the half span of the full wing y in [-L, L] with span-symmetric motion (the clamped root
is a plane of symmetry; mode shapes evaluated at |y|).

  GAF     Q_ij(k) = int_0^L [Phi_i l_j + Theta_i m_j] ds = rho U^2 Qhat_ij(k), k = omega b / U, where
          l_j (N/m, up) and m_j (N m/m, nose up about the elastic axis a = 0) are the section loads of
          the unit motion of mode j: v = Phi_j (m, up) or phi = Theta_j (rad, nose up) -- the VLM's
          own heave/pitch convention (its tangency condition is w = -(U theta + i omega (x - x_p)
          theta - i omega h)). Qhat in m-based units (m^2 times the dimensions of eta).
          Chordwise: Richardson extrapolation Qhat = 2 Qhat(2 nc) - Qhat(nc) of the first-order
          wake rule, as studies/peters3d_vlm.py does for its references.
  flutter det[-omega^2 M + K - rho U^2 Qhat(k)] = 0 (hale: no structural damping) by the k (V-g)
          method: K (1 + i g) eta = omega^2 [M + rho (b / k)^2 Qhat(k)] eta, branches tracked from
          k = 1 down, flutter where a branch's g crosses 0 (Brent), U = omega b / k. At g = 0 the
          k-method is exact. Qhat(k) is tabulated on a k grid and interpolated (cubic spline), and
          the final point is re-solved with the VLM evaluated at each Brent step (no interpolation).

Checks printed (markdown): the 2D limit against Theodorsen (the repo's strip_aero with
theodorsen_c), the solver against wing_sim.analysis.theodorsen_flutter on strip GAFs, and the convergence of
the hale flutter speed in spanwise / chordwise panels, wake length and k grid. Run from the repo
root (about 4 minutes on 2 cores):

    PYTHONPATH=. .venv/bin/python studies/hale_vlm_flutter.py
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.linalg import eig
from scipy.optimize import brentq

from wing_sim.aero.theodorsen import jones_wagner_c, theodorsen_c
from wing_sim.analysis.theodorsen_flutter import flutter_determinant, flutter_speed, strip_aero
from wing_sim.structure.beam_modes import bending_shapes, torsion_shapes
from wing_sim.structure.galerkin import Structure, build_structure
from wing_sim.structure.modal_basis import ModalBasis
from wing_sim.wing import load_wing

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peters3d_vlm import SymmetricLattice, symmetric_lattice, symmetric_loads  # noqa: E402

# baseline discretisation: 64 cosine panels over the full span with semicircle-rule collocation
# stations, Richardson over 16 and 32 chordwise panels, wake 80 chords, GAF at 20 reduced frequencies
BASE = dict(ns=64, nc=16, wake_chords=80.0, collocation="cosine")
K_GRID = np.linspace(0.05, 1.0, 20)
SEED = {"seed, 3D Peters (M = 8, N = 9)": 32.78, "seed, Wagner": 32.99}
# docs/peters3d.md section 5 (studies/peters3d_flutter.py, about 3 minutes): quoted, not recomputed here
PETERS_HE = {"Peters-He M = 40, N = 41 (docs/peters3d.md)": (33.29, 22.88),
             "Peters-He M = 32, N = 33 (docs/peters3d.md)": (32.39, 23.52)}


# --------------------------------------------------------------------------------------- GAFs
def mode_shapes(structure: Structure, span_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(heave (G, n) m, pitch (G, n) rad) per unit eta at stations span_m (m, 0..L): the basis's shapes."""
    basis = structure.basis
    P, Q, L = basis.n_bending, basis.n_torsion, basis.length_m
    zb, zt = np.zeros((span_m.size, Q)), np.zeros((span_m.size, P))
    return (np.hstack([bending_shapes(span_m, L, P), zb]), np.hstack([zt, torsion_shapes(span_m, L, Q)]))


def check_lattice(structure: Structure, lattice: SymmetricLattice) -> None:
    basis = structure.basis
    ar = basis.length_m / basis.semi_chord_m
    if not np.isclose(lattice.aspect_ratio, ar, rtol=1e-12):
        raise ValueError(f"lattice: aspect ratio {lattice.aspect_ratio} is not the wing's L / b = {ar}")


def vlm_gaf(structure: Structure, lattice: SymmetricLattice, k: float, wake_rings: int | None = None) -> np.ndarray:
    """Qhat(k) (n x n complex) = Q / (rho U^2) from one lattice: int_0^L [heave_i l_j + pitch_i m_j] ds.

    Loads about the basis's elastic axis a; heave enters the VLM in semi-chords (v / b).
    """
    check_lattice(structure, lattice)
    b, a = structure.basis.semi_chord_m, structure.basis.elastic_axis_a
    s = lattice.y_mid * b
    heave, pitch = mode_shapes(structure, s)
    c_l, c_m = symmetric_loads(lattice, k, heave / b, pitch, pivot_a=a, wake_rings=wake_rings)
    ds = (lattice.width * b)[:, None]
    return heave.T @ (ds * b * c_l) + pitch.T @ (ds * b * b * c_m)


@dataclass(frozen=True)
class VlmGaf:
    """Richardson-extrapolated VLM GAF of one structure: lattices with nc and 2 nc chordwise panels."""

    structure: Structure
    coarse: SymmetricLattice
    fine: SymmetricLattice

    def __call__(self, k: float) -> np.ndarray:
        return 2.0 * vlm_gaf(self.structure, self.fine, k) - vlm_gaf(self.structure, self.coarse, k)


def richardson_gaf(structure: Structure, ns: int, nc: int, wake_chords: float, collocation: str = "cosine") -> VlmGaf:
    ar = structure.basis.length_m / structure.basis.semi_chord_m
    return VlmGaf(structure, symmetric_lattice(ar, nc, ns, wake_chords, collocation),
                  symmetric_lattice(ar, 2 * nc, ns, wake_chords, collocation))


def strip_gaf(structure: Structure):
    """Qhat(k) of exact Theodorsen strip theory (wing_sim.analysis.theodorsen_flutter.strip_aero), rho = 1, U = 1."""
    aero = strip_aero(structure, 1.0)
    b = structure.basis.semi_chord_m
    return lambda k: aero.loads(1j * k / b, 1.0, complex(theodorsen_c(k)) if k > 0.0 else 1.0)


def tabulate(gaf, ks: np.ndarray):
    """Cubic-spline interpolant k -> Qhat(k) of gaf sampled at ks (real and imaginary parts)."""
    table = np.array([gaf(k) for k in ks])
    re, im = CubicSpline(ks, table.real, axis=0), CubicSpline(ks, table.imag, axis=0)
    return lambda k: re(k) + 1j * im(k)


# ------------------------------------------------------------------------------------ flutter
@dataclass(frozen=True)
class Flutter:
    """Neutral point: U (m/s), omega (rad/s), k = omega b / U, branch (in-vacuo order, low frequency first)."""

    speed_mps: float
    frequency_rad_s: float
    reduced_frequency: float
    branch: int


def _vg_eigs(structure: Structure, rho: float, gaf, k: float) -> np.ndarray:
    """lambda = (1 + i g) / omega^2 (s^2): eigenvalues of K^-1 [M + rho (b / k)^2 Qhat(k)]."""
    b = structure.basis.semi_chord_m
    return eig(structure.mass + rho * (b / k) ** 2 * gaf(k), structure.stiffness, right=False)


def vg_flutter(structure: Structure, rho: float, gaf, k_range=(0.05, 1.0), n_track: int = 400,
               refine=None) -> Flutter | None:
    """Lowest-speed flutter point of the k-method on gaf (callable k -> Qhat), None if no crossing.

    Branches tracked (nearest eigenvalue, relative distance) from k_range[1] down to k_range[0] on
    n_track log-spaced points, starting from the in-vacuo 1 / omega^2. refine: the GAF used by the
    final Brent on g(k) (default gaf itself).
    """
    if np.any(structure.damping != 0.0):
        raise ValueError("structure: the k-method here needs zero structural damping")
    b = structure.basis.semi_chord_m
    ks = np.geomspace(k_range[1], k_range[0], n_track)
    prev = np.sort(eig(structure.mass, structure.stiffness, right=False).real)[::-1].astype(complex)
    lam = np.empty((ks.size, prev.size), dtype=complex)
    for i, k in enumerate(ks):
        cur = list(_vg_eigs(structure, rho, gaf, k))
        for j in np.argsort(-np.abs(prev)):
            pick = int(np.argmin([abs(c - prev[j]) / abs(prev[j]) for c in cur]))
            prev[j] = cur.pop(pick)
        lam[i] = prev
    g = lam.imag / lam.real
    best = None
    refine = gaf if refine is None else refine
    for j in range(prev.size):
        ok = lam[:, j].real > 0
        hits = np.nonzero(ok[:-1] & ok[1:] & (g[:-1, j] <= 0) & (g[1:, j] > 0))[0]
        if hits.size == 0:
            continue
        i = hits[0]
        anchor = lam[i, j]

        def branch(k):
            ev = _vg_eigs(structure, rho, refine, k)
            return ev[np.argmin(np.abs(ev - anchor) / abs(anchor))]

        def g_of_k(k):
            ev = branch(k)
            return ev.imag / ev.real

        kf = brentq(g_of_k, ks[i + 1], ks[i], xtol=1e-7, rtol=1e-10)
        ev = branch(kf)
        omega = 1.0 / np.sqrt(ev.real)
        u = omega * b / kf
        if best is None or u < best.speed_mps:
            best = Flutter(float(u), float(omega), float(kf), j)
    return best


def determinant_residual(structure: Structure, rho: float, gaf, point: Flutter) -> float:
    """Smallest singular value of K^-1 D(i omega, U) at the point: 0 at an exact flutter point."""
    u, w, k = point.speed_mps, point.frequency_rad_s, point.reduced_frequency
    d = -w * w * structure.mass + structure.stiffness - rho * u * u * gaf(k)
    return float(np.linalg.svd(np.linalg.solve(structure.stiffness, d), compute_uv=False)[-1])


# ------------------------------------------------------------------------------------- tables
def md_table(header, rows) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def cplx(z: complex, digits: int = 4) -> str:
    return f"{z.real:.{digits}f} {z.imag:+.{digits}f}i"


def unit_section_structure(elastic_axis_a: float) -> Structure:
    """One unit-width station, b = 1 m, Phi = Theta = 1: strip_aero gives Theodorsen's loads per unit span."""
    one, zero = np.ones((1, 1)), np.zeros((1, 1))
    basis = ModalBasis(s_m=np.array([0.5]), weight_m=np.array([1.0]), phi=(one, zero, zero, zero),
                       theta=(one, zero, zero), chi=np.zeros((1, 0)), length_m=1.0, semi_chord_m=1.0,
                       elastic_axis_a=elastic_axis_a, tip_phi=np.ones(1), tip_theta=np.ones(1))
    return Structure(basis, np.eye(2), np.eye(2), np.zeros((2, 2)))


def two_d_limit(ks=(0.1, 0.3, 0.5), a: float = 0.0) -> float:
    """Centre strip of an AR 400 wing in uniform heave / pitch about a vs Theodorsen. Returns the worst
    relative difference of the Richardson (16, 32) values."""
    print(f"\n### 2D limit: centre strip of an AR 400 wing (ns = 20, wake 60 chords), uniform motion, pitch axis a = {a:g}\n")
    print("Coefficients per unit span, b = U = rho = 1: l_h, m_h per unit heave (up), l_t, m_t per unit pitch "
          "(nose up); moment about the axis. Theodorsen: wing_sim strip_aero with theodorsen_c.\n")
    lat = {nc: symmetric_lattice(400.0, nc, 20, 60.0, BASE["collocation"]) for nc in (8, 16, 32)}
    theo = strip_gaf(unit_section_structure(a))
    ones, zeros = np.ones(10), np.zeros(10)
    rows, worst = [], 0.0
    for k in ks:
        v = {}
        for nc, lt in lat.items():
            cl, cm = symmetric_loads(lt, k, np.c_[ones, zeros], np.c_[zeros, ones], pivot_a=a)
            v[nc] = np.array([[cl[0, 0], cl[0, 1]], [cm[0, 0], cm[0, 1]]])
        r1, r2, t = 2 * v[16] - v[8], 2 * v[32] - v[16], theo(k)
        for (i, j), name in zip(np.ndindex(2, 2), ("l_h", "l_t", "m_h", "m_t")):
            e1, e2 = abs(r1[i, j] - t[i, j]) / abs(t[i, j]), abs(r2[i, j] - t[i, j]) / abs(t[i, j])
            worst = max(worst, e2)
            rows.append((k, name, cplx(v[16][i, j]), cplx(r1[i, j]), cplx(r2[i, j]), cplx(t[i, j]),
                         f"{e1:.2%}", f"{e2:.2%}"))
    print(md_table(["k", "coef", "VLM nc=16", "Richardson 8/16", "Richardson 16/32", "Theodorsen",
                    "diff R 8/16", "diff R 16/32"], rows))
    return worst


def stretched_hale(ks=(0.1, 0.3, 0.5)) -> None:
    """hale P = Q = 1 modes on spans of AR 32, 100, 400: VLM GAF vs strip theory, entry by entry."""
    hale = load_wing("hale")
    print("\n### 3D vs strip GAF: hale P = Q = 1 modes on a stretched span (same b, a = 0)\n")
    print("Relative difference |Qhat_VLM - Qhat_strip| / |Qhat_strip| of each GAF entry (q = bending, p = torsion; "
          f"row = test mode, column = motion), VLM at the baseline {BASE}. Must go to 0 as AR grows.\n")
    rows = []
    for ar in (32.0, 100.0, 400.0):
        st = build_structure(replace(hale, semi_span_m=ar * hale.semi_chord_m, flaps=()), 1, 1)
        vlm, strip = richardson_gaf(st, **BASE), strip_gaf(st)
        for k in ks:
            qv, qs = vlm(k), strip(k)
            e = np.abs(qv - qs) / np.abs(qs)
            rows.append((f"{ar:g}", k, *(f"{x:.2%}" for x in e.ravel())))
    print(md_table(["AR", "k", "qq", "qp", "pq", "pp"], rows))


def solver_check(structure: Structure, rho: float) -> None:
    """The k-method of this study on strip GAFs vs the repo's exact Theodorsen p-k and determinant."""
    pk = flutter_speed(structure, rho, (20.0, 45.0), 26)
    det = flutter_determinant(structure, rho, pk.speed_mps, pk.frequency_rad_s)
    strip = strip_gaf(structure)
    direct = vg_flutter(structure, rho, strip)
    spline = vg_flutter(structure, rho, tabulate(strip, K_GRID))
    print("\n### Solver check: exact Theodorsen strip theory, hale P = Q = 1\n")
    print(md_table(["method", "U_f m/s", "omega_f rad/s"], [
        ("wing_sim.analysis.theodorsen_flutter p-k", f"{pk.speed_mps:.4f}", f"{pk.frequency_rad_s:.4f}"),
        ("wing_sim.analysis.theodorsen_flutter determinant", f"{det.speed_mps:.4f}", f"{det.frequency_rad_s:.4f}"),
        ("this study's k-method, strip GAF exact in k", f"{direct.speed_mps:.4f}", f"{direct.frequency_rad_s:.4f}"),
        (f"this study's k-method, strip GAF cubic on {K_GRID.size} k", f"{spline.speed_mps:.4f}",
         f"{spline.frequency_rad_s:.4f}")]))


def hale_point(structure, rho, ks=K_GRID, direct=False, **overrides) -> Flutter:
    """VLM flutter point: baseline discretisation BASE with overrides (ns, nc, wake_chords, collocation)."""
    gaf = richardson_gaf(structure, **{**BASE, **overrides})
    return vg_flutter(structure, rho, tabulate(gaf, ks), refine=gaf if direct else None)


def single_lattice_point(structure, rho, nc: int) -> Flutter:
    """Flutter point from one lattice of nc chordwise panels (no Richardson), otherwise BASE."""
    ar = structure.basis.length_m / structure.basis.semi_chord_m
    lat = symmetric_lattice(ar, nc, BASE["ns"], BASE["wake_chords"], BASE["collocation"])
    return vg_flutter(structure, rho, tabulate(lambda k: vlm_gaf(structure, lat, k), K_GRID))


def convergence(structure: Structure, rho: float) -> Flutter:
    """Vary one discretisation parameter at a time around BASE; returns the baseline point."""
    f = lambda p: (f"{p.speed_mps:.3f}", f"{p.frequency_rad_s:.3f}", f"{p.reduced_frequency:.4f}")
    print("\n### Convergence of the hale (AR 32) VLM flutter point, P = Q = 1\n")
    print(f"Baseline: ns = {BASE['ns']} spanwise panels (full span, cosine spaced, collocation "
          f"'{BASE['collocation']}'), Richardson over nc = {BASE['nc']} / {2 * BASE['nc']}, wake "
          f"{BASE['wake_chords']:g} chords, GAF cubic on {K_GRID.size} k in [{K_GRID[0]:g}, {K_GRID[-1]:g}]. "
          "Each row changes one thing.\n")
    base = hale_point(structure, rho)
    rows = [("baseline", "", *f(base))]
    for coll in ("cosine", "mid"):
        for ns in (32, 64, 128):
            if coll == BASE["collocation"] and ns == BASE["ns"]:
                continue
            rows.append((f"spanwise, collocation '{coll}'", f"ns = {ns}", *f(hale_point(structure, rho, ns=ns, collocation=coll))))
    for nc in (8, 16, 32):
        rows.append(("chordwise, one lattice", f"nc = {nc}", *f(single_lattice_point(structure, rho, nc))))
    for nc in (4, 8):
        rows.append(("chordwise, Richardson", f"nc = {nc} / {2 * nc}", *f(hale_point(structure, rho, nc=nc))))
    for wc in (20.0, 40.0, 160.0):
        rows.append(("wake length", f"{wc:g} chords", *f(hale_point(structure, rho, wake_chords=wc))))
    for nk in (8, 12):
        rows.append(("k grid", f"{nk} points", *f(hale_point(structure, rho, np.linspace(0.05, 1.0, nk)))))
    rows.append(("k grid", "none: VLM at each Brent step", *f(hale_point(structure, rho, direct=True))))
    print(md_table(["parameter", "value", "U_f m/s", "omega_f rad/s", "k_f"], rows))
    return base


def convergence_p3(structure: Structure, rho: float) -> None:
    """A shorter convergence table for P = Q = 3 (6 modes)."""
    f = lambda p: (f"{p.speed_mps:.3f}", f"{p.frequency_rad_s:.3f}", f"{p.reduced_frequency:.4f}")
    print("\n### Convergence of the hale VLM flutter point, P = Q = 3 (one change at a time from the baseline)\n")
    rows = [("baseline", "", *f(hale_point(structure, rho)))]
    for ns in (32, 128):
        rows.append(("spanwise, collocation 'cosine'", f"ns = {ns}", *f(hale_point(structure, rho, ns=ns))))
    rows.append(("chordwise, Richardson", "nc = 8 / 16", *f(hale_point(structure, rho, nc=8))))
    rows.append(("wake length", "40 chords", *f(hale_point(structure, rho, wake_chords=40.0))))
    rows.append(("k grid", "12 points", *f(hale_point(structure, rho, np.linspace(0.05, 1.0, 12)))))
    print(md_table(["parameter", "value", "U_f m/s", "omega_f rad/s", "k_f"], rows))


def outside_table_check(structure: Structure, rho: float, ks, **overrides) -> None:
    """k-method damping g of every branch outside the tabulated k range, VLM evaluated directly."""
    gaf = richardson_gaf(structure, **{**BASE, **overrides})
    b = structure.basis.semi_chord_m
    rows = []
    for k in ks:
        lam = _vg_eigs(structure, rho, gaf, k)
        lam = lam[np.argsort(-lam.real)]
        w = 1.0 / np.sqrt(lam.real)
        rows.append((k, *(f"{wi * b / k:.2f} m/s: g = {gi:+.4f}" for wi, gi in zip(w, lam.imag / lam.real))))
    n = structure.n_modes
    print(f"\nOutside the k table (VLM at each k, P = Q = {n // 2}, {overrides or 'baseline'}): no branch may have g > 0 below the flutter speed\n")
    print(md_table(["k", *(f"branch {j} (U = omega b / k)" for j in range(n))], rows))


def chord_averaged_c(k: float) -> complex:
    """2D limit of the chord-averaged Peters-He inflow with infinitely many states (docs/peters3d.md §3):
    C = 1 / (1 + F), F = (pi k / 2) J0(k)^2 + i k PV int_0^inf kappa J0(kappa)^2 / (kappa^2 - k^2) d kappa."""
    from scipy.integrate import quad
    from scipy.special import j0

    k = float(np.asarray(k).item())
    top = 400.0
    pv = quad(lambda t: t * j0(t) ** 2 / (t + k), 0.0, top, weight="cauchy", wvar=k, limit=4000)[0] + 1.0 / (np.pi * top)
    return 1.0 / (1.0 + 0.5 * np.pi * k * j0(k) ** 2 + 1j * k * pv)


def diagnostics(structure: Structure, rho: float, strip_point) -> None:
    """Where the 3D difference comes from: steady GAFs (lifting surface vs lifting line vs strip) and
    strip-theory flutter with the 2D-limit C(k) of the chord-averaged Peters-He inflow."""
    from wing_sim.aero.lifting_line import lifting_line

    basis = structure.basis
    L, b, a = basis.length_m, basis.semi_chord_m, basis.elastic_axis_a
    ll = lifting_line(L, 2.0 * b, lambda eta: torsion_shapes(np.abs(eta) * L, L, 1)[:, 0], terms=200)
    lift = 0.5 * ll.lift_per_dynamic_pressure_m(basis.s_m / L)   # l / (rho U^2), N/m per (kg/m^3 m^2/s^2)
    q_ll = np.array([basis.integrate(basis.phi[0][:, :1], lift[:, None])[0, 0],
                     basis.integrate(basis.theta[0][:, :1], b * (0.5 + a) * lift[:, None])[0, 0]])
    q_vlm = richardson_gaf(structure, **BASE)(0.0)[:, 1].real
    q_strip = strip_gaf(structure)(0.0)[:, 1].real
    print("\n### Diagnostics: steady (k = 0) GAF of unit torsion twist Theta_1 = sin(pi s / 2L), hale\n")
    print("Q_qp = int Phi_1 l ds / (rho U^2) (m), Q_pp = int Theta_1 m_EA ds / (rho U^2) (m^2). Lifting line: "
          "wing_sim.aero.lifting_line (Prandtl, 200 terms), moment b (1/2 + a) l.\n")
    rows = [(name, f"{q[0]:.4f}", f"{q[0] / q_strip[0] - 1:+.2%}", f"{q[1]:.4f}", f"{q[1] / q_strip[1] - 1:+.2%}")
            for name, q in (("strip", q_strip), ("lifting line", q_ll), ("VLM lifting surface", q_vlm))]
    print(md_table(["model", "Q_qp", "vs strip", "Q_pp", "vs strip"], rows))
    ca = flutter_determinant(structure, rho, strip_point.speed_mps, strip_point.frequency_rad_s, ck=chord_averaged_c,
                             tol=1e-10)
    print(f"\nstrip theory with the chord-averaged Peters-He 2D-limit C(k) (infinite states): U_f = {ca.speed_mps:.3f} m/s, "
          f"omega_f = {ca.frequency_rad_s:.3f} rad/s (exact Theodorsen C(k): {strip_point.speed_mps:.3f}, "
          f"{strip_point.frequency_rad_s:.3f})")


def main() -> int:
    t0 = time.perf_counter()
    hale = load_wing("hale")
    rho = hale.air_density_kg_m3
    st1 = build_structure(hale, 1, 1)
    basis = st1.basis
    shapes = mode_shapes(st1, basis.s_m)
    assert np.allclose(shapes[0], basis.heave) and np.allclose(shapes[1], basis.pitch), "mode shapes"
    print(f"hale: L = {basis.length_m} m, b = {basis.semi_chord_m} m (AR L/b = {basis.length_m / basis.semi_chord_m:g}), "
          f"a = {basis.elastic_axis_a}, rho = {rho} kg/m^3, no structural damping")

    worst = two_d_limit()
    print(f"\nworst 2D-limit difference (Richardson 16/32): {worst:.2%}")
    stretched_hale()
    solver_check(st1, rho)
    convergence(st1, rho)
    outside_table_check(st1, rho, (1.5, 2.0, 3.0))
    outside_table_check(st1, rho, (0.02, 0.03, 0.04), wake_chords=160.0)
    convergence_p3(build_structure(hale, 3, 3), rho)

    print("\n### hale flutter: VLM lifting surface next to strip theory and Peters-He\n")
    rows = []
    for n in (1, 3, 5):
        st = build_structure(hale, n, n)
        vlm = hale_point(st, rho, direct=True)
        res = determinant_residual(st, rho, richardson_gaf(st, **BASE), vlm)
        th = flutter_speed(st, rho, (20.0, 45.0), 26)
        jw = flutter_speed(st, rho, (20.0, 45.0), 26, ck=jones_wagner_c)
        rows.append((f"P = Q = {n}", f"VLM (Richardson {BASE['nc']}/{2 * BASE['nc']}, ns {BASE['ns']}, wake {BASE['wake_chords']:g} chords)", f"{vlm.speed_mps:.3f}",
                     f"{vlm.frequency_rad_s:.3f}", f"{vlm.reduced_frequency:.4f}", f"det residual {res:.1e}"))
        if n == 5:
            fine = hale_point(st, rho, ns=128)
            rows.append(("P = Q = 5", "VLM, ns 128 (check)", f"{fine.speed_mps:.3f}", f"{fine.frequency_rad_s:.3f}",
                         f"{fine.reduced_frequency:.4f}", ""))
        rows.append((f"P = Q = {n}", "strip, exact Theodorsen (wing_sim p-k)", f"{th.speed_mps:.3f}",
                     f"{th.frequency_rad_s:.3f}", f"{th.reduced_frequency:.4f}", f"VLM / strip - 1 = {vlm.speed_mps / th.speed_mps - 1:+.2%}"))
        rows.append((f"P = Q = {n}", "strip, Jones-Wagner C(k) (= Wagner state space)", f"{jw.speed_mps:.3f}",
                     f"{jw.frequency_rad_s:.3f}", f"{jw.reduced_frequency:.4f}", ""))
        if n == 1:
            for name, (u, w) in PETERS_HE.items():
                rows.append(("P = Q = 1", name, f"{u:.2f}", f"{w:.2f}", "", f"VLM / it - 1 = {vlm.speed_mps / u - 1:+.2%}"))
            for name, u in SEED.items():
                rows.append(("P = Q = 1", name, f"{u:.2f}", "", "", f"VLM / it - 1 = {vlm.speed_mps / u - 1:+.2%}"))
    print(md_table(["modes", "model", "U_f m/s", "omega_f rad/s", "k_f", "note"], rows))
    diagnostics(st1, rho, flutter_speed(st1, rho, (20.0, 45.0), 26))
    print(f"\ntotal {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
