"""rerun streaming: sink parsing, the drawn wing geometry against hand-computed points, and
recordings read back with rerun's own tools (`rerun rrd verify`, rerun.chunk.RrdReader); the
served viewer is bound to 127.0.0.1 and answers over HTTP; `connect` reaches a running server."""
from __future__ import annotations

import math
import os
import signal
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from wing_sim.viz import paths
from wing_sim.viz import rerun_stream as rs

os.environ.setdefault("CI", "1")


# ----------------------------------------------------------------------------- sinks

@pytest.mark.parametrize("spec, expected", [
    ("off", rs.Sink("off")),
    (None, rs.Sink("off")),
    ("save:/tmp/a:b.rrd", rs.Sink("save", path="/tmp/a:b.rrd")),
    ("connect", rs.Sink("connect", url="rerun+http://127.0.0.1:9876/proxy")),
    ("connect:9000", rs.Sink("connect", url="rerun+http://127.0.0.1:9000/proxy")),
    ("connect:rerun+http://10.0.0.2:9876/proxy", rs.Sink("connect", url="rerun+http://10.0.0.2:9876/proxy")),
    ("spawn", rs.Sink("spawn")),
    ("serve", rs.Sink("serve", web_port=9090, grpc_port=9876)),
    ("serve:8080", rs.Sink("serve", web_port=8080, grpc_port=9876)),
    ("serve:8080:7000", rs.Sink("serve", web_port=8080, grpc_port=7000)),
])
def test_parse_sink(spec, expected):
    assert rs.parse_sink(spec) == expected


@pytest.mark.parametrize("spec, message", [
    ("save", "save needs a path"),
    ("save:", "save needs a path"),
    ("connect:http://x", "must start with rerun\\+http://"),
    ("serve:0", "port number"),
    ("serve:80:80", "must differ"),
    ("serve:1:2:3", "at most"),
    ("spawn:x", "takes no argument"),
    ("file:x.rrd", "unknown sink 'file:x.rrd'"),
])
def test_parse_sink_errors_name_the_problem(spec, message):
    with pytest.raises(ValueError, match="rerun: .*" + message):
        rs.parse_sink(spec)


# ----------------------------------------------------------------------------- geometry

def test_cantilever_shapes_at_the_tip_are_the_classical_values():
    """Clamped-free bending shapes end at |Phi_k(L)| = 2, torsion at Theta_j(L) = (-1)^(j+1); both
    vanish at the root (the classical normalisation, independent of this code)."""
    g = rs.WingGeometry.cantilever(16.0, 0.5, -0.2, 3, 2, n_stations=21)
    assert np.allclose(np.abs(g.bending_shapes[-1]), 2.0, atol=1e-9)
    assert np.allclose(g.torsion_shapes[-1], [1.0, -1.0], atol=1e-12)
    assert np.allclose(g.bending_shapes[0], 0.0, atol=1e-12) and np.allclose(g.torsion_shapes[0], 0.0)
    v, phi = g.deformed([0.1, 0.0, 0.0, 0.02, 0.0])
    assert v[-1] == pytest.approx(0.2, abs=1e-9) and phi[-1] == pytest.approx(0.02, abs=1e-12)
    with pytest.raises(ValueError, match="eta must have 5 entries"):
        g.deformed([0.1, 0.2])


