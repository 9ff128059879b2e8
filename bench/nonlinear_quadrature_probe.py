"""Issue 13's question: do the nonlinear beam forces cost fewer flops evaluated at ~20 quadrature points
and projected back than contracting the packed modal tensors? A probe of the stiffness part only, hale
P = Q = 8: the tensor contraction as the kernel does it (contiguous blocks of nl_q and x_mixed) against
curvatures at G Gauss points on [0, L]; accuracy against the tensors (which integrate on the basis's own
composite Gauss stations) and numba CPU time per evaluation (least of 7 batches). Run under the heavy
lock: .venv/bin/python bench/nonlinear_quadrature_probe.py
"""
import gc
import os
import time

import numpy as np
from numba import njit

os.sched_setaffinity(0, {max(os.sched_getaffinity(0))})
from wing_sim.dynamics.kernel import _pack_nonlinear  # noqa: E402
from wing_sim.structure.beam_modes import bending_shapes, torsion_shapes  # noqa: E402
from wing_sim.structure.modal_basis import wing_basis  # noqa: E402
from wing_sim.structure.nonlinear import NonlinearBeam  # noqa: E402
from wing_sim.wing import load_wing  # noqa: E402

FM = {"reassoc", "contract", "nsz", "arcp"}
wing = load_wing("hale")
P = Q = 8
basis = wing_basis(wing, P, Q)
nl = NonlinearBeam(wing, basis, stiffness=True, inertia=False)
print("basis stations", basis.s_m.size, "EI flap/chord, GJ const?", np.ptp(np.atleast_1d(wing.ei_flap_n_m2)))
L = basis.length_m
rng = np.random.default_rng(1)
def tensor_forces(q, p):  # NonlinearBeam.forces with qd = 0
    return nl.forces(np.concatenate([q, p]), np.zeros(P + Q))
def quad_setup(G):
    x, w = np.polynomial.legendre.leggauss(G)
    s = 0.5 * L * (x + 1)
    w = 0.5 * L * w
    d1, d2 = bending_shapes(s, L, P, 1), bending_shapes(s, L, P, 2)
    th = torsion_shapes(s, L, Q, 0)
    return (np.ascontiguousarray(d1), np.ascontiguousarray(d2), np.ascontiguousarray(th),
            w * wing.ei_flap_n_m2, w * (wing.ei_chord_n_m2 - wing.ei_flap_n_m2))
def quad_forces_np(q, p, setup):
    d1, d2, th, wd33, wdd = setup
    v1, v2, ph = d1 @ q, d2 @ q, th @ p
    fq = d1.T @ (wd33 * v1 * v2 * v2) + d2.T @ (wd33 * v1 * v1 * v2 + wdd * ph * ph * v2)
    fp = th.T @ (wdd * ph * v2 * v2)
    return np.concatenate([fq, fp])
scale = None
for G in (10, 16, 20, 24, 32, 40, 48, 64, 96):
    st = quad_setup(G)
    err = 0
    for _ in range(20):
        q = rng.normal(size=P) * 0.5 / np.arange(1, P + 1) ** 2
        p = rng.normal(size=Q) * 0.05 / np.arange(1, Q + 1)
        a, b = tensor_forces(q, p), quad_forces_np(q, p, st)
        err = max(err, np.abs(a - b).max() / np.abs(a).max())
    print(f"G={G:3d}: max relative difference to the tensors {err:.2e}")

@njit(fastmath=FM)
def by_quad(x, d1, d2, th, wd33, wdd, out, t1, t2, t3):
    G, P, Q = d1.shape[0], d1.shape[1], th.shape[1]
    for g in range(G):
        a = 0.0
        b = 0.0
        c = 0.0
        for i in range(P):
            a += d1[g, i] * x[i]
            b += d2[g, i] * x[i]
        for k in range(Q):
            c += th[g, k] * x[P + k]
        t1[g] = wd33[g] * a * b * b
        t2[g] = wd33[g] * a * a * b + wdd[g] * c * c * b
        t3[g] = wdd[g] * c * b * b
    for j in range(P):
        s = 0.0
        for g in range(G):
            s += d1[g, j] * t1[g] + d2[g, j] * t2[g]
        out[j] = s
    for k in range(Q):
        s = 0.0
        for g in range(G):
            s += th[g, k] * t3[g]
        out[P + k] = s

@njit(fastmath=FM)
def by_tensor(x, nlq, xm, pp_, pq_, out, vec, kq):  # the kernel's stiffness part (q q and p p columns of nl_q, x_mixed)
    P = int(np.sqrt(nlq.shape[0]))
    npp = pp_.shape[0]
    npq = pq_.shape[0]
    Q = int(np.sqrt(xm.shape[0]))
    for c in range(npp):
        vec[c] = x[pp_[c, 0]] * x[pp_[c, 1]]
    for c in range(npq):
        vec[npp + c] = x[P + pq_[c, 0]] * x[P + pq_[c, 1]]
    for r in range(P * P):
        s = 0.0
        for c in range(npp + npq):
            s += nlq[r, c] * vec[c]
        kq[r] = s
    for j in range(P):
        s = 0.0
        for i in range(P):
            s += kq[j * P + i] * x[i]
        out[j] = s
    for a in range(Q):
        s = 0.0
        for b in range(Q):
            t = 0.0
            for c in range(npp):
                t += xm[a * Q + b, c] * vec[c]
            s += t * x[P + b]
        out[P + a] = s

nlq, xm, tc, pp_, pq_, _, _ = _pack_nonlinear(nl, P, Q)
x = np.concatenate([rng.normal(size=P) * 0.1, rng.normal(size=Q) * 0.01])
out1, out2 = np.zeros(P + Q), np.zeros(P + Q)
nlq = np.ascontiguousarray(nlq[:, len(pp_):])
by_tensor(x, nlq, xm, pp_, pq_, out1, np.zeros(200), np.zeros(P * P))
print("tensor vs NonlinearBeam.forces:", np.abs(out1 - tensor_forces(x[:P], x[P:])).max() / np.abs(out1).max())
def per(fn, n=20000, b=7):
    best = 1e9
    for _ in range(b):
        gc.disable()
        c0 = time.thread_time()
        for _ in range(n):
            fn()
        c1 = time.thread_time()
        gc.enable()
        best = min(best, (c1 - c0) / n)
    return best * 1e6
vec, kq = np.zeros(200), np.zeros(P * P)
triv = njit(lambda x: None)
triv(x)
t0 = per(lambda: triv(x))
tt = per(lambda: by_tensor(x, nlq, xm, pp_, pq_, out1, vec, kq))
print(f"numba call overhead {t0:.3f} us; tensor stiffness forces {tt:.3f} us (incl. overhead)")
for G in (20, 32, 48, 64):
    st = quad_setup(G)
    t = [np.zeros(G) for _ in range(3)]
    by_quad(x, *st, out2, *t)
    tq = per(lambda: by_quad(x, *st, out2, *t))
    print(f"G={G}: quadrature stiffness forces {tq:.3f} us (incl. overhead), rel diff {np.abs(out2 - out1).max() / np.abs(out1).max():.1e}")
