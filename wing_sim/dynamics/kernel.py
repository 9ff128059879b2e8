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

The gust lift (`aero.gust`: the Kuessner states and w_g, the last states and input) is a decoupled
tail: a sub-step whose tail states and inputs are all zero leaves it out, with the same loops and
shorter trip counts, so a run without a gust costs what it did before the gust input existed.
Operands, index lists and scratch live in three flat buffers read in place at the offsets of one
layout table (`_layout`); no views, no allocation in the hot path, every offset index unsigned so
that the loops vectorise. Compilation is cached on disk (numba cache=True).
"""
from __future__ import annotations

import numpy as np
from numba import njit
from numba import uint64 as _u  # unsigned indices: no negative-index wraparound, so loops vectorise

from wing_sim.aero.base import airspeed_polynomial

__all__ = ["FastRHS"]

# Reassociation lets LLVM vectorise the dot-product reductions (several times faster); no
# 'nnan'/'ninf', so a non-finite state still propagates and is caught by the caller.
_FASTMATH = {"reassoc", "contract", "nsz", "arcp"}


# meta: the sizes and the layout of the flat buffers (`_layout`), read by index in compiled code
(_P, _Q, _NA, _NU, _NPP, _NPQ, _INERTIA, _STIFFNESS, _NNZ, _MF, _NUF, _NAF,  # sizes; free part (_decoupled_tail)
 _O_FU, _O_MASS_LIN, _O_RATE, _O_MINV, _O_NLQ, _O_XMIXED, _O_TCROSS,  # operands in ops (F at 0)
 _I_PAIRS_Q, _I_PTR, _I_COLS,  # index: pairs_p at 0
 _W_FORCE, _W_KQ, _W_VEC, _W_Z, _W_K1, _W_K2, _W_K3, _W_K4, _W_TMP) = range(31)  # work: the mass at 0
_META_SIZE = 31


@njit(cache=True, fastmath=_FASTMATH)
def _cholesky_solve(w, a, b, x, n):
    """Solve A x = b for SPD A (n x n at w[a:], row-major; overwritten by its Cholesky factor), b at w[b:],
    x into w[x:]. Every index is cast to unsigned (_u): numba then skips its negative-index fix-up, which
    would keep LLVM from vectorising the loops over offset indices."""
    for j in range(n):
        s = w[_u(a + j * n + j)]
        for k in range(j):
            s -= w[_u(a + j * n + k)] * w[_u(a + j * n + k)]
        d = np.sqrt(s)
        w[_u(a + j * n + j)] = d
        for i in range(j + 1, n):
            s = w[_u(a + i * n + j)]
            for k in range(j):
                s -= w[_u(a + i * n + k)] * w[_u(a + j * n + k)]
            w[_u(a + i * n + j)] = s / d
    for i in range(n):
        s = w[_u(b + i)]
        for k in range(i):
            s -= w[_u(a + i * n + k)] * w[_u(x + k)]
        w[_u(x + i)] = s / w[_u(a + i * n + i)]
    for i in range(n - 1, -1, -1):
        s = w[_u(x + i)]
        for k in range(i + 1, n):
            s -= w[_u(a + k * n + i)] * w[_u(x + k)]
        w[_u(x + i)] = s / w[_u(a + i * n + i)]


@njit(cache=True)
def _input(inputs, row, j):
    """Input j at RK4 input point `row`: inputs (3 * substeps, nu) sampled, or (nu,) held."""
    if inputs.ndim == 1:  # resolved when compiling: one specialisation per layout
        return inputs[j]
    return inputs[row, j]


@njit(cache=True, fastmath=_FASTMATH)
def _rhs(xb, xo, inputs, row, tail, ops, meta, index, w, out):
    """w[out:out + m] = x_t for the state x = xb[xo:xo + m] = [eta, eta_t, x_a] and the inputs at `row`
    (`_input`); every operand is read in place from the flat buffers (layout: `_layout`).

    ops holds F = [Kq - K0 | Cq - C0 | E] (n x m) acting on x, Fu (n x nu) on u, M0 - Mq, the
    aerodynamic state rates as one sparse (CSR) product of [A B0 B1 B2 Bu] reordered to act on
    z = [x, eta_tt, u] (values here, row pointers and columns in index), the mass inverse (used
    without nonlinear inertia), and the nonlinear tensors acting on symmetric pair products packed as
    i <= k (pairs_p, pairs_q in index): nl_q (P^2, 2 Pp + Qp) maps [q_t q_t, q q, p p] to the q-row
    coefficients, x_mixed (Q^2, Pp) maps q q to the p-row ones, t_cross (P^2, Pp) maps q q to the mass.

    tail=False leaves the decoupled tail (`_decoupled_tail`) out: its states and inputs are zero, its
    terms exact zeros, and out's tail entries are not written. The tail's terms are summed after the
    rest's, so that both give the same numbers.
    """
    P, Q, na, nu = meta[_P], meta[_Q], meta[_NA], meta[_NU]
    n = P + Q
    m = 2 * n + na
    mf, nuf = meta[_MF], meta[_NUF]
    me, nue, nae = (m, nu, na) if tail else (mf, nuf, meta[_NAF])
    force, fu = meta[_W_FORCE], meta[_O_FU]
    for i in range(n):
        s = 0.0
        r = i * m
        for j in range(mf):
            s += ops[_u(r + j)] * xb[_u(xo + j)]
        for j in range(mf, me):
            s += ops[_u(r + j)] * xb[_u(xo + j)]
        r = fu + i * nu
        for j in range(nuf):
            s += ops[_u(r + j)] * _input(inputs, row, j)
        for j in range(nuf, nue):
            s += ops[_u(r + j)] * _input(inputs, row, j)
        w[_u(force + i)] = s
    inertia, stiffness = meta[_INERTIA] != 0, meta[_STIFFNESS] != 0
    npp, vec = meta[_NPP], meta[_W_VEC]
    if inertia or stiffness:
        npq, iq, kq = meta[_NPQ], meta[_I_PAIRS_Q], meta[_W_KQ]
        for c in range(npp):
            i, k = index[_u(2 * c)], index[_u(2 * c + 1)]
            w[_u(vec + c)] = xb[_u(xo + n + i)] * xb[_u(xo + n + k)]
            w[_u(vec + npp + c)] = xb[_u(xo + i)] * xb[_u(xo + k)]
        for c in range(npq):
            w[_u(vec + 2 * npp + c)] = xb[_u(xo + P + index[_u(iq + 2 * c)])] * xb[_u(xo + P + index[_u(iq + 2 * c + 1)])]
        nv = 2 * npp + npq
        o = meta[_O_NLQ]
        for r in range(P * P):
            s = 0.0
            for c in range(nv):
                s += ops[_u(o + r * nv + c)] * w[_u(vec + c)]
            w[_u(kq + r)] = s
        for j in range(P):
            s = 0.0
            for i in range(P):
                s += w[_u(kq + j * P + i)] * xb[_u(xo + i)]
            w[_u(force + j)] -= s
        if stiffness:
            o = meta[_O_XMIXED]
            for a in range(Q):
                s = 0.0
                for b in range(Q):
                    t = 0.0
                    for c in range(npp):
                        t += ops[_u(o + (a * Q + b) * npp + c)] * w[_u(vec + npp + c)]
                    s += t * xb[_u(xo + P + b)]
                w[_u(force + P + a)] -= s
    acc = out + n
    if inertia:  # the mass M0 - Mq + M_nl(q) at w[0:n * n], factorised in place
        o = meta[_O_MASS_LIN]
        for i in range(n * n):
            w[i] = ops[_u(o + i)]
        o = meta[_O_TCROSS]
        for j in range(P):
            for l in range(j, P):
                s = 0.0
                for c in range(npp):
                    s += ops[_u(o + (j * P + l) * npp + c)] * w[_u(vec + npp + c)]
                w[_u(j * n + l)] += s
                if l != j:
                    w[_u(l * n + j)] += s
        _cholesky_solve(w, 0, force, acc, n)
    else:
        o = meta[_O_MINV]
        for i in range(n):
            s = 0.0
            for j in range(n):
                s += ops[_u(o + i * n + j)] * w[_u(force + j)]
            w[_u(acc + i)] = s
    z = meta[_W_Z]  # z's layout is that of the whole state
    for i in range(n):
        w[_u(out + i)] = xb[_u(xo + n + i)]
        w[_u(z + m + i)] = w[_u(acc + i)]
    for i in range(me):
        w[_u(z + i)] = xb[_u(xo + i)]
    for i in range(nue):
        w[_u(z + m + n + i)] = _input(inputs, row, i)
    ptr, cols, rate = meta[_I_PTR], meta[_I_COLS], meta[_O_RATE]
    for i in range(nae):
        s = 0.0
        for k in range(index[_u(ptr + i)], index[_u(ptr + i + 1)]):
            s += ops[_u(rate + k)] * w[_u(z + index[_u(cols + k)])]
        w[_u(out + 2 * n + i)] = s


@njit(cache=True)
def _tail_active(x, inputs, row, meta):
    """Whether the decoupled tail (`_decoupled_tail`) is on over one RK4 sub-step: any of its states in x,
    or of its inputs at the sub-step's three input points row, row + 1, row + 2, non-zero."""
    for i in range(meta[_MF], x.shape[0]):
        if x[i] != 0.0:
            return True
    for r in range(row, row + 3):
        for j in range(meta[_NUF], meta[_NU]):
            if _input(inputs, r, j) != 0.0:
                return True
    return False


