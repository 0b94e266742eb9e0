"""Paired differences with their 95 % t interval, and what they allow to be said.

"A beats B" is a result only where the interval of the paired difference e_MS(A) − e_MS(B)
excludes zero; pairs are the same evaluation seed (at fixed gains) or the same GA seed (the
tuning outcome: each GA seed's gains, their e_MS averaged over the evaluation seeds).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
from scipy import stats

__all__ = ["Difference", "paired_difference", "mean_or_inf"]


@dataclasses.dataclass(frozen=True)
class Difference:
    """mean, lo, hi of A − B [deg²] over n pairs (NaN bounds for n < 2; inf when a run diverged)."""

    mean: float
    lo: float
    hi: float
    n: int

    @property
    def verdict(self) -> str:
        """ "A" or "B" (who is lower, where the interval excludes zero), else "tie"."""
        if math.isinf(self.mean):
            return "B" if self.mean > 0 else "A"
        if not (math.isfinite(self.lo) and math.isfinite(self.hi)):
            return "tie"
        if self.hi < 0:
            return "A"
        if self.lo > 0:
            return "B"
        return "tie"

    def text(self) -> str:
        if math.isinf(self.mean):
            return "A diverged" if self.mean > 0 else "B diverged"
        return f"{self.mean:.3g} [{self.lo:.3g}, {self.hi:.3g}]"


def paired_difference(a: Sequence[float | None], b: Sequence[float | None]) -> Difference:
    """A − B over paired samples (None or inf: that run diverged)."""
    x = np.array([math.inf if v is None else v for v in a], dtype=float)
    y = np.array([math.inf if v is None else v for v in b], dtype=float)
    if x.shape != y.shape or x.size == 0:
        raise ValueError(f"paired samples must have one equal, non-zero length, got {x.size} and {y.size}")
    x_bad, y_bad = ~np.isfinite(x), ~np.isfinite(y)
    if x_bad.any() or y_bad.any():
        if x_bad.all() and y_bad.all():
            return Difference(math.nan, math.nan, math.nan, x.size)
        return Difference(math.inf if x_bad.sum() > y_bad.sum() else -math.inf, math.nan, math.nan, x.size)
    d = x - y
    mean = float(d.mean())
    if d.size < 2:
        return Difference(mean, math.nan, math.nan, 1)
    half = float(stats.t.ppf(0.975, d.size - 1) * d.std(ddof=1) / math.sqrt(d.size))
    return Difference(mean, mean - half, mean + half, d.size)


def mean_or_inf(values: Sequence[float | None]) -> float:
    """The mean; inf if any run diverged (None)."""
    if any(v is None or not math.isfinite(v) for v in values):
        return math.inf
    return float(np.mean(values))
