"""Statistics of Monte Carlo results: means and quantiles with confidence intervals, exceedance curves.

`mean_ci`: the sample mean with Student's t interval (independent runs, any distribution with a
finite variance, asymptotically). `quantile_ci`: a sample quantile with the distribution-free
interval of order statistics (the binomial count of runs below the true quantile). `exceedance`:
the empirical probability that a run's value exceeds each level, P(X > x) = (runs above x) / n,
with Clopper-Pearson (exact binomial) bounds at every level.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["Estimate", "mean_ci", "quantile_ci", "exceedance", "summary"]


@dataclass(frozen=True)
class Estimate:
    """A value with its confidence interval [low, high] at `confidence`, from n samples."""

    value: float
    low: float
    high: float
    confidence: float
    n: int

    def as_dict(self) -> dict:
        return {"value": self.value, "low": self.low, "high": self.high, "confidence": self.confidence, "n": self.n}


def _finite(values) -> np.ndarray:
    x = np.asarray([v for v in values if v is not None], dtype=float)
    return x[np.isfinite(x)]


def mean_ci(values, confidence: float = 0.95) -> Estimate:
    """Mean and Student-t interval of the finite values (NaN interval below 2 values)."""
    x = _finite(values)
    n = x.size
    if n == 0:
        return Estimate(math.nan, math.nan, math.nan, confidence, 0)
    mean = float(x.mean())
    if n < 2:
        return Estimate(mean, math.nan, math.nan, confidence, n)
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1) * x.std(ddof=1) / math.sqrt(n))
    return Estimate(mean, mean - half, mean + half, confidence, n)


def quantile_ci(values, q: float, confidence: float = 0.95) -> Estimate:
    """The q-quantile (linear interpolation) and the order-statistic interval [x_(l), x_(u)].

    l and u are the binomial(n, q) quantiles that bracket the true quantile with at least `confidence`
    coverage; an end that falls outside the sample is NaN (too few runs for that quantile).
    """
    x = np.sort(_finite(values))
    n = x.size
    if n == 0:
        return Estimate(math.nan, math.nan, math.nan, confidence, 0)
    alpha = 1.0 - confidence
    lo = int(stats.binom.ppf(alpha / 2, n, q))  # P(B < lo + 1) >= alpha/2 -> x_(lo) (1-based) is a lower bound
    hi = int(stats.binom.ppf(1 - alpha / 2, n, q)) + 1
    low = float(x[lo - 1]) if lo >= 1 else math.nan
    high = float(x[hi - 1]) if hi <= n else math.nan
    return Estimate(float(np.quantile(x, q)), low, high, confidence, n)


def exceedance(values, confidence: float = 0.95) -> dict:
    """Exceedance curve of the finite values: levels (sorted), P(X > level), Clopper-Pearson bounds."""
    x = np.sort(_finite(values))
    n = x.size
    above = n - np.searchsorted(x, x, side="right")  # runs strictly above each level
    alpha = 1.0 - confidence
    with np.errstate(invalid="ignore"):
        low = np.where(above > 0, stats.beta.ppf(alpha / 2, above, n - above + 1), 0.0)
        high = np.where(above < n, stats.beta.ppf(1 - alpha / 2, above + 1, n - above), 1.0)
    return {"level": x.tolist(), "probability": (above / max(n, 1)).tolist(), "low": low.tolist(),
            "high": high.tolist(), "confidence": confidence, "n": int(n)}


def summary(values, confidence: float = 0.95, quantiles=(0.5, 0.95, 0.99)) -> dict:
    """Mean, standard deviation, max and the given quantiles (each with its interval) of the values."""
    x = _finite(values)
    out = {"mean": mean_ci(x, confidence).as_dict(), "std": float(x.std(ddof=1)) if x.size > 1 else math.nan,
           "max": float(x.max()) if x.size else math.nan, "n": int(x.size)}
    for q in quantiles:
        out[f"p{round(100 * q):d}"] = quantile_ci(x, q, confidence).as_dict()
    return out