@njit(cache=True)
def _inputs_fit(x, inputs, substeps, meta):
    """x has n_states entries and inputs is (nu,) or (3 * substeps, nu)."""
    m = 2 * (meta[_P] + meta[_Q]) + meta[_NA]
    if x.shape[0] != m or inputs.shape[inputs.ndim - 1] != meta[_NU]:
        return False
    return inputs.ndim == 1 or inputs.shape[0] == 3 * substeps


@njit(cache=True)
def _rk4(x, inputs, dt, substeps, ops, meta, index, work):
    """Advance x in place by `substeps` classical RK4 steps of dt / substeps (flat operands, `_rhs`).

    inputs (3 * substeps, nu): the inputs u at the start, middle and end of each sub-step, or (nu,)
    held. A sub-step whose tail states and inputs are all zero leaves the tail out (its states stay
    exactly zero). Returns False, changing nothing, when x or inputs has the wrong shape.
    """
    if not _inputs_fit(x, inputs, substeps, meta):
        return False
    k1, k2, k3, k4, tmp = meta[_W_K1], meta[_W_K2], meta[_W_K3], meta[_W_K4], meta[_W_TMP]
    h = dt / substeps
    w = work
    for step in range(substeps):
        row = 3 * step
        tail = _tail_active(x, inputs, row, meta)
        m = x.shape[0] if tail else meta[_MF]
        _rhs(x, 0, inputs, row, tail, ops, meta, index, w, k1)
        for i in range(m):
            w[_u(tmp + i)] = x[i] + 0.5 * h * w[_u(k1 + i)]
        _rhs(w, tmp, inputs, row + 1, tail, ops, meta, index, w, k2)
        for i in range(m):
            w[_u(tmp + i)] = x[i] + 0.5 * h * w[_u(k2 + i)]
        _rhs(w, tmp, inputs, row + 1, tail, ops, meta, index, w, k3)
        for i in range(m):
            w[_u(tmp + i)] = x[i] + h * w[_u(k3 + i)]
        _rhs(w, tmp, inputs, row + 2, tail, ops, meta, index, w, k4)
        for i in range(m):
            x[i] += h / 6.0 * (w[_u(k1 + i)] + 2.0 * w[_u(k2 + i)] + 2.0 * w[_u(k3 + i)] + w[_u(k4 + i)])
    return True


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
    """out = x_t: one right-hand-side evaluation (the tail included) through the flat operands."""
    k1 = meta[_W_K1]
    _rhs(x, 0, u, 0, True, ops, meta, index, work, k1)
    for i in range(x.shape[0]):
        out[i] = work[k1 + i]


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
    zero); damping=False: no structural damping. All operands live in one flat float64 buffer, the
    index lists in one int64 buffer and the scratch vectors in a third, read in place at the offsets
    in `meta` (`_layout`): a compiled call takes a handful of arguments (numba's dispatch costs
    ~0.06 us per array) and makes no views (~20 ns each).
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
        self.index = np.concatenate([pairs_p.ravel(), pairs_q.ravel(), ptr, cols]).astype(np.int64)
        linear = self._poly[0].size
        self.ops = np.concatenate([np.zeros(linear + n * n), nl_q.ravel(), x_mixed.ravel(), t_cross.ravel()])
        self._linear = self.ops[:linear]
        self._mass_lin = self.ops[n * m + n * nu:n * m + n * nu + n * n].reshape(n, n)
        self._minv = self.ops[linear:linear + n * n].reshape(n, n)
        self.meta, ops_size, index_size, work_size = _layout(P, Q, na, nu, len(pairs_p), len(pairs_q), inertia,
                                                             stiffness, len(rows), self.free)
        assert (self.ops.size, self.index.size) == (ops_size, index_size)
        self.work = np.zeros(work_size)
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
        if x.shape != (self.n_states,):
            raise ValueError(f"x: expected ({self.n_states},), got {x.shape}")
        out = np.empty(self.n_states) if out is None else out
        _derivative(x, u, self.ops, self.meta, self.index, self.work, out)
        return out

    def _held_inputs(self, u, substeps: int) -> np.ndarray:
        held = self._held.get(substeps)
        if held is None:
            held = self._held[substeps] = np.zeros((3 * substeps, self.n_inputs))
        held[:] = u
        return held

    def _shape_error(self, x: np.ndarray, u: np.ndarray, substeps: int) -> ValueError:
        if np.shape(x) != (self.n_states,):
            return ValueError(f"x: expected ({self.n_states},), got {np.shape(x)}")
        return ValueError(f"u: expected ({self.n_inputs},) or ({3 * substeps}, {self.n_inputs}), got {np.shape(u)}")

    def step(self, x: np.ndarray, airspeed_mps: float, u: np.ndarray, dt_s: float, substeps: int = 1) -> None:
        """Advance x (float64, contiguous) in place by dt_s with `substeps` RK4 steps at fixed U.

        u: inputs (n_inputs) held over the step, or a float64 C-contiguous array (3 * substeps,
        n_inputs) of the inputs at the start, middle and end of every sub-step (a smoothly varying
        actuator keeps RK4's order). The hot path does no conversion: pass float64 arrays (the
        compiled step checks the shapes).
        """
        if airspeed_mps != self.airspeed_mps:
            self.set_airspeed(airspeed_mps)
        if not _rk4(x, u, dt_s, substeps, self.ops, self.meta, self.index, self.work):
            raise self._shape_error(x, u, substeps)

    def record(self, x: np.ndarray, airspeed_mps: float, u: np.ndarray, dt_s: float, substeps: int,
               out: np.ndarray) -> None:
        """len(out) consecutive `step`s of dt_s at held inputs u (n_inputs), x copied into out[k] after each."""
        if airspeed_mps != self.airspeed_mps:
            self.set_airspeed(airspeed_mps)
        u = np.ascontiguousarray(u, dtype=float)
        if u.shape != (self.n_inputs,) or np.shape(x) != (self.n_states,):
            raise self._shape_error(x, u, substeps)
        _rk4_record(x, u, dt_s, substeps, out.shape[0], self.ops, self.meta, self.index, self.work, out)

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


