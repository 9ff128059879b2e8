"""Peters 2D finite-state inflow, strip theory on Z spanwise elements (seed §2.2.2, Eqs. 15-20).

Peters, Karunamoorthy & Cao (1995), "Finite state induced flow models Part I: two-dimensional thin
airfoil", J. Aircraft 32(2). With w the 3/4-chord downwash (m/s, `strip.py`) and N inflow states
lambda_n (m/s):

  L_c = 2 pi rho U b (w - lambda_0),   M_c = b (1/2 + a) L_c,   lambda_0 = 1/2 sum_n b_n lambda_n
  [A] {lambda_t} + (U / b) {lambda} = {c} w_t,
  w_t = -v_tt + U phi_t + b (1/2 - a) phi_tt + (T10/pi) U beta_t + (b T11 / 2 pi) beta_tt

  b_n = (-1)^(n-1) (N+n-1)! / ((N-n-1)! (n!)^2) (n < N),  b_N = (-1)^(N+1),  c_n = 2/n,
  A = D + d b^T + c d^T + 1/2 c b^T,  D(n, n-1) = 1/(2n),  D(n, n+1) = -1/(2n),  d = (1/2, 0, ..., 0).

(The seed's Eq. 20 writes the right-hand side with h positive down: h_tt = -v_tt.) In the frequency
domain this gives the lift deficiency C_N(k) = 1 - 1/2 b^T (ik A + I)^-1 c ik, which tends to
Theodorsen's C(k) as N grows (`lift_deficiency`).

Spanwise (seed §2.2.2): the wing is cut into Z equal elements; the N states of an element do not
vary along it and are driven by the motion at the element mid-point. Z N states in all.
Loads (`loads="strip"`, the default): w and the apparent-mass loads are integrated exactly along
the span (the shared strip pieces), only lambda_0 is piecewise constant per element; the element
edges must be quadrature breakpoints (`breakpoints_m`). `loads="midpoint"` evaluates every load at
the element mid-point and lumps it over the element (a reading of the seed, kept for comparison).
A typical section is one element of unit span.

Every coefficient is of degree <= 2 in U: A ~ U, E ~ U, B1 ~ U, B2 ~ 1, Bu ~ 1 and U.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.linalg import block_diag

from wing_sim.aero.base import AeroModel, check_count
from wing_sim.aero.strip import strip_geometry, strip_systems
from wing_sim.structure.beam_modes import bending_shapes, torsion_shapes
from wing_sim.structure.galerkin import Structure
from wing_sim.structure.modal_basis import ModalBasis
from wing_sim.wing import Flap, Wing

__all__ = ["inflow_matrices", "lift_deficiency", "element_edges_m", "breakpoints_m", "peters2d_model",
           "DEFAULT_STATES", "DEFAULT_ELEMENTS", "MAX_STATES"]

DEFAULT_STATES = 8     # the seed's converged choice (Tables 5-7)
DEFAULT_ELEMENTS = 5   # spanwise elements on a wing (seed Table 5, converged corner)
MAX_STATES = 14        # beyond, A (cond ~1e11 at N = 14) loses C_N(k) to double-precision round-off




@lru_cache(maxsize=64)
def _inflow_matrices(n_states: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    N = n_states
    fact = math.factorial
    # exact integers first: b_n reaches ~1e6 at N = 12 and the factorial ratio must not round
    b = np.array([float((-1) ** (n - 1) * fact(N + n - 1) // (fact(N - n - 1) * fact(n) ** 2)) for n in range(1, N)]
                 + [float((-1) ** (N + 1))])
    n = np.arange(1, N + 1, dtype=float)
    c = 2.0 / n
    d = np.zeros(N)
    d[0] = 0.5
    D = np.zeros((N, N))
    for i in range(1, N):          # row n = i + 1 (1-based)
        D[i, i - 1] = 1.0 / (2.0 * n[i])
    for i in range(N - 1):
        D[i, i + 1] = -1.0 / (2.0 * n[i])
    A = D + np.outer(d, b) + np.outer(c, d) + 0.5 * np.outer(c, b)
    for arr in (A, b, c):
        arr.setflags(write=False)
    return A, b, c


def inflow_matrices(n_states: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Peters' (A (N, N), b (N,), c (N,)) for N inflow states (seed Eqs. 18-20; dimensionless)."""
    return _inflow_matrices(check_count("states", n_states, 1, MAX_STATES))


