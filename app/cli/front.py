"""A pareto job's front as the CLI shows it: which point is the knee.

The knee is the front's point nearest the utopia point in normalised objectives: each objective
(J and E) is scaled over the front to [0, 1], (x − min)/(max − min) (0 where the front has one
value), so the utopia point (the lowest J and the lowest E of the front, together) is (0, 0), and
the knee is the point of the least Euclidean distance to it; a tie goes to the lower J. It is
the balanced compromise `result` marks and `plot` draws; it depends only on the front's own
spread, not on the units of J and E. Pure Python: the client commands load no numpy for it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["knee_index"]


def _scaled(values: Sequence[float]) -> list[float]:
    low, high = min(values), max(values)
    return [0.0 if high == low else (v - low) / (high - low) for v in values]


def knee_index(points: Sequence[Mapping[str, Any]]) -> int:
    """The index of the knee among the front's points (each with `cost` J and `effort` E); the
    front must not be empty."""
    if not points:
        raise ValueError("an empty front has no knee")
    costs = _scaled([p["cost"] for p in points])
    efforts = _scaled([p["effort"] for p in points])
    distances = [math.hypot(j, e) for j, e in zip(costs, efforts, strict=True)]
    return min(range(len(points)), key=lambda i: (distances[i], points[i]["cost"]))
