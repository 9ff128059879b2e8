"""The compiled (numba) right-hand side and RK4 step of the aeroelastic system: the production path.

Every time-marching run (the real-time `Simulator`, offline `simulate`, the reference integrator,
the in-vacuo energy studies) evaluates the equations here. They are those of
`AeroelasticModel.derivative` (wing_sim/dynamics/aeroelastic.py, the readable statement and the
oracle the tests compare this kernel against), fused into one kernel with every operand precomputed:

- the linear operands, per power of the airspeed U: F = [Kq - K0 | Cq - C0 | E] acting on the state,
  Fu on the inputs, the mass M0 - Mq, and the aerodynamic state rates [B0 B1 A B2 Bu] as one sparse
  (CSR) matrix acting on z = [x, eta_tt, u]. They are packed into one buffer and formed at U by the
  same polynomial evaluation as the aerodynamic operator (`aero.base.airspeed_polynomial`), once per
  airspeed change;
- the nonlinear-beam tensor matrices of `NonlinearBeam`, folded onto symmetric pair products.

The input count comes from the assembled aerodynamic operator (the columns of Fu and Bu: 3F flap
inputs, then whatever a model appends): nothing here assumes 3F. `aerodynamics=False` drops every
aerodynamic term (the beam in vacuo; the aerodynamic states stay at zero), `damping=False` the
structural damping. The mass matrix M0 - Mq + M_nl(q) is symmetric positive definite, solved by an
in-place Cholesky factorisation; without nonlinear inertia its inverse is formed once per airspeed.
No allocation in the hot path. Compilation is cached on disk (numba cache=True).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from wing_sim.aero.base import airspeed_polynomial

__all__ = ["FastRHS"]

# Reassociation lets LLVM vectorise the dot-product reductions (several times faster); no
# 'nnan'/'ninf', so a non-finite state still propagates and is caught by the caller.
_FASTMATH = {"reassoc", "contract", "nsz", "arcp"}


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
def _rhs(x, u, tail, free, force_mat, Fu, minv, mass_lin, rate_ptr, rate_idx, rate_val, P, Q, inertia, stiffness,
         nl_q, x_mixed, t_cross, pairs_p, pairs_q, mass, force, kq, vec, z, out):
    """out = x_t for state x = [eta, eta_t, x_a] and inputs u (see module docstring).

    force_mat = [Kq - K0 | Cq - C0 | E] acts on x; the aerodynamic state rates are one sparse
    (CSR) product of [A B0 B1 B2 Bu] reordered to act on z = [x, eta_tt, u]. Nonlinear tensors
    act on symmetric pair products packed as i <= k (pairs_p, pairs_q): nl_q (P^2, 2 Pp + Qp) maps
    [q_t q_t, q q, p p] to the q-row coefficients, x_mixed (Q^2, Pp) maps q q to the p-row ones,
    t_cross (P^2, Pp) maps q q to the mass. Without nonlinear inertia the mass inverse is minv.

    free = (states, inputs, aerodynamic states) before the decoupled tail (`_decoupled_tail`);
    tail=False leaves the tail out (its states and inputs are zero: its terms are exact zeros, and
    out's tail entries are not written). The tail's terms are summed after the rest's, so that both
    give the same numbers.
    """
    n = P + Q
    m, nu, na = x.shape[0], u.shape[0], rate_ptr.shape[0] - 1
    mf, nuf = free[0], free[1]
    if not tail:
        m, nu, na = mf, nuf, free[2]
    for i in range(n):
        s = 0.0
        for j in range(mf):
            s += force_mat[i, j] * x[j]
        for j in range(mf, m):
            s += force_mat[i, j] * x[j]
        for j in range(nuf):
            s += Fu[i, j] * u[j]
        for j in range(nuf, nu):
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
    mz = x.shape[0]  # z's layout is that of the whole state
    for i in range(n):
        out[i] = x[n + i]
        z[mz + i] = acc[i]
    for i in range(m):
        z[i] = x[i]
    for i in range(nu):
        z[mz + n + i] = u[i]
    for i in range(na):
        s = 0.0
        for k in range(rate_ptr[i], rate_ptr[i + 1]):
            s += rate_val[k] * z[rate_idx[k]]
        out[2 * n + i] = s


@njit(cache=True)
def _view(buf, offset, rows, cols):
    return buf[offset:offset + rows * cols].reshape(rows, cols), offset + rows * cols


@njit(cache=True)
def _unpack(ops, meta):
    """Views of the packed operand buffer (layout: FastRHS.__init__), as a tuple (no list allocation)."""
    P, Q, na, nu, npp, npq, nnz = meta[0], meta[1], meta[2], meta[3], meta[4], meta[5], meta[8]
    n = P + Q
    m = 2 * n + na
    force_mat, o = _view(ops, 0, n, m)
    fu, o = _view(ops, o, n, nu)
    mass_lin, o = _view(ops, o, n, n)
    rate_val, o = _view(ops, o, 1, nnz)
    minv, o = _view(ops, o, n, n)
    nl_q, o = _view(ops, o, P * P, 2 * npp + npq)
    x_mixed, o = _view(ops, o, Q * Q, npp)
    t_cross, o = _view(ops, o, P * P, npp)
    return force_mat, fu, minv, mass_lin, rate_val, nl_q, x_mixed, t_cross


@njit(cache=True)
def _split_index(index, meta):
    """Views of the int64 index buffer: symmetric pairs (i <= k) of bending and torsion modes, CSR ptr, cols."""
    na, npp, npq = meta[2], meta[4], meta[5]
    pairs_p = index[:2 * npp].reshape(npp, 2)
    pairs_q = index[2 * npp:2 * (npp + npq)].reshape(npq, 2)
    rate_ptr = index[2 * (npp + npq):2 * (npp + npq) + na + 1]
    rate_idx = index[2 * (npp + npq) + na + 1:]
    return pairs_p, pairs_q, rate_ptr, rate_idx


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
def _tail_active(x, inputs, row, free):
    """Whether the decoupled tail (`_decoupled_tail`) is on over one RK4 sub-step: any of its states in x,
    or of its inputs in the sub-step's three input rows inputs[row:row + 3], non-zero."""
    for i in range(free[0], x.shape[0]):
        if x[i] != 0.0:
            return True
    for r in range(row, row + 3):
        for j in range(free[1], inputs.shape[1]):
            if inputs[r, j] != 0.0:
                return True
    return False


@njit(cache=True)
def _rk4(x, inputs, dt, substeps, ops, meta, index, work):
    """Advance x in place by `substeps` classical RK4 steps of dt / substeps (packed operands).

    inputs (3 * substeps, nu): the inputs u at the start, middle and end of each sub-step. A sub-step
    whose tail states and inputs are all zero leaves the tail out (its states stay exactly zero).
    """
    v = _unpack(ops, meta)
    P, Q = meta[0], meta[1]
    inertia, stiffness = meta[6] != 0, meta[7] != 0
    free = (meta[9], meta[10], meta[11])
    n = P + Q
    pairs_p, pairs_q, rate_ptr, rate_idx = _split_index(index, meta)
    w = _split_work(work, meta, x.shape[0])
    mass = w[0].reshape(n, n)
    k1, k2, k3, k4, tmp = w[5], w[6], w[7], w[8], w[9]
    h = dt / substeps
    for step in range(substeps):
        u0, um, u1 = inputs[3 * step], inputs[3 * step + 1], inputs[3 * step + 2]
        tail = _tail_active(x, inputs, 3 * step, free)
        m = x.shape[0] if tail else free[0]
        _rhs(x, u0, tail, free, v[0], v[1], v[2], v[3], rate_ptr, rate_idx, v[4][0], P, Q, inertia, stiffness,
             v[5], v[6], v[7], pairs_p, pairs_q, mass, w[1], w[2], w[3], w[4], k1)
        for i in range(m):
            tmp[i] = x[i] + 0.5 * h * k1[i]
        _rhs(tmp, um, tail, free, v[0], v[1], v[2], v[3], rate_ptr, rate_idx, v[4][0], P, Q, inertia, stiffness,
             v[5], v[6], v[7], pairs_p, pairs_q, mass, w[1], w[2], w[3], w[4], k2)
        for i in range(m):
            tmp[i] = x[i] + 0.5 * h * k2[i]
        _rhs(tmp, um, tail, free, v[0], v[1], v[2], v[3], rate_ptr, rate_idx, v[4][0], P, Q, inertia, stiffness,
             v[5], v[6], v[7], pairs_p, pairs_q, mass, w[1], w[2], w[3], w[4], k3)
        for i in range(m):
            tmp[i] = x[i] + h * k3[i]
        _rhs(tmp, u1, tail, free, v[0], v[1], v[2], v[3], rate_ptr, rate_idx, v[4][0], P, Q, inertia, stiffness,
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
def _derivative(x, u, ops, meta, index, work, out):
    """out = x_t: one right-hand-side evaluation through the packed operands."""
    v = _unpack(ops, meta)
    P, Q = meta[0], meta[1]
    n = P + Q
    free = (meta[9], meta[10], meta[11])
    pairs_p, pairs_q, rate_ptr, rate_idx = _split_index(index, meta)
    w = _split_work(work, meta, x.shape[0])
    _rhs(x, u, True, free, v[0], v[1], v[2], v[3], rate_ptr, rate_idx, v[4][0], P, Q, meta[6] != 0, meta[7] != 0,
         v[5], v[6], v[7], pairs_p, pairs_q, w[0].reshape(n, n), w[1], w[2], w[3], w[4], out)


def _linear_operands(model, aerodynamics: bool, damping: bool) -> list[tuple[np.ndarray, ...]]:
    """Per U power p = 0, 1, 2: (F = [Kq - K0 | Cq - C0 | E], Fu, M0 - Mq, [B0 B1 A B2 Bu]) as dense arrays.

    The structure enters the p = 0 part; with aerodynamics=False every aerodynamic matrix is zero.
    """
    s = model.structure
    n, na, nu = model.n_modes, model.n_aero_states, model.n_inputs
    m = 2 * n + na
    parts = []
    for p, c in enumerate(model.aero.coefficients):
        on = 1.0 if aerodynamics else 0.0
        force = on * np.hstack([c.Kq, c.Cq, c.E])
        mass = -on * c.Mq
        if p == 0:
            force[:, :n] -= s.stiffness
            if damping:
                force[:, n:2 * n] -= s.damping
            mass = mass + s.mass
        rates = on * np.hstack([c.B0, c.B1, c.A, c.B2, c.Bu])
        assert force.shape == (n, m) and rates.shape == (na, m + n + nu)
        parts.append((force, on * c.Fu, mass, rates))
    return parts


class FastRHS:
    """Precomputed operands of one AeroelasticModel and a compiled RK4 step over them.

    aerodynamics=False: the beam in vacuo (no aerodynamic loads, aerodynamic states frozen at
    zero); damping=False: no structural damping. All operands live in one flat float64 buffer
    (views per operand) and one int64 index buffer, so that a compiled call takes a handful of
    arguments (numba's dispatch costs ~0.1 us each).
    """

    def __init__(self, model, aerodynamics: bool = True, damping: bool = True):
        basis = model.structure.basis
        self.P, self.Q = P, Q = basis.n_bending, basis.n_torsion
        n = P + Q
        self.n_states = m = model.n_states
        self.n_inputs = nu = model.n_inputs
        self.n_aero = na = model.n_aero_states
        self.aerodynamics, self.damping = bool(aerodynamics), bool(damping)
        parts = _linear_operands(model, self.aerodynamics, self.damping)
        nl_q, x_mixed, t_cross, pairs_p, pairs_q, inertia, stiffness = _pack_nonlinear(model.nonlinear, P, Q)
        self.inertia, self.stiffness = inertia, stiffness
        # sparsity of the rate matrix over every U power, then each power's linear operands packed flat
        rows, cols = np.nonzero(sum(np.abs(part[3]) for part in parts) > 0)
        self._poly = [np.concatenate([f.ravel(), fu.ravel(), mass.ravel(), rates[rows, cols]])
                      for f, fu, mass, rates in parts]
        ptr = np.searchsorted(rows, np.arange(na + 1))
        self.free = _decoupled_tail(model, rows, cols)
        self.meta = np.array([P, Q, na, nu, len(pairs_p), len(pairs_q), int(inertia), int(stiffness), len(rows),
                              *self.free], dtype=np.int64)
        self.index = np.concatenate([pairs_p.ravel(), pairs_q.ravel(), ptr, cols]).astype(np.int64)
        linear = self._poly[0].size
        self.ops = np.zeros(linear + n * n + nl_q.size + x_mixed.size + t_cross.size)
        self._linear = self.ops[:linear]
        self._mass_lin = self.ops[n * m + n * nu:n * m + n * nu + n * n].reshape(n, n)
        self._minv = self.ops[linear:linear + n * n].reshape(n, n)
        self.ops[linear + n * n:] = np.concatenate([nl_q.ravel(), x_mixed.ravel(), t_cross.ravel()])
        self.work = np.zeros(n * n + n + P * P + nl_q.shape[1] + (m + n + nu) + 5 * m)
        self.airspeed_mps = None
        self._held = {}

    def set_airspeed(self, airspeed_mps: float) -> None:
        """Form every linear operand at U (m/s) in the packed buffer; a no-op when U is unchanged."""
        U = float(airspeed_mps)
        if U == self.airspeed_mps:
            return
        airspeed_polynomial(self._poly, U, out=self._linear)
        if not self.inertia:  # with nonlinear inertia every evaluation factorises the mass instead
            self._minv[:] = np.linalg.inv(self._mass_lin)
        self.airspeed_mps = U

    def derivative(self, x: np.ndarray, airspeed_mps: float, u: np.ndarray | None = None,
                   out: np.ndarray | None = None) -> np.ndarray:
        """x_t at airspeed U (m/s) and inputs u (n_inputs; None: zero), into out (a new array if None)."""
        self.set_airspeed(airspeed_mps)
        x = np.ascontiguousarray(x, dtype=float)
        u = np.zeros(self.n_inputs) if u is None else np.ascontiguousarray(u, dtype=float)
        if u.shape != (self.n_inputs,):
            raise ValueError(f"u: expected ({self.n_inputs},), got {u.shape}")
        out = np.empty(self.n_states) if out is None else out
        _derivative(x, u, self.ops, self.meta, self.index, self.work, out)
        return out

    def _held_inputs(self, u: np.ndarray, substeps: int) -> np.ndarray:
        held = self._held.get(substeps)
        if held is None:
            held = self._held[substeps] = np.zeros((3 * substeps, self.n_inputs))
        held[:] = u
        return held

    def step(self, x: np.ndarray, airspeed_mps: float, u: np.ndarray, dt_s: float, substeps: int = 1) -> None:
        """Advance x (float64, contiguous) in place by dt_s with `substeps` RK4 steps at fixed U.

        u: inputs (n_inputs) held over the step, or a float64 C-contiguous array (3 * substeps,
        n_inputs) of the inputs at the start, middle and end of every sub-step (a smoothly varying
        actuator keeps RK4's order). The hot path does no conversion: pass float64 arrays.
        """
        if airspeed_mps != self.airspeed_mps:
            self.set_airspeed(airspeed_mps)
        if u.ndim == 1:  # _held_inputs inline: one Python call less per step on this hot path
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
        """len(out) consecutive `step`s of dt_s at held inputs u (n_inputs), x copied into out[k] after each."""
        if airspeed_mps != self.airspeed_mps:
            self.set_airspeed(airspeed_mps)
        held = self._held_inputs(u, substeps)
        _rk4_record(x, held, dt_s, substeps, out.shape[0], self.ops, self.meta, self.index, self.work, out)

    def record_gust(self, x: np.ndarray, airspeed_mps: float, u: np.ndarray, gust_index: int, gust_ticks: np.ndarray,
                    fractions: np.ndarray, dt_s: float, substeps: int, every: int, out: np.ndarray) -> None:
        """len(gust_ticks) - 1 `step`s of dt_s at inputs u (nu) except column gust_index: w_g linearly
        interpolated between the tick values gust_ticks (m/s) at the sub-step points `fractions`
        (3 * substeps, in units of dt_s); x copied into out every `every` ticks."""
        if airspeed_mps != self.airspeed_mps:
            self.set_airspeed(airspeed_mps)
        held = self._held_inputs(0.0, substeps)  # scratch: filled per tick by the kernel
        _rk4_record_gust(x, np.ascontiguousarray(u, dtype=float), int(gust_index), gust_ticks, fractions, dt_s,
                         substeps, int(every), self.ops, self.meta, self.index, self.work, held, out)


def _decoupled_tail(model, rows: np.ndarray, cols: np.ndarray) -> tuple[int, int, int]:
    """(states, inputs, aerodynamic states) before the model's gust tail: the trailing inputs from
    `model.gust_input` on and the Kuessner states `model.gust_states`, when they are the last
    aerodynamic states and the rate matrix's pattern (rows, cols over z = [x, eta_tt, u]) couples them
    to nothing else. While the tail's states and inputs are zero its states stay exactly zero and every
    term it adds is an exact zero, so the kernel leaves it out (`_rk4`). Otherwise there is no tail:
    (n_states, n_inputs, n_aero_states)."""
    m, nu, na, n = model.n_states, model.n_inputs, model.n_aero_states, model.n_modes
    whole = (m, nu, na)
    states, first_input = np.asarray(model.gust_states, dtype=int), model.gust_input
    na_free = na - states.size
    if states.size == 0 or not np.array_equal(states, np.arange(na_free, na)) or not 0 <= first_input < nu:
        return whole
    in_tail = np.zeros(m + n + nu, dtype=bool)  # z entries of the tail: its states and its inputs
    in_tail[2 * n + na_free:m] = True
    in_tail[m + n + first_input:] = True
    if np.any((rows >= na_free) != in_tail[cols]):  # a tail row reads the rest, or another row the tail
        return whole
    return m - states.size, int(first_input), int(na_free)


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
