"""What a scenario and a path accept, without numpy: the measurement's limits, each path kind's
parameters with their defaults, and each path parameter's shape, unit and sane range.

Defined here once and imported by the plant (`sim.scenario`, `sim.trajectories`) and by the job
spec (`workers.spec`), whose JSON schema and checks are these very numbers. Pure Python, like
`sim.names`: the spec and the command line read it without paying for numpy.
"""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = [
    "MAX_NOISE_STD",
    "MAX_ENCODER_RESOLUTION",
    "MAX_DELAY_SAMPLES",
    "SEED_MAX",
    "HOME_POSE",
    "ParameterRange",
    "PATH_PARAMETERS",
    "PATH_KINDS",
    "PATH_LENGTH",
    "path_kinds_taking",
]

MAX_NOISE_STD = 0.5
"""[rad] largest sensor noise std: beyond it the measured angle is not a measurement (the study of
docs/results.md needs σ up to about 0.2 rad to reach the paper's error magnitudes)."""

MAX_ENCODER_RESOLUTION = 0.1
"""[rad] coarsest encoder accepted (about 6°, 63 levels a turn): beyond it the value is a typo."""

MAX_DELAY_SAMPLES = 1000
"""Longest measurement delay accepted, in samples (1 s at the default T_s)."""

SEED_MAX = 2**32 - 1
"""Largest seed of a generator a scenario, a path or a job may name (numpy's seeds are unsigned 32-bit here)."""

HOME_POSE = (0.0, 0.0, 0.85, 0.0, 0.0, 0.0)
"""Home pose X0 [m, m, m, rad, rad, rad]: every leg reaches it (`sim.kinematics.HOME` is this as an array)."""

_POSE = "(x, y, z, roll, pitch, yaw) [m, m, m, rad, rad, rad]"
_LENGTH = 100.0  # [m] no hexarot, nor any of its paths, is larger


class ParameterRange(NamedTuple):
    """A parameter: its shape (() a number, (6,) a pose-like 6-vector, (3, 3) a matrix), the sane
    range a job spec accepts (`low` < or ≤ value ≤ `high`; beyond it a value is a typo, and the
    plant's arithmetic would overflow), what it is with its unit, and whether it is a whole
    number. What a path also needs (a positive duration, a cut-off below Nyquist, a path in reach)
    is `sim.trajectories`' check."""

    shape: tuple[int, ...]
    low: float
    high: float
    meaning: str
    open_low: bool = False
    integer: bool = False


PATH_PARAMETERS: dict[str, ParameterRange] = {
    "amplitude": ParameterRange((6,), 0.0, _LENGTH, f"peak displacement per axis {_POSE}"),
    "frequency": ParameterRange((), 0.0, 1e3, "frequency [Hz]", open_low=True),
    "duration": ParameterRange((), 0.0, 1e9, "the path's length [s]", open_low=True),
    "center": ParameterRange((6,), -_LENGTH, _LENGTH, f"the pose the path is centred on (random: starts at) {_POSE}"),
    "radius": ParameterRange((), 0.0, _LENGTH, "radius [m]"),
    "length": ParameterRange((), 0.0, _LENGTH, "length along x [m]"),
    "turns": ParameterRange((), 0.0, 1e3, "number of turns"),
    "edge": ParameterRange((), 0.0, _LENGTH, "edge [m]"),
    "segment_time": ParameterRange((), 0.0, 1e9, "time per edge [s]; the path lasts 4× this", open_low=True),
    "cutoff": ParameterRange((), 0.0, 1e4, "low-pass cut-off [Hz], at most the Nyquist frequency", open_low=True),
    "order": ParameterRange((), 3, 12, "the Butterworth filter's order", integer=True),
    "seed": ParameterRange((), 0, SEED_MAX, "the path's own seed", integer=True),
}
"""Every path parameter of any kind, by name: one meaning and range wherever a kind takes it."""

PATH_KINDS: dict[str, dict[str, float | int | tuple[float, ...]]] = {
    "sine": {
        "amplitude": (0.04, 0.06, 0.04, math.radians(5), math.radians(2), math.radians(2)),
        "frequency": 3.0,
        "duration": 2.0,
        "center": HOME_POSE,
    },
    "spiral": {"radius": 0.10, "length": 0.30, "turns": 3.0, "duration": 2.0, "center": HOME_POSE},
    "square": {"edge": 0.20, "segment_time": 0.5, "center": HOME_POSE},
    "random": {
        "amplitude": (0.05, 0.05, 0.04, math.radians(5), math.radians(4), math.radians(5)),
        "cutoff": 3.0,
        "order": 8,
        "duration": 10.0,
        "seed": 1,
        "center": HOME_POSE,
    },
}
"""Each path kind (`sim.names.TRAJECTORIES` is their names, in this order): its parameters, each a
name of `PATH_PARAMETERS`, with their defaults (SI, angles in rad)."""

PATH_LENGTH: dict[str, tuple[str, float]] = {kind: ("duration", 1.0) for kind in PATH_KINDS} | {
    "square": ("segment_time", 4.0)
}
"""Per kind, the parameter that sets its length and the factor: the path lasts factor × parameter [s]."""


def path_kinds_taking(name: str) -> tuple[str, ...]:
    """The kinds that take the path parameter `name`, in `PATH_KINDS`' order."""
    return tuple(kind for kind, parameters in PATH_KINDS.items() if name in parameters)
