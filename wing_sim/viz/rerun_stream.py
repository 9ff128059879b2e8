"""Stream a wing run to rerun: plain data in (floats, numpy arrays, SI units), no ROS.

Used by the node (one `WingStream.log_state` per tick), by `wing-sim bag rrd` and by the offline
commands. What goes where (entity paths, the constants below):

- `/wing`: the deformed wing in 3D in frame wing_root (x forward, y root -> tip, z up; the frame of
  wing_sim_msgs_py): the elastic axis as LineStrips3D, the twisted planform as Mesh3D, the
  undeformed planform outline (static). True scale; `exaggeration` multiplies deflection and twist
  of the drawing only. At most `wing_rate_hz` frames per simulated second (default 30), buffered
  and sent with the scalars (one `send_columns` per entity and batch).
- `/tip/deflection_m`, `/tip/twist_rad`, `/modes/bending_m` (series bending_1..P),
  `/modes/torsion_rad` (torsion_1..Q), `/inputs/airspeed_mps`, `/inputs/flap_rad` (flap_1..F),
  `/loads/root_shear_n`, `/loads/root_bending_moment_nm`, `/loads/root_torsion_nm`,
  `/gust/velocity_mps` (the applied vertical gust velocity w_g), `/gust/turbulence_mps` (its
  turbulence part, the shaping filter's output), `/gust/kussner_mps` (the Kuessner gust states
  z_j, m/s, series kussner_1..J), `/diagnostics/<key>`: Scalars on the `sim_time` timeline (duration, seconds of simulated time).
  They are buffered and sent with `send_columns` every `scalar_flush_s` of simulated time, one
  entity per call so that no single tick pays for the whole batch.
- `/flutter/damping_ratio`, `/flutter/frequency_rad_s` (one series per branch): flutter sweeps on
  the `airspeed` timeline, a sequence whose index is the airspeed in mm/s (rerun timelines are
  integer sequences, durations or timestamps).

Sinks: `wing_sim.viz.sink` (`parse_sink`: off, save:PATH, connect[:URL], spawn, serve[:WEB[:GRPC]]).
"""
from __future__ import annotations

import collections
import logging
import math
import os
import subprocess
import threading
from collections.abc import Mapping, Sequence
from urllib.parse import quote

import numpy as np

from wing_sim.viz.geometry import WingGeometry, elastic_axis_points, planform_mesh
from wing_sim.viz.paths import (  # the entity paths, also importable from here as before
    AIRSPEED,
    AIRSPEED_TIMELINE,
    DIAGNOSTICS,
    FLAPS,
    FLUTTER_DAMPING,
    FLUTTER_FREQUENCY,
    GUST_KUSSNER,
    GUST_TURBULENCE,
    GUST_VELOCITY,
    MODES_BENDING,
    MODES_ETA,
    MODES_TORSION,
    ROOT_BENDING,
    ROOT_SHEAR,
    ROOT_TORSION,
    SIM_TIME,
    TIP_DEFLECTION,
    TIP_TWIST,
    WING,
    WING_AXIS,
    WING_SURFACE,
    WING_UNDEFORMED,
)
from wing_sim.viz.paths import __all__ as PATHS
from wing_sim.viz.process import finish_rrd, rerun_executable, start_server
from wing_sim.viz.sink import Sink, check_save_path, parse_sink

__all__ = [
    "Sink", "parse_sink", "WingGeometry", "elastic_axis_points", "planform_mesh", "WingStream",
    "open_sink", "save_flutter_sweep", "rerun_executable", "finish_rrd", "check_save_path", *PATHS,
]

# A `save:` sink is written with write_footer=False and gets its footer on close (finish_rrd), so the
# rerun SDK's warning that the stream "will not contain a manifest" does not apply to our files.
# Its Rust logger reads RUST_LOG once, when rerun is first imported (always after this module's
# import in wing_sim): only that one target is lowered to errors; every other warning still shows.
_FOOTER_WARNING_TARGET = "re_log_encoding::rrd::file_sink"


