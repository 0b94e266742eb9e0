"""How long a path lasts, known from its parameters before it is sampled: `path_length`, and
`check_duration`, which refuses one too long for the memory it would take."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from . import waypoints
from .errors import InvalidParameter
from .trajectories import _kind

__all__ = ["check_duration", "path_length"]


def check_duration(kind: str, params: Mapping[str, Any], *, at_most: float) -> None:
    """Refuse a path of `kind` with `params` that would last longer than `at_most` [s], before it is
    sampled (a typo such as a duration of 1e9 s must not take the memory). The path's length comes
    from its length parameter (`duration`, or the square's `segment_time` × 4) or its default.
    Raises `InvalidParameter` naming that parameter; other bad parameters are left to `make_trajectory`.
    """
    length, name = _length(kind, params)
    if length is not None and length > at_most:
        raise InvalidParameter(f"trajectory_params.{name}", f"makes a path of {length:g} s; at most {at_most:g} s")


def path_length(kind: str, params: Mapping[str, Any]) -> float | None:
    """[s] how long a path of `kind` with `params` lasts, from its length parameter (`duration`, or the
    square's `segment_time` × 4) or its default, before it is sampled; None where the parameters do not
    say (a bad value, left to `make_trajectory`). Raises `InvalidParameter` for an unknown kind."""
    return _length(kind, params)[0]


def _length(kind: str, params: Mapping[str, Any]) -> tuple[float | None, str]:
    """(the path's length [s] or None, the parameter it comes from)."""
    spec = _kind(kind)
    name, factor = spec.length
    value = params.get(name, spec.parameters[name][0])
    if value is None and kind == "waypoints":
        value, name = waypoints.last_time(params.get("waypoints")), "waypoints"
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
        return factor * value, name
    return None, name
