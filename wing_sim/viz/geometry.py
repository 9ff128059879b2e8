"""Geometry of the drawn wing: the elastic axis and the twisted planform from modal amplitudes (SI).

The shapes are the model's own cantilever modes (`wing_sim.structure.beam_modes`); frame wing_root
(x forward, y root -> tip, z up). Plain numpy, used by the rerun stream and the bag tools.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wing_sim.structure.beam_modes import bending_shapes, torsion_shapes

__all__ = ["WingGeometry", "elastic_axis_points", "planform_mesh"]


@dataclass(frozen=True)
class WingGeometry:
    """What drawing the wing needs (SI): span stations (N,) m; semichord b m; elastic axis a
    (semichords aft of mid-chord); bending shapes (N, P) and torsion shapes (N, Q) at the stations,
    so that v(s) = bending_shapes @ q (m, up) and phi(s) = torsion_shapes @ p (rad, nose up)."""

    span_m: np.ndarray
    semi_chord_m: float
    elastic_axis_a: float
    bending_shapes: np.ndarray
    torsion_shapes: np.ndarray

    def __post_init__(self):
        n = np.asarray(self.span_m).size
        if n < 2:
            raise ValueError(f"span_m: need at least 2 stations, got {n}")
        if not self.semi_chord_m > 0:
            raise ValueError(f"semi_chord_m must be > 0, got {self.semi_chord_m}")
        for name in ("bending_shapes", "torsion_shapes"):
            shape = np.shape(getattr(self, name))
            if len(shape) != 2 or shape[0] != n:
                raise ValueError(f"{name} must be ({n}, modes), got {shape}")

    @property
    def n_bending(self) -> int:
        return self.bending_shapes.shape[1]

    @property
    def n_torsion(self) -> int:
        return self.torsion_shapes.shape[1]

    @classmethod
    def cantilever(cls, semi_span_m: float, semi_chord_m: float, elastic_axis_a: float,
                   n_bending: int, n_torsion: int, n_stations: int = 41) -> WingGeometry:
        """Uniform clamped-free wing with the model's beam mode shapes (wing_sim.structure.beam_modes)."""
        if not semi_span_m > 0:
            raise ValueError(f"semi_span_m must be > 0, got {semi_span_m}")
        s = np.linspace(0.0, float(semi_span_m), int(n_stations))
        return cls(s, float(semi_chord_m), float(elastic_axis_a),
                   bending_shapes(s, semi_span_m, n_bending), torsion_shapes(s, semi_span_m, n_torsion))

    @classmethod
    def from_model(cls, wing, n_bending: int = 1, n_torsion: int = 1, n_stations: int = 41) -> WingGeometry:
        """From a wing_sim.wing.Wing (cantilever) or TypicalSection (a rigid unit-width section
        with eta = [h, theta])."""
        if hasattr(wing, "semi_span_m"):
            return cls.cantilever(wing.semi_span_m, wing.semi_chord_m, wing.elastic_axis_a,
                                  n_bending, n_torsion, n_stations)
        ones = np.ones((2, 1))
        return cls(np.array([0.0, 1.0]), float(wing.semi_chord_m), float(wing.elastic_axis_a), ones, ones)

    def deformed(self, eta) -> tuple[np.ndarray, np.ndarray]:
        """(v (N,) m, phi (N,) rad) of generalized coordinates eta = [q (P), p (Q)]."""
        eta = np.asarray(eta, dtype=float)
        p = self.n_bending
        if eta.size != p + self.n_torsion:
            raise ValueError(f"eta must have {p + self.n_torsion} entries (P={p}, Q={self.n_torsion}), got {eta.size}")
        return self.bending_shapes @ eta[:p], self.torsion_shapes @ eta[p:]


def elastic_axis_points(span_m, v_m, exaggeration: float = 1.0) -> np.ndarray:
    """(N, 3) points (0, s, k v) of the deformed elastic axis in wing_root, m."""
    s = np.asarray(span_m, dtype=float)
    return np.column_stack([np.zeros_like(s), s, exaggeration * np.asarray(v_m, dtype=float)])


def planform_mesh(geometry: WingGeometry, v_m, phi_rad, exaggeration: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Twisted planform surface: vertices (2N, 3) (leading edges then trailing edges) and triangles
    (2(N-1), 3). A chord point x (m, forward of the elastic axis; LE at b(1+a), TE at -b(1-a)) of
    station s goes to (x cos(k phi), s, k v + x sin(k phi)) (nose-up phi lifts the leading edge)."""
    s = np.asarray(geometry.span_m, dtype=float)
    n = s.size
    b, a = geometry.semi_chord_m, geometry.elastic_axis_a
    v = exaggeration * np.asarray(v_m, dtype=float)
    phi = exaggeration * np.asarray(phi_rad, dtype=float)
    c, sn = np.cos(phi), np.sin(phi)
    verts = np.empty((2 * n, 3))
    for row, x in ((slice(0, n), b * (1.0 + a)), (slice(n, 2 * n), -b * (1.0 - a))):
        verts[row, 0] = x * c
        verts[row, 1] = s
        verts[row, 2] = v + x * sn
    i = np.arange(n - 1)
    tris = np.concatenate([np.column_stack([i, i + 1, i + n]), np.column_stack([i + 1, i + n + 1, i + n])])
    return verts, tris.astype(np.uint32)