def _quiet_footer_warning(env=os.environ) -> None:
    """Add `re_log_encoding::rrd::file_sink=error` to RUST_LOG (default level warn) unless the user
    set that target already."""
    current = env.get("RUST_LOG", "")
    if _FOOTER_WARNING_TARGET not in current:
        env["RUST_LOG"] = ",".join(filter(None, [current or "warn", f"{_FOOTER_WARNING_TARGET}=error"]))


_quiet_footer_warning()

LIVE_SCALAR_RATE_HZ = 100.0   # open_sink's defaults for viewers (connect, spawn, serve): scalar rows
LIVE_SCALAR_FLUSH_S = 0.5     # per simulated second, and simulated seconds per sent batch
LIVE_WING_FLUSH_S = 0.1       # 3D wing frames to a viewer: a batch every 0.1 s keeps the motion live
# rerun 0.41's file sink, when it writes the RRD footer, keeps a manifest entry for every chunk in
# memory until the file is closed (1.2-1.9 kB per chunk of the 3D wing, 0.25 kB per scalar chunk;
# bench/results/rerun_sink_memory.md): a long recording grows the process without bound. Saved
# recordings are therefore written without the footer, and `finish_rrd` adds it when the stream is
# closed, in a child process. Files still get few, large chunks (scalars and logged rows every
# SAVE_FLUSH_S of simulated time): fewer chunks make that pass, and the viewer, faster.
SAVE_FLUSH_S = 5.0
# 3D wing frames of a saved recording go out every simulated second (30 frames): handing a batch of
# frames to rerun costs ~1 ms plus ~10 us per frame, so 150-frame batches held one tick for 2-3 ms.
SAVE_WING_FLUSH_S = 1.0
# A batch of 5000 scalar rows or 30 wing frames takes 0.25-2 ms to hand to rerun; sent on consecutive
# ticks they would add up to a stall of tens of ms at 1 kHz. One send per 10 ms of simulated time
# lets the node's schedule recover between them (a dozen batches drain in 0.12 s).
SEND_SPACING_S = 0.01


# ----------------------------------------------------------------------------- buffered scalar series

class _Series:
    """Scalars of one entity buffered for send_columns: times (s) and values (float or (width,)) in
    numpy arrays that double when full. Why arrays, not lists: a list of a batch's 5000 floats or
    small arrays is walked item by item by every garbage collection (0.2-9 ms idle collections in
    the 1 kHz node) and converted item by item by send (1-4 ms per send, inside a tick); from arrays
    a send takes 0.25-0.45 ms (bench/results/rerun_send_cost.md). After a send the arrays are new
    ones: rerun may still read the sent ones (arrow takes numpy memory without a copy)."""

    __slots__ = ("entity", "n", "_times", "_values")

    def __init__(self, entity: str):
        self.entity = entity
        self.n = 0
        self._times: np.ndarray | None = None
        self._values: np.ndarray | None = None

    def __len__(self) -> int:
        return self.n

    def add(self, t: float, value) -> None:
        n = self.n
        if self._times is None or n == self._times.size:
            self._grow(value)
        self._times[n] = t
        self._values[n] = value
        self.n = n + 1

    def _grow(self, value) -> None:
        """Room for twice as many rows (at least 1024), the rows so far copied."""
        n, old_t, old_v = self.n, self._times, self._values
        capacity = max(1024, 2 * n)
        self._times = np.empty(capacity)
        self._values = np.empty((capacity, *np.shape(value)))
        if n:
            self._times[:n], self._values[:n] = old_t[:n], old_v[:n]

    def send(self, rec, timeline: str = SIM_TIME) -> None:
        if not self.n:
            return
        import rerun as rr

        n, times, values = self.n, self._times, self._values
        self.n, self._times, self._values = 0, None, None
        rec.send_columns(self.entity, indexes=[rr.TimeColumn(timeline, duration=times[:n])],
                         columns=rr.Scalars.columns(scalars=values[:n]))


