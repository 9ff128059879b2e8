"""Default rerun layouts (blueprints) for wing_sim recordings; entity paths come from wing_sim.viz.paths.

- `wing_blueprint()`: a live or recorded run on the `sim_time` timeline: the deformed wing in 3D on
  the left; tip deflection and twist, modal amplitudes, inputs, root loads, the gust (velocity, its
  turbulence part, the Kuessner states) and diagnostics as time series on the right (the plots
  follow the time cursor over the last `window_s` seconds).
- `flutter_blueprint()`: a flutter sweep on the `airspeed` timeline: damping ratio (V-g) above
  frequency (V-omega).

rerun is imported inside the functions: the module itself imports without it (the library's rule).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from wing_sim.viz import paths

if TYPE_CHECKING:
    import rerun.blueprint as rrb

__all__ = ["wing_blueprint", "flutter_blueprint"]


def _series(name: str, origin: str, window: rrb.VisibleTimeRange | None) -> rrb.TimeSeriesView:
    import rerun.blueprint as rrb

    return rrb.TimeSeriesView(name=name, origin=origin, time_ranges=window)


def wing_blueprint(window_s: float | None = 10.0, split_modes: bool = True, semi_span_m: float = 16.0,
                   controller: bool = False) -> rrb.Blueprint:
    """Layout of a run: 3D wing | tip, modes, inputs/loads/diagnostics (tabs), on `sim_time`.

    window_s: seconds of history the time-series views show before the time cursor (None: all).
    split_modes: bending and torsion amplitudes in two views (else one view of all of eta).
    semi_span_m: the 3D camera looks inboard from ahead of and beyond the tip, a little above the
    wing: the tip twist shows against the undeformed outline even at true scale.
    controller: a first tab "Controller" (flap command and angle, controller on/off) and a tab
    "Sensors" (the controller's inputs: tip acceleration, tip angular rates, root bending moment).
    """
    import rerun.blueprint as rrb

    span = float(semi_span_m)
    if window_s is not None and not window_s > 0:
        raise ValueError(f"window_s must be > 0 s or None, got {window_s}")
    window = None if window_s is None else rrb.VisibleTimeRange(
        paths.SIM_TIME, start=rrb.TimeRangeBoundary.cursor_relative(seconds=-float(window_s)),
        end=rrb.TimeRangeBoundary.cursor_relative())
    wing = rrb.Spatial3DView(
        name="Deformed wing", origin=paths.WING,
        eye_controls=rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, eye_up=(0.0, 0.0, 1.0),
                                       position=(0.3 * span, 1.3 * span, 0.1 * span), look_target=(0.0, 0.55 * span, 0.0)),
        line_grid=rrb.LineGrid3D(visible=True, spacing=1.0))
    tip = rrb.Vertical(
        _series("Tip deflection (m)", paths.TIP_DEFLECTION, window),
        _series("Tip twist (rad)", paths.TIP_TWIST, window),
        name="Tip")
    modes = rrb.Vertical(
        _series("Bending amplitudes q (m)", paths.MODES_BENDING, window),
        _series("Torsion amplitudes p (rad)", paths.MODES_TORSION, window),
        name="Modes") if split_modes else _series("Modal amplitudes eta (m, rad)", paths.MODES_ETA, window)
    inputs = rrb.Vertical(
        _series("Airspeed (m/s)", paths.AIRSPEED, window),
        _series("Flaps (rad)", paths.FLAPS, window),
        name="Inputs")
    loads = rrb.Vertical(
        _series("Root shear (N)", paths.ROOT_SHEAR, window),
        _series("Root bending moment (N m)", paths.ROOT_BENDING, window),
        _series("Root torsion moment (N m)", paths.ROOT_TORSION, window),
        name="Root loads")
    gust = rrb.Vertical(
        rrb.TimeSeriesView(name="Gust velocity w_g and its turbulence part (m/s)", origin=paths.GUST,
                           contents=[paths.GUST_VELOCITY, paths.GUST_TURBULENCE], time_ranges=window),
        _series("Kuessner gust states z_j (m/s)", paths.GUST_KUSSNER, window),
        name="Gust")
    diagnostics = _series("Diagnostics", paths.DIAGNOSTICS, window)
    tabs = [modes, inputs, loads, gust, diagnostics]
    if controller:
        tabs[:0] = [rrb.Vertical(_series("Flap command and angle (rad)", paths.CONTROL_FLAP, window),
                                 _series("Controller on (1) / off (0)", paths.CONTROL_ENABLED, window),
                                 row_shares=[3, 1], name="Controller"),
                    rrb.Vertical(_series("Tip acceleration z (m/s^2)", paths.SENSOR_TIP_ACCELERATION, window),
                                 _series("Tip angular rates x, y (rad/s)", paths.SENSOR_TIP_RATES, window),
                                 _series("Root bending moment (N m)", paths.SENSOR_ROOT_MOMENT, window),
                                 name="Sensors")]
    right = rrb.Vertical(
        tip,
        rrb.Tabs(*tabs, active_tab=0),
        row_shares=[1, 1])
    return rrb.Blueprint(
        rrb.Horizontal(wing, right, column_shares=[3, 2]),
        rrb.TimePanel(timeline=paths.SIM_TIME, state="collapsed"),
        collapse_panels=True)


def flutter_blueprint() -> rrb.Blueprint:
    """Layout of a flutter sweep: damping ratio and frequency of each branch against `airspeed`."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Vertical(
            rrb.TimeSeriesView(name="Damping ratio (-) vs airspeed (V-g)", origin=paths.FLUTTER_DAMPING),
            rrb.TimeSeriesView(name="Frequency (rad/s) vs airspeed (V-omega)", origin=paths.FLUTTER_FREQUENCY)),
        rrb.TimePanel(timeline=paths.AIRSPEED_TIMELINE, state="collapsed"),
        collapse_panels=True)