def _layout(P: int, Q: int, na: int, nu: int, npp: int, npq: int, inertia: bool, stiffness: bool, nnz: int,
            free: tuple[int, int, int]) -> tuple[np.ndarray, int, int, int]:
    """(meta, sizes of ops, index, work): the sizes, and where each operand, index list and scratch vector starts in
    the flat buffers ops, index and work, in the order of the _P.._W_TMP constants."""
    n, nv = P + Q, 2 * npp + npq
    m = 2 * n + na

    def starts(first: int, sizes: list[int]) -> tuple[list[int], int]:
        out, o = [], first
        for size in sizes:
            out.append(o)
            o += size
        return out, o

    # ops: F (n, m) | Fu (n, nu) | M0 - Mq (n, n) | rate values | mass inverse | nl_q | x_mixed | t_cross
    o_ops, ops_size = starts(n * m, [n * nu, n * n, nnz, n * n, P * P * nv, Q * Q * npp, P * P * npp])
    o_index, index_size = starts(2 * npp, [2 * npq, na + 1, nnz])  # pairs_p | pairs_q | CSR row pointers | columns
    o_work, size = starts(n * n, [n, P * P, nv, m + n + nu, m, m, m, m, m])  # mass | force kq vec z k1-k4 tmp
    meta = [P, Q, na, nu, npp, npq, int(inertia), int(stiffness), nnz, *free, *o_ops, *o_index, *o_work]
    assert len(meta) == _META_SIZE
    return np.array(meta, dtype=np.int64), ops_size, index_size, size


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
