"""The reference paths already built and checked, shared by the scenarios that ask for the same one.

Building a path and checking its reach over the robot's workspace takes milliseconds (the default
2 s spiral: about 3 ms), and every submitted job, each of its tuning scenarios and each
`POST /evaluate` asks for one, mostly the same few. A path is a pure function of its kind,
parameters, sample time, duration and the robots it is checked against, and its arrays are
read-only, so one checked path serves them all. A path that fails its checks is not kept (it is
built again, and fails again, each time it is asked for).
"""

from __future__ import annotations

import collections
import json
import threading
from collections.abc import Callable, Hashable

from .trajectories import Trajectory

__all__ = ["checked_path", "MAX_PATHS"]

MAX_PATHS = 32
"""Paths kept, the most recently used (the default spiral is 2,000 samples: about 0.4 MB)."""

_paths: collections.OrderedDict[Hashable, Trajectory] = collections.OrderedDict()
_lock = threading.Lock()  # held for the dictionary's operations only, never while a path is built


def path_key(name: str, params: dict, sample_time: float, duration: float | None, robots: tuple) -> Hashable | None:
    """The key of a path, or None for parameters that are not plain JSON (not kept then)."""
    try:
        text = json.dumps(params, sort_keys=True, allow_nan=False)
    except (TypeError, ValueError):
        return None
    return (name, text, sample_time, duration, robots)


def checked_path(key: Hashable | None, build: Callable[[], Trajectory]) -> Trajectory:
    """The path of `key`, built (and checked) by `build` unless a checked one is kept."""
    if key is None:
        return build()
    with _lock:
        path = _paths.get(key)
        if path is not None:
            _paths.move_to_end(key)
            return path
    path = build()  # raises for a path out of reach: nothing is kept
    with _lock:
        _paths[key] = path
        _paths.move_to_end(key)
        while len(_paths) > MAX_PATHS:
            _paths.popitem(last=False)
    return path
