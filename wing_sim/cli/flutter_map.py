"""wing-sim flutter-map: the linear flutter speed over one or two wing-file keys or model options.

`--vary KEY=START:STOP:N` once (a line) or twice (a map); every grid point is one linear flutter
analysis (`wing_sim.analysis.flutter`, eigenvalues of A(U) on the --speeds grid, crossings refined
to --tol) run through the study runner (embedded dask LocalCluster, or --scheduler). The nonlinear
beam terms play no part in linear flutter, so keys that enter only them (ei_chord_n_m2) give a
flat map.
"""
from __future__ import annotations

import math

import numpy as np

from wing_sim.cli.common import (
    add_model_arguments,
    add_study_arguments,
    model_spec_from_args,
    parse_range,
    print_json,
    run_study_from_args,
    vary_axes,
)

__all__ = ["add_arguments", "run", "plot_map"]

VARY_OPTIONS = ("bending_modes", "torsion_modes", "states", "elements", "harmonics", "radial")


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    parser.add_argument("--speeds", default="1:100:1", help="coarse airspeed grid START:STOP:STEP, m/s (default 1:100:1)")
    parser.add_argument("--tol", type=float, default=1e-3, help="flutter/divergence speed tolerance, m/s (default 1e-3)")
    parser.add_argument("--plot", metavar="FILE.png", help="the flutter speed over the grid (a map, or a line)")
    add_study_arguments(parser, "map")


def _grid(records: list[dict], axes, name: str) -> np.ndarray:
    """(N_first, N_second) array of one output (NaN where none: not found or failed run)."""
    shape = tuple(len(v) for _, v in axes)
    out = np.full(int(np.prod(shape)), np.nan)
    for r in records:
        value = r.get(name)
        out[r["index"]] = math.nan if value is None else value
    return out.reshape(shape)


def plot_map(records: list[dict], axes, path: str, title: str) -> None:
    """Flutter speed (m/s) coloured over the (second, first) axes with contours; a line for one axis.

    Grid points where no flutter was found in the speed range are left blank, failed runs marked x.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    speed = _grid(records, axes, "flutter_speed_mps")
    failed = [r["index"] for r in records if r["status"] != "ok"]
    fig, ax = plt.subplots(figsize=(7, 5.5))
    if len(axes) == 1:
        (key, x), = axes
        ax.plot(x, speed, "o-")
        ax.plot([x[i] for i in failed], [0.0] * len(failed), "rx", label="failed run")
        ax.set_xlabel(key)
        ax.set_ylabel("flutter speed (m/s)")
    else:
        (ykey, y), (xkey, x) = axes
        X, Y = np.meshgrid(x, y)
        mesh = ax.pcolormesh(X, Y, speed, shading="nearest", cmap="viridis")
        if np.isfinite(speed).sum() > 3:
            lines = ax.contour(X, Y, speed, colors="w", linewidths=0.7)
            ax.clabel(lines, fmt="%.0f", fontsize=7)
        fig.colorbar(mesh, ax=ax, label="linear flutter speed (m/s)")
        fy, fx = np.unravel_index(failed, speed.shape) if failed else ([], [])
        ax.plot(np.asarray(x)[fx], np.asarray(y)[fy], "rx", label="failed run")
        ax.set_xlabel(xkey)
        ax.set_ylabel(ykey)
    if failed:
        ax.legend(fontsize=7)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args) -> int:
    from wing_sim.studies.runs import flutter_run
    from wing_sim.studies.specs import expand_grid

    speeds = parse_range(args.speeds)
    if not (args.tol > 0 and math.isfinite(args.tol)):
        raise ValueError(f"--tol: must be positive, got {args.tol!r}")
    base = {**model_spec_from_args(args), "speeds_mps": speeds.tolist(), "tol_mps": args.tol}
    axes = vary_axes(args, base, VARY_OPTIONS)
    if len(axes) not in (1, 2):
        raise ValueError(f"--vary: a flutter map takes one or two axes, got {len(axes)}")
    specs = expand_grid(base, axes)
    result = run_study_from_args(args, flutter_run, specs, "flutter-map")
    if result is None:
        return 130
    p, q = args.modes
    title = f"{args.wing} {args.aero} P={p} Q={q}: linear flutter speed"
    if args.plot:
        plot_map(result.records, axes, args.plot, title)
    speed = _grid(result.records, axes, "flutter_speed_mps")
    if args.json:
        print_json({"axes": {k: v for k, v in axes}, "flutter_speed_mps": _nulls(speed),
                    "flutter_frequency_rad_s": _nulls(_grid(result.records, axes, "flutter_frequency_rad_s")),
                    "divergence_speed_mps": _nulls(_grid(result.records, axes, "divergence_speed_mps")),
                    "failed": [{"index": r["index"], "reason": r["reason"]} for r in result.failed],
                    "runs": result.n_runs, "workers": result.workers, "wall_time_s": result.wall_s})
        return 0
    print(f"{title}, {result.n_runs} runs in {result.wall_s:.1f} s ({result.workers} workers, {result.where})")
    _print_grid(axes, speed)
    for r in result.failed:
        print(f"  run {r['index']} failed: {r['reason']}")
    return 0


def _nulls(grid: np.ndarray) -> list:
    return [[None if math.isnan(v) else float(v) for v in row] for row in np.atleast_2d(grid)] if grid.ndim == 2 else \
        [None if math.isnan(v) else float(v) for v in grid]


def _print_grid(axes, speed: np.ndarray) -> None:
    """Flutter speed (m/s, '-' where none): one row per value of the first axis."""
    fmt = lambda v: "      -" if math.isnan(v) else f"{v:7.2f}"
    if len(axes) == 1:
        (key, x), = axes
        print(f"  {key:>16}   flutter speed m/s")
        for xv, v in zip(x, speed):
            print(f"  {xv:16.6g}   {fmt(v)}")
        return
    (ykey, y), (xkey, x) = axes
    print(f"  rows {ykey}, columns {xkey}; flutter speed m/s")
    print("  " + " " * 11 + " ".join(f"{v:7.3g}" for v in x))
    for yv, row in zip(y, speed):
        print(f"  {yv:10.4g} " + " ".join(fmt(v) for v in row))
