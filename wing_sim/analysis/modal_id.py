"""Modal identification from free responses: the matrix pencil method (no ROS).

Hua & Sarkar (1990), "Matrix pencil method for estimating parameters of exponentially damped /
undamped sinusoids in noise", IEEE Trans. ASSP 38(5): a sampled free response
y_k = sum_i R_i z_i^k (+ noise), z_i = exp(s_i dt), is fitted by
1. the Hankel matrix Y (rows y_k .. y_{k+L}) of every channel, stacked (a multi-channel response
   shares its poles),
2. its SVD truncated to the model order M (singular values above `rel_tol` of the largest),
3. the poles z_i = eigenvalues of pinv(V1) V2, with V1, V2 the right singular vectors without their
   last / first row,
4. the residues R_i by least squares on the Vandermonde matrix of the poles.
s_i = log(z_i) / dt gives the damped frequency omega_d = Im s (rad/s), the natural frequency
omega_n = |s| (rad/s) and the damping ratio zeta = -Re s / |s| (negative: growing).

Chosen over the operational-modal-analysis packages (pyOMA2, KOMA: stochastic subspace
identification of ambient responses, with their own plotting and data-frame stacks) because the
flight-flutter-test windows here are short free decays after a known kick, the case the matrix
pencil is made for; it is a few lines of numpy linear algebra, tested against signals of known
damping (test/test_modal_id.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Mode", "matrix_pencil"]


@dataclass(frozen=True)
class Mode:
    """One identified mode: damped frequency (rad/s, >= 0), damping ratio (-), natural frequency
    (rad/s), amplitude (largest |residue| over the channels, times 2 for a conjugate pair: the
    starting amplitude of the real oscillation, in the signal's unit)."""

    frequency_rad_s: float
    damping_ratio: float
    natural_frequency_rad_s: float
    amplitude: float


def matrix_pencil(y, dt_s: float, max_order: int = 12, rel_tol: float = 1e-3,
                  pencil_fraction: float = 1.0 / 3.0) -> list[Mode]:
    """Modes of the free response `y` ((N,) or (N, channels), sampled every dt_s s), sorted by
    damped frequency; complex-conjugate poles are reported once (frequency >= 0).

    max_order: the most poles kept (a real oscillation takes two); rel_tol: singular values below
    rel_tol times the largest are noise; pencil_fraction: pencil parameter L = fraction * N
    (Hua & Sarkar: N/3 .. N/2 is least sensitive to noise).
    """
    data = np.asarray(y, dtype=float)
    if data.ndim == 1:
        data = data[:, None]
    n = data.shape[0]
    if n < 8:
        raise ValueError(f"matrix_pencil: need at least 8 samples, got {n}")
    if not dt_s > 0:
        raise ValueError(f"dt_s must be > 0 s, got {dt_s}")
    pencil = max(2, min(n - 2, int(round(pencil_fraction * n))))
    rows = n - pencil
    hankel = np.vstack([np.lib.stride_tricks.sliding_window_view(data[:, c], pencil + 1)[:rows]
                        for c in range(data.shape[1])])
    _, sv, vh = np.linalg.svd(hankel, full_matrices=False)
    if sv[0] == 0.0:
        return []
    order = int(min(max_order, np.count_nonzero(sv > rel_tol * sv[0])))
    if order < 1:
        return []
    v = vh[:order].conj().T                                   # (L+1, M)
    z = np.linalg.eigvals(np.linalg.pinv(v[:-1]) @ v[1:])
    z = z[np.abs(z) > 1e-12]
    vander = z[None, :] ** np.arange(n)[:, None]              # (N, M)
    residues, *_ = np.linalg.lstsq(vander, data.astype(complex), rcond=None)
    s = np.log(z) / dt_s
    modes = []
    for k in range(z.size):
        if s[k].imag < -1e-9:       # the conjugate of a pole reported with frequency >= 0
            continue
        pair = 2.0 if s[k].imag > 1e-9 else 1.0
        wn = float(abs(s[k]))
        modes.append(Mode(float(s[k].imag), float(-s[k].real / wn) if wn > 0 else 0.0, wn,
                          pair * float(np.max(np.abs(residues[k])))))
    return sorted(modes, key=lambda m: m.frequency_rad_s)