SURFACE_ALBEDO = (90, 150, 230, 255)
AXIS_COLOR = (230, 80, 30)


class _Frames:
    """3D wing frames buffered for send_columns (one call per entity per batch instead of two log
    calls per frame): times (s); per frame the surface vertices (2N, 3) and triangles (2(N-1), 3),
    the elastic-axis points (N, 3) and line radius (m)."""

    __slots__ = ("times", "vertices", "triangles", "axes", "radii")
    entity = WING

    def __init__(self):
        self.times: list[float] = []
        self.vertices: list[np.ndarray] = []
        self.triangles: list[np.ndarray] = []
        self.axes: list[np.ndarray] = []
        self.radii: list[float] = []

    def __len__(self) -> int:
        return len(self.times)

    def add(self, t: float, vertices, triangles, axis, radius: float) -> None:
        self.times.append(t)
        self.vertices.append(vertices)
        self.triangles.append(triangles)
        self.axes.append(axis)
        self.radii.append(radius)

    def send(self, rec, timeline: str = SIM_TIME) -> None:
        if not self.times:
            return
        import rerun as rr

        n = len(self.times)
        index = [rr.TimeColumn(timeline, duration=np.asarray(self.times))]
        vertices = rr.Mesh3D.columns(vertex_positions=np.concatenate(self.vertices))
        triangles = rr.Mesh3D.columns(triangle_indices=np.concatenate(self.triangles))
        surface = [*vertices.partition([len(v) for v in self.vertices]),
                   *triangles.partition([len(f) for f in self.triangles]),
                   *rr.Mesh3D.columns(albedo_factor=np.tile(SURFACE_ALBEDO, (n, 1)).astype(np.uint8))]
        # strips as one (n, N, 3) array: the same arrow column as a list of n (N, 3) arrays, which
        # rerun converts strip by strip (150 frames: 4.3 ms against 0.25 ms)
        axis = [*rr.LineStrips3D.columns(strips=np.stack(self.axes)).partition(np.ones(n, dtype=int)),
                *rr.LineStrips3D.columns(radii=np.asarray(self.radii, dtype=np.float32),
                                         colors=np.tile(AXIS_COLOR, (n, 1)).astype(np.uint8))]
        self.__init__()
        rec.send_columns(WING_SURFACE, indexes=index, columns=surface)
        rec.send_columns(WING_AXIS, indexes=index, columns=axis)


# ----------------------------------------------------------------------------- the stream

