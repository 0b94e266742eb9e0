"""Paired differences with their 95 % t interval, and what they allow to be said.

"A beats B" is a result only where the interval of the paired difference e_MS(A) − e_MS(B)
excludes zero; pairs are the same evaluation seed (at fixed gains) or the same GA seed (the
tuning outcome: each GA seed's gains, their e_MS averaged over the evaluation seeds).

A run that diverged (None, inf or NaN) loses to one that did not: where only one of the two ever
diverged, the other is the better controller whatever its error (gains that lose the robot on
one noise realisation in ten are not gains anyone ships). Where both diverged on some pairs, the
interval is over the pairs where both stayed stable, and the counts say so.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
from scipy import stats

__all__ = ["Difference", "paired_difference", "mean_or_inf", "finite_mean"]


@dataclasses.dataclass(frozen=True)
class Difference:
    """A − B [deg² or m]: mean, lo, hi over the pairs where both are finite (NaN bounds for fewer
    than two); n pairs in all, of which A diverged in diverged_a and B in diverged_b."""

    mean: float
    lo: float
    hi: float
    n: int
    diverged_a: int = 0
    diverged_b: int = 0

    @property
    def verdict(self) -> str:
        """ "A" or "B" (who is better), else "tie"."""
        if self.diverged_a and not self.diverged_b:
            return "B"
        if self.diverged_b and not self.diverged_a:
            return "A"
        if not (math.isfinite(self.lo) and math.isfinite(self.hi)):
            return "tie"
        if self.hi < 0:
            return "A"
        if self.lo > 0:
            return "B"
        return "tie"

    def text(self) -> str:
        parts = []
        if self.diverged_a:
            parts.append(f"A diverged {self.diverged_a}/{self.n}")
        if self.diverged_b:
            parts.append(f"B diverged {self.diverged_b}/{self.n}")
        if math.isfinite(self.mean):
            both = (
                f"{self.mean:.3g}" if not math.isfinite(self.lo) else f"{self.mean:.3g} [{self.lo:.3g}, {self.hi:.3g}]"
            )
            parts.insert(0, both)
        return "; ".join(parts) if parts else "no pair"


def _as_array(values: Sequence[float | None]) -> np.ndarray:
    return np.array([math.inf if v is None else v for v in values], dtype=float)


def paired_difference(a: Sequence[float | None], b: Sequence[float | None]) -> Difference:
    """A − B over paired samples (None, inf or NaN: that run diverged)."""
    x, y = _as_array(a), _as_array(b)
    if x.shape != y.shape or x.size == 0:
        raise ValueError(f"paired samples must have one equal, non-zero length, got {x.size} and {y.size}")
    x_bad, y_bad = ~np.isfinite(x), ~np.isfinite(y)
    both = ~(x_bad | y_bad)
    d = x[both] - y[both]
    counts = {"n": int(x.size), "diverged_a": int(x_bad.sum()), "diverged_b": int(y_bad.sum())}
    if d.size == 0:
        return Difference(math.nan, math.nan, math.nan, **counts)
    mean = float(d.mean())
    if d.size < 2:
        return Difference(mean, math.nan, math.nan, **counts)
    half = float(stats.t.ppf(0.975, d.size - 1) * d.std(ddof=1) / math.sqrt(d.size))
    return Difference(mean, mean - half, mean + half, **counts)


def mean_or_inf(values: Sequence[float | None]) -> float:
    """The mean; inf if any run diverged (None, inf or NaN)."""
    array = _as_array(values)
    return float(array.mean()) if array.size and np.all(np.isfinite(array)) else math.inf


def finite_mean(values: Sequence[float | None]) -> tuple[float, int]:
    """The mean over the runs that did not diverge (NaN if none did not), and how many diverged."""
    array = _as_array(values)
    finite = array[np.isfinite(array)]
    return (float(finite.mean()) if finite.size else math.nan), int(array.size - finite.size)
