"""`lazy_property`: `functools.cached_property` without Python 3.11's lock.

Python 3.11's `cached_property` holds one lock per property for every instance of the class while
it computes a value, so two threads building the reference paths of two different scenarios wait
for each other (3.12 dropped that lock). Here the first value computed is stored; two threads that
ask at once may both compute it, which is harmless for the pure functions of frozen objects it
serves (both values are equal, and either is kept).
"""

from __future__ import annotations

from typing import Any

__all__ = ["lazy_property"]


class lazy_property:  # noqa: N801 - named like the decorator it replaces
    """A value computed from the instance on first access and kept in its `__dict__`."""

    def __init__(self, func):
        self.func = func
        self.name = func.__name__
        self.__doc__ = func.__doc__

    def __set_name__(self, _owner, name: str) -> None:
        self.name = name

    def __get__(self, instance, _owner=None) -> Any:
        if instance is None:
            return self
        # a non-data descriptor: once the value is in the instance's `__dict__`, it is found first
        value = self.func(instance)
        return instance.__dict__.setdefault(self.name, value)
