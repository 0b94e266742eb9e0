"""Thread pools that survive a fork: `ThreadPool`, a `ThreadPoolExecutor` made anew in a forked child.

`hexarot-tune worker --concurrency N` forks its processes from a fork server that has run one
generation of a tiny job (`workers.runtime.preload`), which may have started a pool's threads. A
thread does not survive a fork, but the executor copied into the child still counts it as an idle
worker, so a task submitted there would wait for it forever. Each `ThreadPool` therefore replaces its
executor in a forked child (`os.register_at_fork`), before the child runs anything.
"""

from __future__ import annotations

import os
import weakref
from concurrent.futures import Future, ThreadPoolExecutor

__all__ = ["ThreadPool"]

_POOLS: weakref.WeakSet = weakref.WeakSet()


class ThreadPool:
    """`ThreadPoolExecutor(max_workers, thread_name_prefix=name)`'s `submit` and `map`, made anew in a
    forked child (module docstring)."""

    def __init__(self, max_workers: int, name: str):
        self._max_workers, self._name = max_workers, name
        self._executor = ThreadPoolExecutor(max_workers=max_workers, thread_name_prefix=name)
        _POOLS.add(self)

    def submit(self, function, /, *args, **keywords) -> Future:
        return self._executor.submit(function, *args, **keywords)

    def map(self, function, *iterables):
        return self._executor.map(function, *iterables)

    def _renew(self) -> None:
        self._executor = ThreadPoolExecutor(max_workers=self._max_workers, thread_name_prefix=self._name)


def _after_fork_in_child() -> None:
    for pool in list(_POOLS):
        pool._renew()


os.register_at_fork(after_in_child=_after_fork_in_child)
