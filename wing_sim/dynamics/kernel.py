"""Compiled (numba) right-hand side and RK4 step of the aeroelastic system, for real-time stepping.

Same equations as `AeroelasticModel.derivative` (wing_sim/dynamics/aeroelastic.py), fused into one kernel
with every operand precomputed: the aerodynamic U-polynomial coefficients, the linear structure and
the nonlinear-beam tensor matrices of `NonlinearBeam` (inertia_cross, inertia_pairs,
bending_stiffness, mixed_stiffness). The airspeed is held over a step; matrices at U are formed
once per step into preallocated buffers; no allocation in the hot path. The mass matrix
M0 - Mq + M_nl(q) is symmetric positive definite, solved by an in-place Cholesky factorisation.

Compilation is cached on disk (numba cache=True); `FastRHS(model)` costs the tensor copy only.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["FastRHS"]

# Reassociation lets LLVM vectorise the dot-product reductions (several times faster); no
# 'nnan'/'ninf', so a non-finite state still propagates and is caught by the caller.
_FASTMATH = {"reassoc", "contract", "nsz", "arcp"}


@njit(cache=True, fastmath=_FASTMATH)
def _assemble(U, c0, c1, c2, out):
    """out = c0 + U c1 + U^2 c2 for one stacked operand (all 2-D, same shape)."""
    u2 = U * U
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = c0[i, j] + U * c1[i, j] + u2 * c2[i, j]


@njit(cache=True, fastmath=_FASTMATH)
def _cholesky_solve(a, b, x):
    """Solve a x = b for SPD a (overwritten by its Cholesky factor)."""
    n = a.shape[0]
    for j in range(n):
        s = a[j, j]
        for k in range(j):
            s -= a[j, k] * a[j, k]
        d = np.sqrt(s)
        a[j, j] = d
        for i in range(j + 1, n):
            s = a[i, j]
            for k in range(j):
                s -= a[i, k] * a[j, k]
            a[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= a[i, k] * x[k]
        x[i] = s / a[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= a[k, i] * x[k]
        x[i] = s / a[i, i]


@njit(cache=True, fastmath=_FASTMATH)
def _rhs(x, u, force_mat, Fu, minv, mass_lin, rate_ptr, rate_idx, rate_val, P, Q, inertia, stiffness,
         nl_q, x_mixed, t_cross, pairs_p, pairs_q, mass, force, kq, vec, z, out):
    """out = x_t for state x = [eta, eta_t, x_a] and flap inputs u (see module docstring).

    force_mat = [Kq - K0 | Cq - C0 | E] acts on x; the aerodynamic state rates are one sparse
    (CSR) product of [A B0 B1 B2 Bu] reordered to act on z = [x, eta_tt, u]. Nonlinear tensors
    act on symmetric pair products packed as i <= k (pairs_p, pairs_q): nl_q (P^2, 2 Pp + Qp) maps
    [q_t q_t, q q, p p] to the q-row coefficients, x_mixed (Q^2, Pp) maps q q to the p-row ones,
    t_cross (P^2, Pp) maps q q to the mass. Without nonlinear inertia the mass inverse is minv.
    """
    n = P + Q
    m = x.shape[0]
    nu = u.shape[0]
    for i in range(n):
        s = 0.0
        for j in range(m):
            s += force_mat[i, j] * x[j]
        for j in range(nu):
            s += Fu[i, j] * u[j]
        force[i] = s
    if inertia or stiffness:
        npp = pairs_p.shape[0]
        for c in range(npp):
            i, k = pairs_p[c, 0], pairs_p[c, 1]
            vec[c] = x[n + i] * x[n + k]
            vec[npp + c] = x[i] * x[k]
        for c in range(pairs_q.shape[0]):
            vec[2 * npp + c] = x[P + pairs_q[c, 0]] * x[P + pairs_q[c, 1]]
        nv = vec.shape[0]
        for r in range(P * P):
            s = 0.0
            for c in range(nv):
                s += nl_q[r, c] * vec[c]
            kq[r] = s
        for j in range(P):
            s = 0.0
            for i in range(P):
                s += kq[j * P + i] * x[i]
            force[j] -= s
        if stiffness:
            for a in range(Q):
                s = 0.0
                for b in range(Q):
                    t = 0.0
                    for c in range(npp):
                        t += x_mixed[a * Q + b, c] * vec[npp + c]
                    s += t * x[P + b]
                force[P + a] -= s
    acc = out[n:2 * n]
    if inertia:
        npp = pairs_p.shape[0]
        for i in range(n):
            for j in range(n):
                mass[i, j] = mass_lin[i, j]
        for j in range(P):
            for l in range(j, P):
                s = 0.0
                for c in range(npp):
                    s += t_cross[j * P + l, c] * vec[npp + c]
                mass[j, l] += s
                if l != j:
                    mass[l, j] += s
        _cholesky_solve(mass, force, acc)
    else:
        for i in range(n):
            s = 0.0
            for j in range(n):
                s += minv[i, j] * force[j]
            acc[i] = s
    for i in range(n):
        out[i] = x[n + i]
        z[m + i] = acc[i]
    for i in range(m):
        z[i] = x[i]
    for i in range(nu):
        z[m + n + i] = u[i]
    for i in range(m - 2 * n):
        s = 0.0
        for k in range(rate_ptr[i], rate_ptr[i + 1]):
            s += rate_val[k] * z[rate_idx[k]]
        out[2 * n + i] = s


@njit(cache=True)
def _view(buf, offset, rows, cols):
    return buf[offset:offset + rows * cols].reshape(rows, cols), offset + rows * cols


@njit(cache=True)
def _unpack(ops, meta):
    """Views of the packed operand buffer (see FastRHS.__init__), as a tuple (no list allocation)."""
    P, Q, na, nu, npp, npq, nnz = meta[0], meta[1], meta[2], meta[3], meta[4], meta[5], meta[8]
    n = P + Q
    m = 2 * n + na
    force_mat, o = _view(ops, 0, n, m)
    fu, o = _view(ops, o, n, nu)
    minv, o = _view(ops, o, n, n)
    mass_lin, o = _view(ops, o, n, n)
    rate_val, o = _view(ops, o, 1, nnz)
    nl_q, o = _view(ops, o, P * P, 2 * npp + npq)
    x_mixed, o = _view(ops, o, Q * Q, npp)
    t_cross, o = _view(ops, o, P * P, npp)
    return force_mat, fu, minv, mass_lin, rate_val, nl_q, x_mixed, t_cross


@njit(cache=True)
def _split_work(work, meta, m):
    """Scratch vectors: mass (n*n), force, kq, vec, z, and the RK4 stages k1..k4, tmp."""
    P, Q, npp, npq = meta[0], meta[1], meta[4], meta[5]
    n = P + Q
    o1 = n * n
    o2 = o1 + n
    o3 = o2 + P * P
    o4 = o3 + 2 * npp + npq
    o5 = o4 + m + n + meta[3]
    return (work[:o1], work[o1:o2], work[o2:o3], work[o3:o4], work[o4:o5], work[o5:o5 + m],
            work[o5 + m:o5 + 2 * m], work[o5 + 2 * m:o5 + 3 * m], work[o5 + 3 * m:o5 + 4 * m],
            work[o5 + 4 * m:o5 + 5 * m])


@njit(cache=True)
def _rk4(x, inputs, dt, substeps, ops, meta, index, work):
    """Advance x in place by `substeps` classical RK4 steps of dt / substeps (packed operands).

    inputs (3 * substeps, nu): the flap inputs u at the start, middle and end of each sub-step.
    """
    v = _unpack(ops, meta)
    P, Q, na, npp, npq = meta[0], meta[1], meta[2], meta[4], meta[5]
    inertia, stiffness = meta[6] != 0, meta[7] != 0
    n = P + Q
    m = x.shape[0]
    pairs_p = index[:2 * npp].reshape(npp, 2)
    pairs_q = index[2 * npp:2 * (npp + npq)].reshape(npq, 2)
    rate_ptr = index[2 * (npp + npq):2 * (npp + npq) + na + 1]
    rate_idx = index[2 * (npp + npq) + na + 1:]
    w = _split_work(work, meta, m)
    mass = w[0].reshape(n, n)
    k1, k2, k3, k4, tmp = w[5], w[6], w[7], w[8], w[9]
    h = dt / substeps
    for step in range(substeps):
        u0, um, u1 = inputs[3 * step], inputs[3 * step + 1], inputs[3 * step + 2]
        _rhs(x, u0, v[0], v[1], v[2], v[3], rate_ptr, rate_idx, v[4][0], P, Q, inertia, stiffness,
             v[5], v[6], v[7], pairs_p, pairs_q, mass, w[1], w[2], w[3], w[4], k1)
        for i in range(m):
            tmp[i] = x[i] + 0.5 * h * k1[i]
        _rhs(tmp, um, v[0], v[1], v[2], v[3], rate_ptr, rate_idx, v[4][0], P, Q, inertia, stiffness,
             v[5], v[6], v[7], pairs_p, pairs_q, mass, w[1], w[2], w[3], w[4], k2)
        for i in range(m):
            tmp[i] = x[i] + 0.5 * h * k2[i]
        _rhs(tmp, um, v[0], v[1], v[2], v[3], rate_ptr, rate_idx, v[4][0], P, Q, inertia, stiffness,
             v[5], v[6], v[7], pairs_p, pairs_q, mass, w[1], w[2], w[3], w[4], k3)
        for i in range(m):
            tmp[i] = x[i] + h * k3[i]
        _rhs(tmp, u1, v[0], v[1], v[2], v[3], rate_ptr, rate_idx, v[4][0], P, Q, inertia, stiffness,
             v[5], v[6], v[7], pairs_p, pairs_q, mass, w[1], w[2], w[3], w[4], k4)
        for i in range(m):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def _rk4_record(x, inputs, dt, substeps, n_samples, ops, meta, index, work, out):
    """n_samples times: advance x by dt (substeps RK4 steps, inputs as in _rk4), then copy x to out[k]."""
    for k in range(n_samples):
        _rk4(x, inputs, dt, substeps, ops, meta, index, work)
        out[k, :] = x


@njit(cache=True)
def _rk4_record_gust(x, held, gust_index, gust, fractions, dt, substeps, every, ops, meta, index, work, inputs, out):
    """len(gust) - 1 ticks of dt (substeps RK4 steps each) at inputs `held` except column gust_index,
    w_g = gust[t] + (gust[t + 1] - gust[t]) * fractions at the sub-step points; x into out every `every` ticks."""
    for t in range(gust.shape[0] - 1):
        w0, dw = gust[t], gust[t + 1] - gust[t]
        for r in range(3 * substeps):
            inputs[r, :] = held
            inputs[r, gust_index] = w0 + dw * fractions[r]
        _rk4(x, inputs, dt, substeps, ops, meta, index, work)
        if (t + 1) % every == 0:
            out[(t + 1) // every - 1, :] = x


@njit(cache=True)
def _derivative(x, u, ops, meta, index, work):
    """One right-hand-side evaluation through the packed operands (used by checks)."""
    out = np.zeros(x.shape[0])
    tmp = x.copy()
    # an RK4 step of zero length evaluates k1 = x_t into the work buffer
    inputs = np.empty((3, u.shape[0]))
    for r in range(3):
        inputs[r] = u
    _rk4(tmp, inputs, 0.0, 1, ops, meta, index, work)
    w = _split_work(work, meta, x.shape[0])
    out[:] = w[5]
    return out


_OPERANDS = ("Mq", "Cq", "Kq", "E", "Fu", "A", "B0", "B1", "B2", "Bu")


class FastRHS:
    """Precomputed operands of one AeroelasticModel and a compiled RK4 step over them.

    All operands live in one flat float64 buffer (views per operand) and one int64 index buffer,
    so that a compiled call takes a handful of arguments (numba's dispatch costs ~0.1 us each).
    """

    def __init__(self, model):
        s = model.structure
        basis = s.basis
        self.P, self.Q = P, Q = basis.n_bending, basis.n_torsion
        n = P + Q
        self.n_states = m = model.n_states
        self.n_inputs = nu = model.n_inputs
        self.n_aero = na = model.n_aero_states
        c = model.aero.coefficients
        self._coeffs = {name: tuple(np.ascontiguousarray(getattr(c[p], name), dtype=float) for p in range(3))
                        for name in _OPERANDS}
        self._at = {name: np.zeros_like(self._coeffs[name][0]) for name in _OPERANDS}
        self._m0, self._c0, self._k0 = s.mass.copy(), s.damping.copy(), s.stiffness.copy()
        nl_q, x_mixed, t_cross, pairs_p, pairs_q, inertia, stiffness = _pack_nonlinear(model.nonlinear, P, Q)
        self.inertia, self.stiffness = inertia, stiffness
        # sparsity of the stacked rate matrix [B0 B1 A B2 Bu] over every U power
        pattern = sum(np.abs(self._rate_matrix(k)) for k in range(3)) > 0
        rows, cols = np.nonzero(pattern)
        self._rate_rows, self._rate_cols = rows, cols
        ptr = np.searchsorted(rows, np.arange(na + 1))
        self.meta = np.array([P, Q, na, nu, len(pairs_p), len(pairs_q), int(inertia), int(stiffness), len(rows)],
                             dtype=np.int64)
        self.index = np.concatenate([pairs_p.ravel(), pairs_q.ravel(), ptr, cols]).astype(np.int64)
        shapes = [(n, m), (n, nu), (n, n), (n, n), (1, len(rows)), nl_q.shape, x_mixed.shape, t_cross.shape]
        self.ops = np.zeros(sum(r * c for r, c in shapes))
        views, o = [], 0
        for r, cc in shapes:
            views.append(self.ops[o:o + r * cc].reshape(r, cc))
            o += r * cc
        self._force_mat, self._fu, self._minv, self._mass_lin, self._rate_val = views[:5]
        views[5][:], views[6][:], views[7][:] = nl_q, x_mixed, t_cross
        self.work = np.zeros(n * n + n + P * P + nl_q.shape[1] + (m + n + nu) + 5 * m)
        self.airspeed_mps = None
        self._held = {}

    def _rate_matrix(self, power: int | None = None) -> np.ndarray:
        """[B0 B1 A B2 Bu] acting on z = [eta, eta_t, x_a, eta_tt, u] (coefficient of U^power, or at U)."""
        get = (lambda name: self._coeffs[name][power]) if power is not None else (lambda name: self._at[name])
        return np.hstack([get("B0"), get("B1"), get("A"), get("B2"), get("Bu")])

    def set_airspeed(self, airspeed_mps: float) -> None:
        """Form every operand at U (m/s) in the packed buffer; a no-op when U is unchanged."""
        U = float(airspeed_mps)
        if U == self.airspeed_mps:
            return
        for name in _OPERANDS:
            _assemble(U, *self._coeffs[name], self._at[name])
        at = self._at
        n = self.P + self.Q
        self._mass_lin[:] = self._m0 - at["Mq"]
        self._minv[:] = np.linalg.inv(self._mass_lin)
        self._force_mat[:, :n] = at["Kq"] - self._k0
        self._force_mat[:, n:2 * n] = at["Cq"] - self._c0
        self._force_mat[:, 2 * n:] = at["E"]
        self._fu[:] = at["Fu"]
        self._rate_val[0] = self._rate_matrix()[self._rate_rows, self._rate_cols]
        self.airspeed_mps = U

    def derivative(self, x: np.ndarray, airspeed_mps: float, u: np.ndarray) -> np.ndarray:
        """x_t (new array), for checks against AeroelasticModel.derivative."""
        self.set_airspeed(airspeed_mps)
        x = np.ascontiguousarray(x, dtype=float)
        u = np.ascontiguousarray(u, dtype=float)
        return _derivative(x, u, self.ops, self.meta, self.index, self.work)

    def step(self, x: np.ndarray, airspeed_mps: float, u: np.ndarray, dt_s: float, substeps: int = 1) -> None:
        """Advance x (float64, contiguous) in place by dt_s with `substeps` RK4 steps at fixed U.

        u: flap inputs (3F) held over the step, or a float64 C-contiguous array (3 * substeps, 3F) of
        the inputs at the start, middle and end of every sub-step (a smoothly varying actuator keeps
        RK4's order). The hot path does no conversion: pass float64 arrays.
        """
        if airspeed_mps != self.airspeed_mps:
            self.set_airspeed(airspeed_mps)
        if u.ndim == 1:
            held = self._held.get(substeps)
            if held is None:
                held = self._held[substeps] = np.zeros((3 * substeps, self.n_inputs))
            held[:] = u
            u = held
        elif u.shape != (3 * substeps, self.n_inputs):
            raise ValueError(f"u: expected ({self.n_inputs},) or ({3 * substeps}, {self.n_inputs}), got {u.shape}")
        _rk4(x, u, dt_s, substeps, self.ops, self.meta, self.index, self.work)

    def record(self, x: np.ndarray, airspeed_mps: float, u: np.ndarray, dt_s: float, substeps: int,
               out: np.ndarray) -> None:
        """len(out) consecutive `step`s of dt_s at held inputs u (3F), x copied into out[k] after each."""
        if airspeed_mps != self.airspeed_mps:
            self.set_airspeed(airspeed_mps)
        held = self._held.get(substeps)
        if held is None:
            held = self._held[substeps] = np.zeros((3 * substeps, self.n_inputs))
        held[:] = u
        _rk4_record(x, held, dt_s, substeps, out.shape[0], self.ops, self.meta, self.index, self.work, out)

    def record_gust(self, x: np.ndarray, airspeed_mps: float, u: np.ndarray, gust_index: int, gust_ticks: np.ndarray,
                    fractions: np.ndarray, dt_s: float, substeps: int, every: int, out: np.ndarray) -> None:
        """len(gust_ticks) - 1 `step`s of dt_s at inputs u (nu) except column gust_index: w_g linearly
        interpolated between the tick values gust_ticks (m/s) at the sub-step points `fractions`
        (3 * substeps, in units of dt_s); x copied into out every `every` ticks."""
        if airspeed_mps != self.airspeed_mps:
            self.set_airspeed(airspeed_mps)
        held = self._held.get(substeps)
        if held is None:
            held = self._held[substeps] = np.zeros((3 * substeps, self.n_inputs))
        _rk4_record_gust(x, np.ascontiguousarray(u, dtype=float), int(gust_index), gust_ticks, fractions, dt_s,
                         substeps, int(every), self.ops, self.meta, self.index, self.work, held, out)


def _pack_nonlinear(nl, P: int, Q: int):
    """Fold NonlinearBeam's tensor matrices onto packed symmetric pair products (i <= k)."""
    pairs_p = np.array([(i, k) for i in range(P) for k in range(i, P)], dtype=np.int64)
    pairs_q = np.array([(a, b) for a in range(Q) for b in range(a, Q)], dtype=np.int64)

    def fold(matrix, pairs, size):  # columns (i, k) and (k, i) of a matrix acting on x_i x_k
        cols = [matrix[:, i * size + k] + (matrix[:, k * size + i] if k != i else 0.0) for i, k in pairs]
        return np.ascontiguousarray(np.stack(cols, axis=1))

    if nl is None:
        return (np.zeros((P * P, 2 * len(pairs_p) + len(pairs_q))), np.zeros((Q * Q, len(pairs_p))),
                np.zeros((P * P, len(pairs_p))), pairs_p, pairs_q, False, False)
    nl_q = np.hstack([fold(nl.inertia_pairs, pairs_p, P), fold(nl.bending_stiffness, pairs_p, P),
                      fold(np.ascontiguousarray(nl.mixed_stiffness.T), pairs_q, Q)])
    return (nl_q, fold(nl.mixed_stiffness, pairs_p, P), fold(nl.inertia_cross, pairs_p, P), pairs_p, pairs_q,
            bool(nl.inertia), bool(nl.stiffness))
