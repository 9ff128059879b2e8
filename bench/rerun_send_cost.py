"""What a saved rerun stream costs the 1 kHz loop at its sends and at the garbage collector (no ROS).

Runs the default model (hale, Wagner, 5+5 modes, nonlinear, 36 m/s) through a `save:` WingStream
for --ticks ticks, as the node does (one log_sim_state per 1 ms tick; scalars sent every 5 s of
simulated time, the 3D wing every 1 s, one entity per send), with automatic collection off and the
start-up heap frozen as in the node's loop (wing_sim.realtime.collector). Reported:
  - every send (an entity's buffered batch handed to rerun): count, rows, p50/max ms, per entity kind;
  - a full collection of the unfrozen heap every 1000 ticks (what the node's idle collections walk):
    objects tracked, p50/max ms.
A second table: send_columns of a (rows, width) batch from Python lists (how the buffers were kept
before) against numpy arrays, median of 20.

    .venv/bin/python bench/rerun_send_cost.py                         # 30 000 ticks
    .venv/bin/python bench/rerun_send_cost.py --output bench/results/rerun_send_cost.md
"""
from __future__ import annotations

import argparse
import collections
import gc
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from wing_sim.dynamics.simulator import Simulator  # noqa: E402
from wing_sim.viz import rerun_stream as rs  # noqa: E402


def timed_sends(sends: dict) -> None:
    """Wrap _Series.send and _Frames.send to record (kind, rows) -> [seconds]."""
    for cls, kind in ((rs._Series, "scalar series"), (rs._Frames, "3D wing frames")):
        original = cls.send

        def send(self, rec, *args, _original=original, _kind=kind):
            rows, t0 = len(self), time.perf_counter()
            _original(self, rec, *args)
            sends[_kind].append((rows, time.perf_counter() - t0))
        cls.send = send


def node_like_run(ticks: int, folder: str) -> tuple[dict, list]:
    sim = Simulator.from_params("hale", "wagner", 5, 5)
    sim.warm_up()
    stream = rs.open_sink(f"save:{folder}/run.rrd", wing=sim.model.model, n_bending=5, n_torsion=5)
    sends: dict = collections.defaultdict(list)
    timed_sends(sends)
    collections_ms = []
    gc.disable()
    gc.collect()
    gc.freeze()
    try:
        for i in range(ticks):
            sim.step(36.0)
            stream.log_sim_state(sim.state(), 0.0, None, sim.model.gust_states)
            if i % 1000 == 999:
                tracked = len(gc.get_objects())
                t0 = time.perf_counter()
                gc.collect()
                collections_ms.append((tracked, 1e3 * (time.perf_counter() - t0)))
        stream.close(wait=True)
    finally:
        gc.unfreeze()
        gc.enable()
    return sends, collections_ms


def list_vs_array(folder: str) -> list[tuple]:
    import rerun as rr

    rec = rr.RecordingStream("send_cost")
    rec.save(f"{folder}/columns.rrd")
    rows_out = []
    for rows in (100, 1000, 5000):
        for width in (1, 5):
            cost = {"list": [], "array": []}
            for r in range(20):
                times = np.arange(rows) * 1e-3 + r
                values = np.random.default_rng(r).random((rows, width) if width > 1 else rows)
                as_list = (list(times), [v.copy() for v in values] if width > 1 else list(values))
                for kind in ("list", "array"):
                    t0 = time.perf_counter()
                    t, v = (np.asarray(as_list[0]), np.asarray(as_list[1], dtype=float)) if kind == "list" else (times, values)
                    rec.send_columns(f"/{kind}/{width}", indexes=[rr.TimeColumn("sim_time", duration=t)],
                                     columns=rr.Scalars.columns(scalars=v))
                    cost[kind].append(time.perf_counter() - t0)
            rows_out.append((rows, width, 1e3 * np.median(cost["list"]), 1e3 * np.median(cost["array"])))
    rec.disconnect()
    return rows_out


def markdown(ticks: int, sends: dict, collections_ms: list, columns: list) -> str:
    load = os.getloadavg()
    out = [f"# A saved rerun stream in a 1 kHz loop: send and collection costs ({time.strftime('%Y-%m-%d %H:%M')} UTC)",
           "", f"`bench/rerun_send_cost.py --ticks {ticks}`; load average at the end {load[0]:.2f}, {load[1]:.2f}, "
           f"{load[2]:.2f}; hale 5+5 Wagner at 36 m/s, one log_sim_state per 1 ms tick.", "",
           "| sends of | count | rows p50 | p50 ms | max ms |", "|---|---|---|---|---|"]
    for kind, rows in sends.items():
        n = np.array([r for r, _ in rows])
        s = 1e3 * np.array([d for _, d in rows])
        out.append(f"| {kind} | {len(rows)} | {int(np.median(n))} | {np.median(s):.3f} | {s.max():.3f} |")
    tracked = np.array([o for o, _ in collections_ms])
    pause = np.array([p for _, p in collections_ms])
    out += ["", f"Full collection of the unfrozen heap every 1000 ticks ({pause.size}): objects tracked "
            f"{int(tracked.min())}-{int(tracked.max())}, pause p50 {np.median(pause):.3f} ms, max {pause.max():.3f} ms.",
            "", "| rows | width | send_columns from lists ms | from numpy arrays ms |", "|---|---|---|---|"]
    out += [f"| {r} | {w} | {a:.3f} | {b:.3f} |" for r, w, a, b in columns]
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ticks", type=int, default=30_000, help="1 ms ticks of the node-like run (default 30000)")
    parser.add_argument("--output", default=None, help="also write the table to this .md file")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="rerun_send_cost_") as folder:
        sends, collections_ms = node_like_run(args.ticks, folder)
        columns = list_vs_array(folder)
    text = markdown(args.ticks, sends, collections_ms, columns)
    print(text)
    if args.output:
        Path(args.output).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