class WingStream:
    """A rerun recording of one wing run (see the module docstring for the entities).

    sink: a spec for parse_sink or a Sink; `off` makes every call a no-op.
    geometry: WingGeometry for the 3D wing (None: no 3D wing from eta; `log_shape` still draws one).
    n_bending: P, to split eta into bending/torsion series when there is no geometry.
    wing_rate_hz: 3D wing frames per simulated second; scalar_rate_hz: most log_state scalar rows
    per simulated second (None: every call); scalar_flush_s: simulated seconds of scalars buffered
    before they are sent; wing_flush_s: the same for 3D wing frames (None: scalar_flush_s);
    exaggeration: drawing scale of deflection and twist.
    save: the file is written without the RRD footer, so that memory stays flat however long the
    run; `close` adds it (finish_rrd) unless footer is False, and keeps the result in `finished`.
    """

    def __init__(self, sink="off", geometry: WingGeometry | None = None, *, n_bending: int | None = None,
                 application_id: str = "wing_sim", recording_id: str | None = None,
                 wing_rate_hz: float = 30.0, scalar_rate_hz: float | None = None, scalar_flush_s: float = 0.1,
                 wing_flush_s: float | None = None,
                 exaggeration: float = 1.0, blueprint=None, server_memory_limit: str = "1GiB", footer: bool = True):
        self.sink = parse_sink(sink)
        if not wing_rate_hz > 0:
            raise ValueError(f"wing_rate_hz must be > 0, got {wing_rate_hz}")
        if scalar_rate_hz is not None and not scalar_rate_hz > 0:
            raise ValueError(f"scalar_rate_hz must be > 0 or None, got {scalar_rate_hz}")
        if not scalar_flush_s >= 0:
            raise ValueError(f"scalar_flush_s must be >= 0 s, got {scalar_flush_s}")
        if wing_flush_s is not None and not wing_flush_s >= 0:
            raise ValueError(f"wing_flush_s must be >= 0 s or None, got {wing_flush_s}")
        if not (math.isfinite(exaggeration) and exaggeration > 0):
            raise ValueError(f"exaggeration must be finite and > 0, got {exaggeration}")
        self.geometry = geometry
        self.n_bending = geometry.n_bending if geometry is not None else n_bending
        self.exaggeration = float(exaggeration)
        self.wing_period_s = 1.0 / float(wing_rate_hz)
        self.scalar_period_s = 0.0 if scalar_rate_hz is None else 1.0 / float(scalar_rate_hz)
        self._next_scalar_t = -math.inf
        self.scalar_flush_s = float(scalar_flush_s)
        self.wing_flush_s = self.scalar_flush_s if wing_flush_s is None else float(wing_flush_s)
        self.viewer_url: str | None = None
        # planform used by log_shape when there is no geometry (None: 3 % of the span)
        self.semi_chord_m: float | None = geometry.semi_chord_m if geometry is not None else None
        self.elastic_axis_a: float = geometry.elastic_axis_a if geometry is not None else 0.0
        self._server: subprocess.Popen | None = None
        self._series: dict[str, _Series] = {}
        self._frames = _Frames()
        self._pending: collections.deque = collections.deque()
        self._next_wing_t = -math.inf
        self._last_flush_t = -math.inf
        self._next_send_t = -math.inf
        self._last_tick_t = -math.inf
        self._rec = None
        self._footer = bool(footer)
        self.finished: dict | None = None   # finish_rrd's report (or {"error": ...}) after close
        self._finisher: threading.Thread | None = None
        if self.sink.kind == "off":
            return
        import rerun as rr

        if blueprint is None:
            from wing_sim.viz.blueprint import wing_blueprint

            span = float(np.ptp(geometry.span_m)) if geometry is not None else 16.0
            blueprint = wing_blueprint(split_modes=self.n_bending is not None, semi_span_m=span or 1.0)
        kind = self.sink.kind
        batcher = rr.ChunkBatcherConfig(flush_tick=SAVE_FLUSH_S) if kind == "save" else None
        rec = rr.RecordingStream(application_id, recording_id=recording_id, batcher_config=batcher)
        if kind == "save":
            check_save_path(self.sink.path)
            rec.save(self.sink.path, default_blueprint=blueprint, write_footer=False)
        elif kind == "connect":
            rec.connect_grpc(self.sink.url, default_blueprint=blueprint)
        elif kind == "spawn":
            rec.spawn(default_blueprint=blueprint, executable_path=rerun_executable())
        elif kind == "serve":
            self._server = start_server(self.sink.web_port, self.sink.grpc_port, server_memory_limit)
            grpc_url = f"rerun+http://127.0.0.1:{self.sink.grpc_port}/proxy"
            rec.connect_grpc(grpc_url, default_blueprint=blueprint)
            self.viewer_url = f"http://127.0.0.1:{self.sink.web_port}/?url={quote(grpc_url, safe='')}"
        self._rec = rec
        rec.log(WING, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if geometry is not None:
            self._log_undeformed(geometry)

    # -- state
    @property
    def enabled(self) -> bool:
        return self._rec is not None

    @property
    def recording(self):
        """The rerun.RecordingStream (None when the sink is off)."""
        return self._rec

    def __enter__(self) -> WingStream:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- per tick
    def log_state(self, t_s: float, tip_deflection_m: float, tip_twist_rad: float, eta=None, *,
                  airspeed_mps: float | None = None, flap_rad=None, root_shear_n: float | None = None,
                  root_bending_moment_nm: float | None = None, root_torsion_nm: float | None = None,
                  gust_mps: float | None = None, turbulence_mps: float | None = None, kussner_mps=None) -> None:
        """One tick at simulated time t_s (s): tip deflection (m) and twist (rad); modal amplitudes
        eta = [q (m), p (rad)]; inputs (m/s, rad); root loads (N, N m); the vertical gust velocity w_g,
        its turbulence part and the Kuessner gust states z_j (m/s). Draws the 3D wing when
        wing_rate_hz allows it and a geometry is set. Cheap: values are buffered (few microseconds)."""
        if self._rec is None:
            return
        t = float(t_s)
        if self.geometry is not None and eta is not None and self._due(t, "_next_wing_t", self.wing_period_s):
            v, phi = self.geometry.deformed(eta)
            self._log_shape(t, self.geometry, v, phi)
        if self.scalar_period_s and not self._due(t, "_next_scalar_t", self.scalar_period_s):
            self._tick(t)
            return
        self._add(TIP_DEFLECTION, t, tip_deflection_m)
        self._add(TIP_TWIST, t, tip_twist_rad)
        if eta is not None:
            eta = np.asarray(eta, dtype=float)
            p = self.n_bending
            if p is None:
                self._add(MODES_ETA, t, eta, names=("eta", eta.size))
            else:
                self._add(MODES_BENDING, t, eta[:p], names=("bending", p))
                if eta.size > p:
                    self._add(MODES_TORSION, t, eta[p:], names=("torsion", eta.size - p))
        if airspeed_mps is not None:
            self._add(AIRSPEED, t, airspeed_mps)
        if flap_rad is not None:
            flaps = np.asarray(flap_rad, dtype=float).ravel()
            if flaps.size:
                self._add(FLAPS, t, flaps, names=("flap", flaps.size))
        if root_shear_n is not None:
            self._add(ROOT_SHEAR, t, root_shear_n)
        if root_bending_moment_nm is not None:
            self._add(ROOT_BENDING, t, root_bending_moment_nm)
        if root_torsion_nm is not None:
            self._add(ROOT_TORSION, t, root_torsion_nm)
        if gust_mps is not None:
            self._add(GUST_VELOCITY, t, gust_mps)
        if turbulence_mps is not None:
            self._add(GUST_TURBULENCE, t, turbulence_mps)
        if kussner_mps is not None:
            z = np.asarray(kussner_mps, dtype=float).ravel()
            if z.size:
                self._add(GUST_KUSSNER, t, z, names=("kussner", z.size))
        self._tick(t)

    def log_sim_state(self, state, gust_mps: float | None = None, turbulence_mps: float | None = None,
                      kussner_index=None) -> None:
        """log_state from a snapshot with the fields of wing_sim.dynamics.simulator.SimState (time_s,
        tip_deflection_m, tip_twist_rad, eta, airspeed_mps, flap_rad, root_shear_n,
        root_bending_moment_nm, root_torsion_nm, x_a), with the gust velocity and its turbulence part
        (m/s) and the Kuessner states x_a[kussner_index] (`AeroelasticModel.gust_states`) when given."""
        self.log_state(state.time_s, state.tip_deflection_m, state.tip_twist_rad, state.eta,
                       airspeed_mps=state.airspeed_mps, flap_rad=state.flap_rad, root_shear_n=state.root_shear_n,
                       root_bending_moment_nm=state.root_bending_moment_nm, root_torsion_nm=state.root_torsion_nm,
                       gust_mps=gust_mps, turbulence_mps=turbulence_mps,
                       kussner_mps=None if kussner_index is None else state.x_a[kussner_index])

    def log_history(self, history, kussner_index=None) -> None:
        """Every sample of an offline run (`wing_sim.dynamics.runs.TimeHistory`): tip, modal amplitudes,
        airspeed, flaps, root bending moment and, when recorded, the gust velocity, its turbulence part
        and the Kuessner states x_a[kussner_index] (`AeroelasticModel.gust_states`)."""
        h = history
        optional = {name: getattr(h, name) for name in ("root_bending_moment_nm", "gust_mps", "turbulence_mps")}
        kussner = None if kussner_index is None or h.gust_mps is None else h.x_a[:, kussner_index]
        for i, t in enumerate(h.time_s):
            self.log_state(t, h.tip_deflection_m[i], h.tip_twist_rad[i], h.eta[i], airspeed_mps=h.airspeed_mps[i],
                           flap_rad=h.flap_rad[i], kussner_mps=None if kussner is None else kussner[i],
                           **{k: None if v is None else float(v[i]) for k, v in optional.items()})

    def log_shape(self, t_s: float, span_m, v_m, phi_rad=None) -> None:
        """Draw the deformed wing from sampled deflection v(s) (m) and twist phi(s) (rad; zero if
        None) at span stations span_m (m), e.g. from a recorded ~/wing_shape marker. Not decimated."""
        if self._rec is None:
            return
        s = np.asarray(span_m, dtype=float)
        v = np.asarray(v_m, dtype=float)
        phi = np.zeros_like(s) if phi_rad is None else np.asarray(phi_rad, dtype=float)
        if self.geometry is not None:
            b, a = self.geometry.semi_chord_m, self.geometry.elastic_axis_a
        else:
            b = self.semi_chord_m if self.semi_chord_m is not None else 0.03 * float(np.ptp(s) or 1.0)
            a = self.elastic_axis_a
        geom = WingGeometry(s, b, a, np.zeros((s.size, 1)), np.zeros((s.size, 1)))
        self._log_shape(float(t_s), geom, v, phi)
        self._tick(float(t_s))

    def log_series(self, entity: str, t_s, values, names: Sequence[str] | None = None) -> None:
        """A whole recorded time series at once: times t_s (s, on sim_time) and values (n,) or (n, width)
        at `entity` (one send_columns call); `names` labels the columns of a (n, width) series."""
        if self._rec is None:
            return
        import rerun as rr

        values = np.asarray(values, dtype=float)
        if names is not None:
            self._rec.log(entity, rr.SeriesLines(names=list(names)), static=True)
        self._rec.send_columns(entity, indexes=[rr.TimeColumn(SIM_TIME, duration=np.asarray(t_s, dtype=float))],
                               columns=rr.Scalars.columns(scalars=values))

    def log_diagnostics(self, t_s: float, values: Mapping[str, object]) -> None:
        """Numeric diagnostic values (floats, ints, bools, or strings that parse as numbers) as
        Scalars under /diagnostics/<key>; other values are skipped."""
        if self._rec is None:
            return
        t = float(t_s)
        for key, value in values.items():
            number = _number(value)
            if number is not None:
                self._add(f"{DIAGNOSTICS}/{_entity_part(key)}", t, number)
        self._tick(t)

    def log_flutter_sweep(self, airspeed_mps, damping_ratio, frequency_rad_s,
                          branch_labels: Sequence[str] = ()) -> None:
        """Damping ratio (-) and frequency (rad/s) of each branch, arrays (n_speeds, n_branches),
        against airspeed_mps (n_speeds,) on the `airspeed` timeline (sequence index in mm/s)."""
        if self._rec is None:
            return
        import rerun as rr

        u = np.asarray(airspeed_mps, dtype=float).ravel()
        g = np.asarray(damping_ratio, dtype=float).reshape(u.size, -1)
        w = np.asarray(frequency_rad_s, dtype=float).reshape(u.size, -1)
        labels = list(branch_labels) or [f"branch_{j + 1}" for j in range(g.shape[1])]
        if len(labels) != g.shape[1] or w.shape != g.shape:
            raise ValueError(f"flutter sweep: damping {g.shape}, frequency {w.shape} and {len(labels)} labels disagree")
        index = [rr.TimeColumn(AIRSPEED_TIMELINE, sequence=np.round(u * 1000.0).astype(np.int64))]
        for entity, values in ((FLUTTER_DAMPING, g), (FLUTTER_FREQUENCY, w)):
            self._rec.log(entity, rr.SeriesLines(names=labels), static=True)
            self._rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=values))

    def flush(self) -> None:
        """Send every buffered scalar now and flush the rerun sink."""
        if self._rec is None:
            return
        self._pending.clear()
        for series in (*self._series.values(), self._frames):
            series.send(self._rec)
        self._rec.flush()

    def close(self, wait: bool = True) -> None:
        """Flush, end the recording (the .rrd is complete afterwards: a saved file gets its footer,
        see finish_rrd; a failure to add it is logged and kept in `finished`), stop a served viewer.

        wait=False adds the footer from a background thread (about 0.1 s per recorded minute), so a
        real-time caller is not held up; `finished` is set when it is done (`wait_finished`)."""
        if self._rec is not None:
            self.flush()
            self._rec.disconnect()
            self._rec = None
            if self.sink.kind == "save" and self._footer:
                if wait:
                    self._finish()
                else:
                    self._finisher = threading.Thread(target=self._finish, name="rrd-footer", daemon=True)
                    self._finisher.start()
        if self._server is not None:
            self._server.terminate()
            try:
                self._server.wait(5)
            except subprocess.TimeoutExpired:
                self._server.kill()
            self._server = None

    def wait_finished(self, timeout_s: float | None = None) -> dict | None:
        """Wait for a background footer pass (close(wait=False)); returns `finished`."""
        if self._finisher is not None:
            self._finisher.join(timeout_s)
        return self.finished

    # -- internals
    def _finish(self) -> None:
        try:
            self.finished = finish_rrd(self.sink.path)
        except (RuntimeError, OSError, ValueError) as exc:
            self.finished = {"error": str(exc)}
            logging.getLogger(__name__).warning("%s (the recording is complete, without footer)", exc)

    def _add(self, entity: str, t: float, value, names: tuple[str, int] | None = None) -> None:
        series = self._series.get(entity)
        if series is None:
            series = self._series[entity] = _Series(entity)
            if names is not None:
                import rerun as rr

                prefix, count = names
                self._rec.log(entity, rr.SeriesLines(names=[f"{prefix}_{k}" for k in range(1, count + 1)]),
                              static=True)
        series.add(t, value)

    def _due(self, t: float, attr: str, period: float) -> bool:
        """True when a decimated sample is due: samples on a grid of `period` (so the mean rate is
        1/period whatever the tick rate), restarted when time jumps back (reset) or skips ahead."""
        due = getattr(self, attr)
        if due <= t < due + period:
            setattr(self, attr, due + period)
            return True
        if t >= due or t < due - 2 * period:
            setattr(self, attr, t + period)
            return True
        return False

    def _tick(self, t: float) -> None:
        """Schedule a flush of every series each scalar_flush_s; send one series at a time, at most
        one per SEND_SPACING_S of simulated time, so that a real-time caller catches up in between."""
        back, self._last_tick_t = t < self._last_tick_t, t          # time went back: a reset
        if t - self._last_flush_t >= self.scalar_flush_s or back:
            self._last_flush_t = t
            self._pending.extend(s for s in (*self._series.values(), self._frames) if len(s) and s not in self._pending)
        frames = self._frames
        if frames.times and (t - frames.times[0] >= self.wing_flush_s or back) and frames not in self._pending:
            self._pending.append(frames)
        if back:
            self._next_send_t = t
        if self._pending and t >= self._next_send_t:
            self._next_send_t = t + SEND_SPACING_S
            self._pending.popleft().send(self._rec)

    def _log_shape(self, t: float, geometry: WingGeometry, v, phi) -> None:
        """Buffer one 3D frame; sent with the scalars (_tick)."""
        k = self.exaggeration
        verts, tris = planform_mesh(geometry, v, phi, k)
        radius = 0.004 * float(geometry.span_m[-1] - geometry.span_m[0]) + 0.005
        self._frames.add(t, verts, tris, elastic_axis_points(geometry.span_m, v, k), radius)

    def _log_undeformed(self, geometry: WingGeometry) -> None:
        import rerun as rr

        s = np.asarray(geometry.span_m, dtype=float)
        b, a = geometry.semi_chord_m, geometry.elastic_axis_a
        le, te = b * (1.0 + a), -b * (1.0 - a)
        outline = np.array([[le, s[0], 0.0], [le, s[-1], 0.0], [te, s[-1], 0.0], [te, s[0], 0.0], [le, s[0], 0.0]])
        self._rec.log(WING_UNDEFORMED, rr.LineStrips3D([outline, elastic_axis_points(s, np.zeros_like(s))],
                                                       colors=(150, 150, 150)), static=True)


