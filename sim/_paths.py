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
from typing import Any

from .trajectories import Trajectory

__all__ = ["checked_path", "Kept", "MAX_PATHS"]

MAX_PATHS = 32
"""Paths kept, the most recently used (the default spiral is 2,000 samples: about 0.4 MB)."""


class Kept:
    """Values built once per key and shared by whoever asks for the same key, the `size` most recently
    used kept. The lock is held for the dictionary's operations only, never while a value is built; a
    build that raises keeps nothing. A key of None is not kept (built each time)."""

    def __init__(self, size: int):
        self.size = size
        self._values: collections.OrderedDict[Hashable, Any] = collections.OrderedDict()
        self._lock = threading.Lock()

    def peek(self, key: Hashable) -> Any | None:
        """The value kept for `key`, or None: nothing is built."""
        with self._lock:
            return self._values.get(key)

    def get(self, key: Hashable | None, build: Callable[[], Any]) -> Any:
        if key is None:
            return build()
        with self._lock:
            value = self._values.get(key)
            if value is not None:
                self._values.move_to_end(key)
                return value
        value = build()
        with self._lock:
            self._values[key] = value
            self._values.move_to_end(key)
            while len(self._values) > self.size:
                self._values.popitem(last=False)
        return value


_paths = Kept(MAX_PATHS)


def path_key(name: str, params: dict, sample_time: float, duration: float | None, robots: tuple) -> Hashable | None:
    """The key of a path, or None for parameters that are not plain JSON (not kept then)."""
    try:
        text = json.dumps(params, sort_keys=True, allow_nan=False)
    except (TypeError, ValueError):
        return None
    return (name, text, sample_time, duration, robots)


def checked_path(key: Hashable | None, build: Callable[[], Trajectory]) -> Trajectory:
    """The path of `key`, built (and checked) by `build` unless a checked one is kept (a path out of
    reach raises in `build`: nothing is kept)."""
    return _paths.get(key, build)