def lift_deficiency(k, n_states: int) -> np.ndarray:
    """Lift deficiency C_N(k) = 1 - lambda_0 / w of the N-state model at reduced frequency k = omega b / U.

    Independent of the airspeed; compare with `theodorsen.theodorsen_c(k)` (complex, dimensionless).
    """
    A, b, c = inflow_matrices(n_states)
    k = np.atleast_1d(np.asarray(k, dtype=float))
    out = np.empty(k.shape, dtype=complex)
    eye = np.eye(A.shape[0])
    for i, kk in enumerate(k.flat):
        lam = np.linalg.solve(1j * kk * A + eye, 1j * kk * c)  # lambda / w per unit downwash
        out.flat[i] = 1.0 - 0.5 * b @ lam
    return out


def element_edges_m(semi_span_m: float, elements: int) -> np.ndarray:
    """Edges (Z + 1,) of Z equal spanwise aerodynamic elements on [0, L], m."""
    Z = check_count("elements", elements, 1)
    if not semi_span_m > 0:
        raise ValueError(f"semi_span_m: must be positive, got {semi_span_m!r}")
    return np.linspace(0.0, float(semi_span_m), Z + 1)


def breakpoints_m(wing: Wing, elements: int = DEFAULT_ELEMENTS, **_) -> tuple[float, ...]:
    """Element edges of a wing (m) for the quadrature of `wing_basis` (used by `build_model`)."""
    return tuple(float(e) for e in element_edges_m(wing.semi_span_m, elements))


def _is_section(basis: ModalBasis) -> bool:
    return basis.s_m.size == 1  # `section_basis`: one station of unit width


def _element_membership(basis: ModalBasis, edges: np.ndarray) -> np.ndarray:
    """(G, Z) indicator of the element each station lies in; checks the quadrature resolves the edges."""
    s, w = basis.s_m, basis.weight_m
    member = (s[:, None] > edges[None, :-1]) & (s[:, None] < edges[None, 1:])
    if np.any(member.sum(axis=1) != 1):
        raise ValueError("structure: a quadrature station lies on an element edge or outside the span")
    covered = w @ member
    lengths = np.diff(edges)
    if not np.allclose(covered, lengths, rtol=1e-9, atol=0.0):
        raise ValueError("structure: its quadrature does not resolve the aerodynamic element edges; build it "
                         "with breakpoints_m=peters2d.breakpoints_m(wing, elements=Z) (build_model does this)")
    return member.astype(float)


def _midpoint_basis(basis: ModalBasis, flaps: tuple[Flap, ...], edges: np.ndarray) -> ModalBasis:
    """The basis sampled at element mid-points, each weighted by its element length (lumped)."""
    mid = 0.5 * (edges[:-1] + edges[1:])
    L, P, Q = basis.length_m, basis.n_bending, basis.n_torsion
    chi = np.zeros((mid.size, len(flaps)))
    for f, flap in enumerate(flaps):  # same rule as `wing_basis`
        chi[:, f] = (mid > flap.span_start_m) & (mid < flap.span_end_m)
    return ModalBasis(
        s_m=mid, weight_m=np.diff(edges), phi=tuple(bending_shapes(mid, L, P, d) for d in range(4)),
        theta=tuple(torsion_shapes(mid, L, Q, d) for d in range(3)), chi=chi, length_m=L,
        semi_chord_m=basis.semi_chord_m, elastic_axis_a=basis.elastic_axis_a,
        tip_phi=basis.tip_phi, tip_theta=basis.tip_theta)