def open_sink(spec, *, wing=None, n_bending: int | None = None, n_torsion: int | None = None,
              **options) -> WingStream | None:
    """A WingStream for a run of `wing` (a wing_sim.wing.Wing or TypicalSection; None: draw only
    what log_shape is given) with P = n_bending, Q = n_torsion modes; None when the sink is off.
    `options` go to WingStream (wing_rate_hz, exaggeration, recording_id, ...). A live viewer
    (connect, spawn, serve) gets scalars at LIVE_SCALAR_RATE_HZ per simulated second unless
    scalar_rate_hz says otherwise, in batches of LIVE_SCALAR_FLUSH_S (a web viewer on a small
    machine ingests far less than 1 kHz x 12 series in real time); save keeps every tick."""
    sink = parse_sink(spec)
    if sink.kind == "off":
        return None
    if sink.kind in ("connect", "spawn", "serve"):
        options.setdefault("scalar_rate_hz", LIVE_SCALAR_RATE_HZ)
        options.setdefault("scalar_flush_s", LIVE_SCALAR_FLUSH_S)
        options.setdefault("wing_flush_s", LIVE_WING_FLUSH_S)
    elif sink.kind == "save":
        options.setdefault("scalar_flush_s", SAVE_FLUSH_S)
        options.setdefault("wing_flush_s", SAVE_WING_FLUSH_S)
    geometry = None
    if wing is not None and n_bending is not None and n_torsion is not None:
        geometry = WingGeometry.from_model(wing, n_bending, n_torsion)
    stream = WingStream(sink, geometry, n_bending=n_bending, **options)
    if geometry is None and wing is not None:
        stream.semi_chord_m, stream.elastic_axis_a = float(wing.semi_chord_m), float(wing.elastic_axis_a)
    return stream


def _number(value) -> float | None:
    if isinstance(value, (bool, np.bool_)):
        return float(value)
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("true", "false"):
            return 1.0 if text == "true" else 0.0
        try:
            return float(text)
        except ValueError:
            return None
    return None


def _entity_part(key: str) -> str:
    """A diagnostic key as one entity-path part (spaces and slashes become underscores)."""
    return "".join(ch if ch.isalnum() or ch in "_-." else "_" for ch in str(key)) or "_"


def save_flutter_sweep(sink, airspeed_mps, damping_ratio, frequency_rad_s, branch_labels: Sequence[str] = (),
                       application_id: str = "wing_sim_flutter") -> None:
    """Write a flutter sweep (see WingStream.log_flutter_sweep) to a sink with the V-g/V-omega layout."""
    from wing_sim.viz.blueprint import flutter_blueprint

    with WingStream(sink, application_id=application_id, blueprint=flutter_blueprint()) as stream:
        stream.log_flutter_sweep(airspeed_mps, damping_ratio, frequency_rad_s, branch_labels)
