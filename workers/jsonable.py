"""JSON has no NaN and no infinity: the one conversion of a non-finite float to null.

Pure Python (it imports only `math`), so the service's answers, the comparison's record and a
light client can all use it. A diverged run's e_MS (inf) and a torque after divergence (NaN) are
the values it meets.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["finite_json"]


def finite_json(value: Any) -> Any:
    """`value` (JSON-able: numbers, strings, None, dicts, lists, tuples) with every non-finite float
    replaced by None, inside dicts, lists and tuples too (a tuple becomes a list, as in JSON)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: finite_json(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_json(item) for item in value]
    return value