def _downwash_rate_maps(geometry):
    """U-coefficients of w_t at the stations of `geometry`: (on eta_d, on eta_dd, on u) per power of U.

    w = W_eta eta + W_eta_d eta_d + W_u [beta, beta_t, beta_tt], so w_t = W_eta eta_d + W_eta_d eta_dd
    + W_u shifted one column block to the right (beta -> beta_t, beta_t -> beta_tt).
    """
    shifted = []
    for m in geometry.downwash_u:
        F = m.shape[1] // 3
        if F and np.any(m[:, 2 * F:]):
            raise ValueError("downwash must not depend on the flap acceleration")
        s = np.zeros_like(m)
        s[:, F:] = m[:, : 2 * F]
        shifted.append(s)
    return geometry.downwash_eta, geometry.downwash_eta_d, tuple(shifted)


def peters2d_model(structure: Structure, flaps: tuple[Flap, ...], rho_kg_m3: float,
                   states: int = DEFAULT_STATES, elements: int | None = None, loads: str = "strip") -> AeroModel:
    """Peters 2D finite-state aerodynamics (N = `states` per element, Z = `elements`) as an `AeroModel`.

    elements: spanwise aerodynamic elements of a wing (default 5); a typical section has one.
    loads: "strip" (exact strip integration, lambda_0 piecewise constant) or "midpoint" (every load
    at the element mid-point, lumped over the element). rho_kg_m3: air density.
    States are ordered element by element: x_a = [lambda_1 .. lambda_N of element 1, ...] (m/s).
    """
    N = check_count("states", states, 1, MAX_STATES)
    if loads not in ("strip", "midpoint"):
        raise ValueError(f"loads: expected 'strip' or 'midpoint', got {loads!r}")
    if not rho_kg_m3 > 0:
        raise ValueError(f"rho_kg_m3: must be positive, got {rho_kg_m3!r}")
    basis = structure.basis
    if _is_section(basis):
        Z = 1 if elements is None else check_count("elements", elements, 1)
        if Z != 1:
            raise ValueError(f"elements: a typical section has one aerodynamic element, got {elements}")
        edges = np.array([0.0, 1.0])
        mid_basis = basis  # its single station is the element
    else:
        Z = DEFAULT_ELEMENTS if elements is None else elements
        edges = element_edges_m(basis.length_m, Z)
        mid_basis = _midpoint_basis(basis, flaps, edges)
    load_basis = basis if loads == "strip" else mid_basis
    membership = _element_membership(load_basis, edges)  # (G, Z)

    A_in, b_in, c_in = inflow_matrices(N)
    A_inv = np.linalg.inv(A_in)
    gain = A_inv @ c_in  # lambda_t = -(U/b) A^-1 lambda + A^-1 c w_t
    b = basis.semi_chord_m

    # loads: apparent mass + full quasi-steady circulatory lift (fraction 1) - lambda_0 per element
    load_geometry = strip_geometry(load_basis, flaps, rho_kg_m3)
    element_loads = load_geometry.lift_projection @ membership  # (n, Z): generalized load of unit L_c on element
    E1 = -load_geometry.circulation_gain * np.kron(element_loads, 0.5 * b_in[None, :])

    # states: driven by w_t at the element mid-points
    drive_geometry = strip_geometry(mid_basis, flaps, rho_kg_m3)
    on_eta_d, on_eta_dd, on_u = _downwash_rate_maps(drive_geometry)
    drive = lambda maps: [np.kron(m, gain[:, None]) for m in maps]  # (Z, k) -> (Z N, k), element-major
    B1, B2, Bu = drive(on_eta_d), drive(on_eta_dd), drive(on_u)
    A1 = block_diag(*[-(1.0 / b) * A_inv] * Z)

    states = [dict(B1=B1[p], B2=B2[p], Bu=Bu[p]) for p in range(3)]
    states[1].update(E=E1, A=A1)
    coeffs = strip_systems(load_geometry, flaps, 1.0, Z * N, states)
    labels = tuple(f"peters2d_element{e + 1}_lambda{j + 1}" for e in range(Z) for j in range(N))
    return AeroModel("peters2d", coeffs, labels)
