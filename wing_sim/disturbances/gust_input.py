"""The vertical gust velocity a run applies, tick by tick: 1-cos gusts + seeded turbulence + a held value.

w_g is given at the tick times t_k = k dt_s and linearly interpolated within a tick (`Simulator.step`
with (start, end)); the node and the offline runs build it here, so that a seeded node run and the
offline run of the same case apply the same numbers. Frozen turbulence needs an airspeed: at U = 0
its contribution is zero and its generator does not advance (the 1-cos gusts are zero too).
"""
from __future__ import annotations

import math

import numpy as np

from wing_sim.disturbances.discrete import OneMinusCosineGust
from wing_sim.disturbances.turbulence import TurbulenceGenerator, TurbulenceSpec

__all__ = ["GustInput"]


class GustInput:
    """w_g (m/s) at the ticks of a run from tick 0 on: the sum of `gusts` (1-cos, their start_s on the
    run's clock), continuous `turbulence` (a TurbulenceSpec or None) and a held external value."""

    def __init__(self, dt_s: float, turbulence: TurbulenceSpec | None = None, gusts=()):
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s: must be a positive finite tick in s, got {dt_s!r}")
        self.dt_s = float(dt_s)
        self.turbulence = turbulence
        self.gusts = list(gusts)
        self.reset()

    def reset(self) -> None:
        """Back to tick 0: the turbulence restarts from its seed, the gusts stay."""
        self.ticks = 0
        self._generator: TurbulenceGenerator | None = None
        self.turbulence_mps = 0.0  # the turbulence part of w_g at the current tick (the filter's output), m/s

    @property
    def active(self) -> bool:
        return self.turbulence is not None or bool(self.gusts)

    def add_gust(self, gust: OneMinusCosineGust) -> None:
        """A further 1-cos gust (e.g. one triggered now: start_s = ticks * dt_s); the 8 latest are kept."""
        self.gusts = self.gusts[-7:] + [gust]

    def _discrete(self, t_s, airspeed_mps: float):
        w = np.zeros_like(np.asarray(t_s, dtype=float))
        for g in self.gusts:
            w = w + g.velocity(t_s, airspeed_mps)
        return w

    def _turbulence(self, airspeed_mps: float) -> TurbulenceGenerator | None:
        if self.turbulence is None or not airspeed_mps > 0:
            return None
        generator = self._generator
        if generator is None:
            generator = self._generator = TurbulenceGenerator(self.turbulence, airspeed_mps, self.dt_s)
        elif generator.airspeed_mps != airspeed_mps:
            generator.set_airspeed(airspeed_mps)
        return generator

    def pair(self, airspeed_mps: float, external_mps: float = 0.0) -> tuple[float, float]:
        """(w_g at the current tick, at the next one) in m/s for a tick at airspeed U; advances one tick."""
        w0 = w1 = float(external_mps)
        if self.gusts:
            t0 = self.ticks * self.dt_s
            d0, d1 = self._discrete(np.array([t0, t0 + self.dt_s]), airspeed_mps)
            w0, w1 = w0 + float(d0), w1 + float(d1)
        if self.turbulence is not None:
            generator = self._turbulence(airspeed_mps)
            if generator is not None:
                w0 += generator.value
                turbulence = self.turbulence_mps = generator.advance()
                w1 += turbulence
            else:
                self.turbulence_mps = 0.0
        self.ticks += 1
        return w0, w1

    def series(self, n_ticks: int, airspeed_mps: float) -> np.ndarray:
        """w_g (m/s) at the current tick and the n_ticks after it (n_ticks + 1 values) at a constant
        airspeed; advances n_ticks. The same numbers as n_ticks `pair` calls. Its turbulence part is
        kept in `turbulence_series` (n_ticks + 1 values, m/s)."""
        t = (self.ticks + np.arange(n_ticks + 1)) * self.dt_s
        w = self._discrete(t, airspeed_mps)
        generator = self._turbulence(airspeed_mps)
        self.turbulence_series = np.zeros(n_ticks + 1)  # its turbulence part, m/s
        if generator is not None:
            self.turbulence_series[0] = generator.value
            self.turbulence_series[1:] = generator.block(n_ticks)
            w += self.turbulence_series
        self.turbulence_mps = float(self.turbulence_series[-1])
        self.ticks += n_ticks
        return w