def test_planform_mesh_points_by_hand():
    """b = 0.5 m, a = -0.2: LE 0.4 m ahead of the elastic axis, TE 0.6 m behind. With v = 1 m and a
    nose-up twist of 30 deg at a station, LE = (0.4 cos30, s, 1 + 0.4 sin30), TE = (-0.6 cos30, s,
    1 - 0.6 sin30); chord length 1 m is kept; exaggeration 2 doubles v and the angle."""
    s = np.array([0.0, 8.0])
    g = rs.WingGeometry(s, 0.5, -0.2, np.zeros((2, 1)), np.zeros((2, 1)))
    phi = math.radians(30.0)
    verts, tris = rs.planform_mesh(g, np.array([0.0, 1.0]), np.array([0.0, phi]))
    le_tip, te_tip = verts[1], verts[3]
    assert np.allclose(le_tip, [0.4 * math.cos(phi), 8.0, 1.0 + 0.4 * math.sin(phi)])
    assert np.allclose(te_tip, [-0.6 * math.cos(phi), 8.0, 1.0 - 0.6 * math.sin(phi)])
    assert np.allclose(verts[0], [0.4, 0.0, 0.0]) and np.allclose(verts[2], [-0.6, 0.0, 0.0])
    assert np.linalg.norm(le_tip - te_tip) == pytest.approx(1.0)
    assert tris.tolist() == [[0, 1, 2], [1, 3, 2]]
    verts2, _ = rs.planform_mesh(g, np.array([0.0, 1.0]), np.array([0.0, phi]), exaggeration=2.0)
    assert np.allclose(verts2[1], [0.4 * math.cos(2 * phi), 8.0, 2.0 + 0.4 * math.sin(2 * phi)])
    assert np.allclose(rs.elastic_axis_points(s, [0.0, 1.0], 3.0), [[0, 0, 0], [0, 8, 3]])


def test_bad_stream_options_are_refused():
    with pytest.raises(ValueError, match="exaggeration"):
        rs.WingStream("off", exaggeration=0.0)
    with pytest.raises(ValueError, match="wing_rate_hz"):
        rs.WingStream("off", wing_rate_hz=0.0)
    with pytest.raises(ValueError, match="bending_shapes must be"):
        rs.WingGeometry(np.arange(3.0), 0.5, 0.0, np.zeros((2, 1)), np.zeros((3, 1)))


def test_off_sink_logs_nothing():
    stream = rs.WingStream("off", rs.WingGeometry.cantilever(16.0, 0.5, 0.0, 2, 2))
    assert not stream.enabled and stream.recording is None
    stream.log_state(0.0, 1.0, 2.0, np.zeros(4), airspeed_mps=3.0)
    stream.close()
    assert rs.open_sink("off") is None


# ----------------------------------------------------------------------------- recordings read back

def _scalars(path: Path, entity: str, timeline: str = "sim_time"):
    import rerun.chunk as rc

    times, values = [], []
    for chunk in rc.RrdReader(str(path)).stream().to_chunks():
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        if "Scalars:scalars" in batch.schema.names:
            col = batch.column(timeline).to_numpy()
            times.append(col.astype("int64") * (1e-9 if timeline == "sim_time" else 1))
            values.extend(batch.column("Scalars:scalars").to_pylist())
    t = np.concatenate(times)
    order = np.argsort(t, kind="stable")
    return t[order], np.array(values, dtype=float)[order]


def _rows(path: Path, entity: str) -> int:
    import rerun.chunk as rc

    return sum(c.num_rows for c in rc.RrdReader(str(path)).stream().to_chunks() if c.entity_path == entity)


