"""Checks of scalar inputs shared by the package's boundaries (trajectories, scenarios).

Each returns the checked value as a plain Python number or raises `InvalidParameter` naming the field.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InvalidParameter

MAX_SAMPLE_TIME = 0.1
"""Largest accepted sample time [s]: coarser sampling would not describe the default paths."""

WHOLE_SAMPLES_RTOL = 1e-9
"""How close a duration must be to a whole number of samples, relative."""


def whole_samples(duration: float, sample_time: float, field: str) -> int:
    """K = duration / T_s, which must be a whole number of samples (to 1e-9 relative)."""
    K = round(duration / sample_time)
    if K < 1 or abs(K * sample_time - duration) > WHOLE_SAMPLES_RTOL * duration:
        raise InvalidParameter(
            field,
            f"{duration!r} s is not a whole number of samples of {sample_time!r} s "
            f"(to within {WHOLE_SAMPLES_RTOL:g} relative)",
        )
    return K


def number(value, field: str) -> float:
    """A finite real number (not a bool), as a float."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidParameter(field, f"must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise InvalidParameter(field, f"must be finite, got {value!r}")
    return value


def positive(value, field: str) -> float:
    """A finite number > 0, as a float."""
    value = number(value, field)
    if value <= 0.0:
        raise InvalidParameter(field, f"must be > 0, got {value!r}")
    return value


def checked_sample_time(value, field: str = "sample_time") -> float:
    """A control period T_s [s] in (0, MAX_SAMPLE_TIME]."""
    value = positive(value, field)
    if value > MAX_SAMPLE_TIME:
        raise InvalidParameter(field, f"must be <= {MAX_SAMPLE_TIME} s, got {value!r}")
    return value