def _verify(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([rs.rerun_executable(), "rrd", "verify", str(path)], capture_output=True, text=True,
                          timeout=60, env={**os.environ, "CI": "1"})


def test_saved_run_reads_back_equal(tmp_path):
    """2 s at 1 kHz: every scalar equals what was logged at its sim_time; modal amplitudes split into
    P bending and Q torsion series; 3D frames at 30 per simulated second; diagnostics parsed."""
    geometry = rs.WingGeometry.cantilever(16.0, 0.5, 0.0, 3, 2)
    path = tmp_path / "run.rrd"
    n = 2000
    t = np.arange(n) * 1e-3
    tip = np.column_stack([0.2 * np.sin(7 * t), 0.03 * np.cos(7 * t)])
    etas = np.column_stack([np.sin((k + 1) * t) for k in range(5)])
    with rs.WingStream(f"save:{path}", geometry, recording_id="test-run") as stream:
        for i in range(n):
            stream.log_state(t[i], tip[i, 0], tip[i, 1], etas[i], airspeed_mps=20.0 + t[i], flap_rad=[0.1, -0.1],
                             root_shear_n=1.0 * i, root_bending_moment_nm=2.0 * i, root_torsion_nm=-1.0 * i)
            if i % 100 == 0:
                stream.log_diagnostics(t[i], {"real_time_factor": "0.99", "model_valid": "true", "error": "",
                                              "overruns": i // 100})
    assert _verify(path).returncode == 0
    times, defl = _scalars(path, rs.TIP_DEFLECTION)
    assert np.allclose(times, t, rtol=0, atol=1e-9)   # sim_time is stored in integer ns
    assert np.array_equal(defl[:, 0], tip[:, 0])
    assert np.array_equal(_scalars(path, rs.TIP_TWIST)[1][:, 0], tip[:, 1])
    bending, torsion = _scalars(path, rs.MODES_BENDING)[1], _scalars(path, rs.MODES_TORSION)[1]
    assert np.array_equal(bending, etas[:, :3]) and np.array_equal(torsion, etas[:, 3:])
    assert np.array_equal(_scalars(path, rs.FLAPS)[1], np.tile([0.1, -0.1], (n, 1)))
    assert np.array_equal(_scalars(path, rs.ROOT_TORSION)[1][:, 0], -np.arange(n, dtype=float))
    _, rtf = _scalars(path, rs.DIAGNOSTICS + "/real_time_factor")
    assert rtf[:, 0].tolist() == [0.99] * 20
    assert _scalars(path, rs.DIAGNOSTICS + "/overruns")[1][:, 0].tolist() == list(range(20))
    assert _rows(path, rs.DIAGNOSTICS + "/error") == 0          # not numeric: not logged
    frames = _rows(path, rs.WING_SURFACE)
    assert frames == _rows(path, rs.WING_AXIS) and abs(frames - 2.0 * 30) <= 1


def _verify_data(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([rs.rerun_executable(), "rrd", "verify", "--check-footers", "false", str(path)],
                          capture_output=True, text=True, timeout=60, env={**os.environ, "CI": "1"})


def test_saved_file_has_no_footer_while_logging_and_gets_it_at_close(tmp_path):
    """rerun's file sink keeps a manifest entry per chunk in memory while it builds the footer, so
    the stream writes none while logging (the file already verifies without it) and close() adds
    it: afterwards `rerun rrd verify` (footers checked) accepts the file, which holds exactly the
    3000 tip samples logged (also the chunks of a flush in the middle) and no temporary file remains."""
    path = tmp_path / "run.rrd"
    n = 3000
    stream = rs.open_sink(f"save:{path}", wing=None, n_bending=2)
    for i in range(n):
        stream.log_state(1e-3 * i, 1e-3 * i, 0.0, [0.1, 0.2, 0.3])
        if i == n // 2:
            stream.flush()
    stream.flush()
    missing = _verify(path)          # `rerun rrd verify` checks footers by default
    assert missing.returncode != 0 and "footer" in (missing.stdout + missing.stderr).lower()
    assert _verify_data(path).returncode == 0
    stream.close()
    assert _verify(path).returncode == 0
    assert set(stream.finished) == {"seconds", "peak_rss_mb", "bytes"}
    assert stream.finished["bytes"] == path.stat().st_size and 0 < stream.finished["peak_rss_mb"] < 1000
    times, values = _scalars(path, rs.TIP_DEFLECTION)
    assert times.size == n and np.array_equal(values[:, 0], 1e-3 * np.arange(n))
    assert [p.name for p in tmp_path.iterdir()] == ["run.rrd"]


def test_3d_frames_sent_in_batches_read_back_equal(tmp_path):
    """The wing's frames go out as columns, a batch per flush: every frame holds the vertices,
    triangles and axis points planform_mesh/elastic_axis_points give for the eta logged at its
    sim_time, with the surface colour and a line radius of 0.004 span + 5 mm."""
    import rerun.chunk as rc

    g = rs.WingGeometry.cantilever(16.0, 0.5, -0.2, 2, 1, n_stations=11)
    path = tmp_path / "frames.rrd"
    eta = lambda i: np.array([1e-3 * i, -2e-4 * i, 5e-4 * i])
    with rs.WingStream(f"save:{path}", g, scalar_flush_s=0.25) as stream:
        for i in range(1000):
            stream.log_state(1e-3 * i, 0.0, 0.0, eta(i))
    surface, axis = {}, {}
    for chunk in rc.RrdReader(str(path)).stream().to_chunks():
        if chunk.entity_path not in (rs.WING_SURFACE, rs.WING_AXIS):
            continue
        batch = chunk.to_record_batch()
        ticks = np.round(batch.column("sim_time").to_numpy().astype("int64") * 1e-6).astype(int)   # ns -> ms = tick
        rows = batch.to_pylist()
        for tick, row in zip(ticks, rows):
            (surface if chunk.entity_path == rs.WING_SURFACE else axis)[int(tick)] = row
    assert sorted(surface) == sorted(axis) and len(surface) == 30
    for tick, row in surface.items():
        v, phi = g.deformed(eta(tick))
        verts, tris = rs.planform_mesh(g, v, phi)
        assert np.allclose(row["Mesh3D:vertex_positions"], verts, rtol=0, atol=1e-6)   # stored as float32
        assert np.array_equal(row["Mesh3D:triangle_indices"], tris)
        assert row["Mesh3D:albedo_factor"] == [int.from_bytes(bytes(rs.SURFACE_ALBEDO), "big")]
        strip = axis[tick]
        assert np.allclose(strip["LineStrips3D:strips"][0], rs.elastic_axis_points(g.span_m, v), rtol=0, atol=1e-6)
        assert strip["LineStrips3D:radii"][0] == pytest.approx(0.004 * 16.0 + 0.005)


def test_buffers_drain_after_time_goes_back_and_live_frames_go_out_every_wing_flush(tmp_path):
    """A reset restarts simulated time at 0 in the same recording: what was buffered before it is
    sent within a few ticks instead of waiting until time passes the old flush instant; and 3D frames
    are sent every wing_flush_s (0.1 s for live viewers) while the scalars wait for scalar_flush_s."""
    g = rs.WingGeometry.cantilever(16.0, 0.5, 0.0, 2, 1, n_stations=11)
    path = tmp_path / "reset.rrd"
    with rs.WingStream(f"save:{path}", g, scalar_flush_s=5.0, wing_flush_s=0.1) as stream:
        for i in range(3000):                          # 3 s: no scalar flush due yet (first flush at t = 0)
            stream.log_state(1e-3 * i, 1e-3 * i, 0.0, [0.0, 0.0, 0.0])
            if i == 1000:
                assert len(stream._frames.times) <= 4  # ~3 frames per 0.1 s batch at 30 Hz
        before = len(stream._series[rs.TIP_DEFLECTION])
        assert before > 2000                           # the scalars are still buffered at 3 s
        for i in range(200):                           # reset: time from 0 again
            stream.log_state(1e-3 * i, 0.0, 0.0, [0.0, 0.0, 0.0])
        assert len(stream._series[rs.TIP_DEFLECTION]) < 200   # the 3 s before the reset went out
    times, _ = _scalars(path, rs.TIP_DEFLECTION)
    assert times.size == 3200


def _walked_by_collector(roots) -> int:
    """References a garbage collection follows from the buffers `roots` (their referents, and those
    of the gc-tracked data containers among them, each counted once; classes are not followed)."""
    import gc

    seen, todo, walked = set(), list(roots), 0
    while todo:
        obj = todo.pop()
        if id(obj) in seen or not gc.is_tracked(obj) or isinstance(obj, type):
            continue
        seen.add(id(obj))
        referents = gc.get_referents(obj)
        walked += len(referents)
        todo.extend(referents)
    return walked


def test_buffered_ticks_give_the_collector_nothing_to_walk_and_read_back_equal(tmp_path):
    """Between sends a saved stream holds seconds of ticks (5 s, 14 series, in the node); they are
    kept in numpy arrays, so a garbage collection follows a few references per series however many
    ticks wait (lists of floats and small arrays made it follow one per tick and value: idle
    collections of up to 9 ms in the 1 kHz node). Multi-column series read back row for row."""
    g = rs.WingGeometry.cantilever(16.0, 0.5, 0.0, 2, 1, n_stations=11)
    path = tmp_path / "buffers.rrd"
    eta = lambda i: np.array([1e-3 * i, -2e-4 * i, 5e-4 * i])
    with rs.WingStream(f"save:{path}", g, scalar_flush_s=5.0) as stream:
        for i in range(3000):
            stream.log_state(1e-3 * i, 1e-3 * i, 0.0, eta(i), airspeed_mps=30.0, flap_rad=[0.01 * i])
        buffered = [stream._series[e] for e in (rs.TIP_DEFLECTION, rs.MODES_BENDING, rs.MODES_TORSION, rs.FLAPS)]
        assert min(len(s) for s in buffered) > 2900      # the first flush is at t = 0; the next at 5 s
        assert _walked_by_collector(list(stream._series.values())) < 100
    times, bending = _scalars(path, rs.MODES_BENDING)
    _, torsion = _scalars(path, rs.MODES_TORSION)
    _, flaps = _scalars(path, rs.FLAPS)
    ticks = np.arange(3000)
    assert np.array_equal(np.round(times * 1e3).astype(int), ticks)
    assert np.array_equal(bending, np.stack([eta(i)[:2] for i in ticks]))
    assert np.array_equal(torsion[:, 0], eta(ticks)[2]) and np.array_equal(flaps[:, 0], 0.01 * ticks)


def test_finish_rrd_failure_leaves_the_file_as_it_was(tmp_path):
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"not an rrd file" * 100)
    with pytest.raises(RuntimeError, match="adding the footer to .*bad.rrd failed"):
        rs.finish_rrd(bad)
    assert bad.read_bytes() == b"not an rrd file" * 100
    assert [p.name for p in tmp_path.iterdir()] == ["bad.rrd"]
    with pytest.raises(ValueError, match="path .* is not a file"):
        rs.finish_rrd(tmp_path / "absent.rrd")


def test_sim_state_snapshot_and_flutter_sweep(tmp_path):
    """log_sim_state takes a SimState-like snapshot; a flutter sweep goes on the `airspeed`
    timeline with the airspeed in mm/s as its index."""
    from types import SimpleNamespace

    path = tmp_path / "state.rrd"
    with rs.open_sink(f"save:{path}", n_bending=1) as stream:
        for i in range(10):
            stream.log_sim_state(SimpleNamespace(time_s=0.01 * i, tip_deflection_m=0.5 * i, tip_twist_rad=0.1, eta=[i, -i],
                                             airspeed_mps=25.0, flap_rad=np.zeros(0), root_shear_n=1.0,
                                             root_bending_moment_nm=2.0, root_torsion_nm=3.0))
    assert _scalars(path, rs.TIP_DEFLECTION)[1][:, 0].tolist() == [0.5 * i for i in range(10)]
    assert _scalars(path, rs.MODES_TORSION)[1][:, 0].tolist() == [-float(i) for i in range(10)]
    assert _rows(path, rs.FLAPS) == 0

    sweep = tmp_path / "flutter.rrd"
    speeds = np.array([10.0, 20.0, 30.5])
    damping = np.array([[-0.1, -0.2], [-0.05, -0.1], [0.01, -0.05]])
    freq = np.array([[10.0, 30.0], [11.0, 29.0], [12.5, 28.0]])
    rs.save_flutter_sweep(f"save:{sweep}", speeds, damping, freq, ["bending", "torsion"])
    assert _verify(sweep).returncode == 0
    index, g = _scalars(sweep, rs.FLUTTER_DAMPING, timeline="airspeed")
    assert index.tolist() == [10000, 20000, 30500] and np.array_equal(g, damping)
    assert np.array_equal(_scalars(sweep, rs.FLUTTER_FREQUENCY, timeline="airspeed")[1], freq)
    with pytest.raises(ValueError, match="disagree"):
        rs.save_flutter_sweep(f"save:{tmp_path / 'bad.rrd'}", speeds, damping, freq, ["one"])


def _blueprint_views(path: Path) -> dict:
    """{view name: (origin, contents)} of the default blueprint stored in an .rrd (rerun's reader)."""
    import rerun.chunk as rc

    reader = rc.RrdReader(str(path))
    fields: dict[str, dict] = {}
    for chunk in reader.stream(store=reader.blueprints()[0]).to_chunks():
        batch = chunk.to_record_batch()
        for name in ("ViewBlueprint:display_name", "ViewBlueprint:space_origin", "ViewContents:query"):
            if name in batch.schema.names:
                view = chunk.entity_path.removesuffix("/ViewContents")
                fields.setdefault(view, {})[name] = batch.column(name).to_pylist()[-1]
    return {f["ViewBlueprint:display_name"][0]: (f["ViewBlueprint:space_origin"][0], f.get("ViewContents:query"))
            for f in fields.values() if "ViewBlueprint:display_name" in f}


def test_gust_series_and_the_gust_views_of_the_layout(tmp_path):
    """w_g, its turbulence part and the Kuessner states go to /gust/... (series kussner_1..J) and read
    back equal; the default layout has a view of each (the velocity and turbulence part in one)."""
    path = tmp_path / "gust.rrd"
    n = 500
    t = np.arange(n) * 1e-3
    w, turb = np.sin(3 * t), 0.1 * np.cos(5 * t)
    z = np.column_stack([0.5 * w, 0.25 * w])
    with rs.WingStream(f"save:{path}", rs.WingGeometry.cantilever(16.0, 0.5, 0.0, 2, 2)) as stream:
        for i in range(n):
            stream.log_state(t[i], 0.0, 0.0, np.zeros(4), gust_mps=w[i], turbulence_mps=turb[i], kussner_mps=z[i])
    assert _verify(path).returncode == 0
    assert np.array_equal(_scalars(path, rs.GUST_VELOCITY)[1][:, 0], w)
    assert np.array_equal(_scalars(path, rs.GUST_TURBULENCE)[1][:, 0], turb)
    assert np.array_equal(_scalars(path, rs.GUST_KUSSNER)[1], z)
    views = _blueprint_views(path)
    assert views["Gust velocity w_g and its turbulence part (m/s)"] == (paths.GUST, [rs.GUST_VELOCITY, rs.GUST_TURBULENCE])
    assert views["Kuessner gust states z_j (m/s)"][0] == rs.GUST_KUSSNER


def test_simulate_rerun_logs_the_gust_the_run_applied(tmp_path):
    """`wing-sim simulate --rerun save:...` with a 1-cos gust and turbulence: the saved w_g is the 1-cos
    gust plus the turbulence part, which equals the seeded generator's series; each Kuessner state on
    the series follows dz/dt = (U beta_j / b)(w_g - z) between the ticks, solved here exactly for the
    within-tick linear w_g (an independent path: the compiled RK4 made them)."""
    from wing_sim.aero.gust import KUSSNER_TWO_TERM
    from wing_sim.cli.main import main
    from wing_sim.disturbances.discrete import OneMinusCosineGust
    from wing_sim.disturbances.turbulence import TurbulenceGenerator, TurbulenceSpec
    from wing_sim.wing import load_wing

    path = tmp_path / "run.rrd"
    U, dt = 25.0, 1e-3
    assert main(["simulate", "--speed", "25", "--modes", "2", "2", "--duration", "2", "--kick", "0", "--sample-dt",
                 "0.001", "--gust", "1cos:amplitude=1,gradient=5,start=0.5", "--turbulence",
                 "dryden:sigma=0.5,length=533.4,seed=4", "--rerun", f"save:{path}", "--json"]) == 0
    assert _verify(path).returncode == 0
    t, w = _scalars(path, rs.GUST_VELOCITY)
    turb = _scalars(path, rs.GUST_TURBULENCE)[1][:, 0]
    z = _scalars(path, rs.GUST_KUSSNER)[1]
    generator = TurbulenceGenerator(TurbulenceSpec("dryden", 0.5, 533.4, 4), U, dt)
    assert t.size == 2001 and z.shape == (2001, 2)
    assert np.array_equal(turb, np.concatenate([[generator.value], generator.block(2000)]))
    one_cos = OneMinusCosineGust(1.0, 5.0, 0.5).velocity(np.arange(2001) * dt, U)
    assert np.allclose(w[:, 0], one_cos + turb, rtol=0, atol=1e-14) and one_cos.max() == pytest.approx(1.0)
    b = load_wing("hale").semi_chord_m
    w0, w1 = w[:-1, 0], w[1:, 0]
    for j, (_, beta) in enumerate(KUSSNER_TWO_TERM):
        a = U * beta / b
        e = math.exp(-a * dt)
        exact = e * z[:-1, j] + w0 * (1 - e) + (w1 - w0) / dt * (dt - (1 - e) / a)
        # RK4's local error (a dt)^5 / 5! = 2.6e-9 at a dt = 0.05; a held (not interpolated) w_g would be off by ~1e-5
        assert np.abs(z[1:, j] - exact).max() < 5e-9 * np.abs(w).max()
    assert z[0].tolist() == [0.0, 0.0] and np.abs(z).max() > 0.5


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _listening(port: int) -> set[str]:
    """Local addresses listening on TCP `port` (from /proc/net/tcp and tcp6)."""
    found = set()
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(name).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            addr, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:
                found.add(socket.inet_ntoa(bytes.fromhex(addr)[::-1]) if len(addr) == 8 else addr)
    return found


def test_serve_binds_to_localhost_and_serves_the_web_viewer(tmp_path):
    web, grpc = _free_port(), _free_port()
    stream = rs.WingStream(f"serve:{web}:{grpc}", rs.WingGeometry.cantilever(16.0, 0.5, 0.0, 2, 2))
    try:
        assert _listening(web) == {"127.0.0.1"} and _listening(grpc) == {"127.0.0.1"}
        assert stream.viewer_url == (f"http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy")
        with urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=10) as response:
            assert response.status == 200 and b"<html" in response.read(4096).lower()
        for i in range(50):
            stream.log_state(1e-3 * i, 0.01 * i, 0.0, np.zeros(4))
        server = stream._server
    finally:
        stream.close()
    assert server.wait(10) is not None
    assert _listening(web) == set() and _listening(grpc) == set()


@pytest.mark.filterwarnings("ignore:RRD file has no footer")   # the --save server writes no footer
def test_connect_reaches_a_running_server(tmp_path):
    """A `rerun --save` server as the running viewer: what the stream sends arrives."""
    port = _free_port()
    saved = tmp_path / "received.rrd"
    server = subprocess.Popen([rs.rerun_executable(), "--bind", "127.0.0.1", "--port", str(port), "--save", str(saved)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env={**os.environ, "CI": "1"},
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # not inherited ignored
    try:
        deadline = time.monotonic() + 60       # the viewer binary's first start in a fresh venv is slow
        while _listening(port) != {"127.0.0.1"}:
            assert time.monotonic() < deadline and server.poll() is None
            time.sleep(0.05)
        with rs.WingStream(f"connect:{port}") as stream:
            for i in range(100):
                stream.log_state(1e-3 * i, 0.1 * i, 0.01 * i)
        time.sleep(0.5)
    finally:
        server.send_signal(signal.SIGINT)
        try:
            server.wait(30)
        except subprocess.TimeoutExpired:     # never leave it running; the test fails either way
            server.kill()
            server.wait(10)
            raise
    _, values = _scalars(saved, rs.TIP_DEFLECTION)
    assert values[:, 0].tolist() == [0.1 * i for i in range(100)]


def test_saving_does_not_print_the_footer_warning(tmp_path):
    """The file gets its footer on close, so rerun's write_footer=false warning is silenced (issue 17)."""
    import subprocess
    import sys

    code = ("from wing_sim.viz import rerun_stream as rs\nfrom wing_sim.wing import load_wing\n"
            f"s = rs.open_sink(rs.parse_sink('save:{tmp_path / 'run.rrd'}'), wing=load_wing('hale'), n_bending=2, n_torsion=2)\n"
            "s.close(wait=True)\nprint(s.finished)\n")
    env = {k: v for k, v in __import__("os").environ.items() if k != "RUST_LOG"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 0 and "bytes" in out.stdout
    assert "write_footer" not in out.stderr and "manifest" not in out.stderr
