"""The names of the plant's choices and what a job may set them to, without numpy: controllers and
their gains, FIC forms, trajectories (each kind's parameters, defaults and sane ranges), engines, and
the measurement's limits.

Each list is defined here once and imported wherever it is needed (the plant itself, the job
spec's JSON schema, the command line's help); the controllers' lists are read from their
declarations (`sim.controllers.registry`). This module is pure Python (it imports only `sim.errors`,
the controllers' pure-Python declarations and `math`), so a client that only needs the names (the
`hexarot-tune` CLI) does not pay for numpy or numba.
"""

from __future__ import annotations

import math

from .controllers.registry import REGISTRY
from .errors import InvalidParameter

__all__ = [
    "CONTROLLERS",
    "PAPER_CONTROLLERS",
    "FIC_FORMS",
    "GAINS",
    "DEFAULT_BOXES",
    "TRAJECTORIES",
    "ENGINES",
    "FEEDFORWARD",
    "INTEGRATORS",
    "gain_names",
    "MAX_NOISE_STD",
    "MAX_ENCODER_RESOLUTION",
    "MAX_DELAY_SAMPLES",
    "MAX_MARGIN_DELAY_SAMPLES",
    "SEED_MAX",
    "HOME_POSE",
    "ParameterRange",
    "PATH_PARAMETERS",
    "PATH_KINDS",
    "PATH_LENGTH",
    "WAYPOINT_COLUMNS",
    "MAX_WAYPOINTS",
    "path_kinds_taking",
]

CONTROLLERS = tuple(REGISTRY)
"""The controllers: the paper's four (pid, fic, observer_pd, model_based = observer-PD plus the feedforward
of Eq. 10), then computed_torque; one module each in `sim.controllers`."""

PAPER_CONTROLLERS = tuple(name for name, definition in REGISTRY.items() if definition.paper)
"""The four controllers the paper compares, in `CONTROLLERS`' order: pid, fic, observer_pd, model_based."""

FIC_FORMS = REGISTRY["fic"].forms
"""positional: a fuzzy PD (the default); incremental: the paper's fuzzy PI, u(k) = u(k-1) + S_u DU (Eq. 18)."""

GAINS = {name: definition.gain_names for name, definition in REGISTRY.items()}
"""Per controller, its gains in their canonical order (the order of a tuning job's variables)."""

DEFAULT_BOXES = {
    (name, form): definition.box(form) for name, definition in REGISTRY.items() for form in definition.forms or ("",)
}
"""Per (controller, form or ""), the default search box of each gain, (lo, hi) log10 of the SI gain, in its
gains' order (docs/model.md, "Tuning: the GA and its search boxes")."""


ENGINES = ("numpy", "compiled")
"""numpy: the readable reference closed loop; compiled: the numba kernel (the default)."""

FEEDFORWARD = ("gravity", "full")
"""The model-based controller's feedforward: the paper's gravity torque, or the full inverse dynamics
(`sim.controllers.tracks`)."""

INTEGRATORS = ("rk4",)
"""One classical RK4 step per sample."""


def gain_names(controller: str) -> tuple[str, ...]:
    """The gain names a controller takes, in their canonical order."""
    try:
        return GAINS[controller]
    except KeyError:
        raise InvalidParameter(
            "controller", f"must be one of {', '.join(map(repr, CONTROLLERS))}, got {controller!r}"
        ) from None


# ------------------------------------------------------------------ what a job may set them to
MAX_NOISE_STD = 0.5
"""[rad] largest sensor noise std: beyond it the measured angle is not a measurement (the study of
docs/results.md searches σ up to 0.1 rad; its tuned errors come closest to the paper's below it)."""

MAX_ENCODER_RESOLUTION = 0.1
"""[rad] coarsest encoder accepted (about 6°, 63 levels a turn): beyond it the value is a typo."""

MAX_DELAY_SAMPLES = 1000
"""Longest measurement delay accepted, in samples (1 s at the default T_s)."""

MAX_MARGIN_DELAY_SAMPLES = 50
"""Longest measurement delay, in samples, whose linearised loops `sim.margins` checks: the loop's
state grows by six per sample of delay (and by up to 200 samples more while the delay margin is
sought), and its eigenvalue checks are cubic in that size: at 50 samples a front of a few points
takes seconds, at MAX_DELAY_SAMPLES one gain set took minutes and gigabytes."""

SEED_MAX = 2**32 - 1
"""Largest seed of a generator a scenario, a path or a job may name (numpy's seeds are unsigned 32-bit here)."""

HOME_POSE = (0.0, 0.0, 0.85, 0.0, 0.0, 0.0)
"""Home pose X0 [m, m, m, rad, rad, rad]: every leg reaches it (`sim.kinematics.HOME` is this as an array)."""

_POSE = "(x, y, z, roll, pitch, yaw) [m, m, m, rad, rad, rad]"
_LENGTH = 100.0  # [m] no hexarot, nor any of its paths, is larger


class ParameterRange:
    """A parameter: its shape (() a number, (6,) a pose-like 6-vector, (3, 3) a matrix, (-1, 7) rows
    of seven numbers, as many as the parameter allows), the sane
    range a job spec accepts (`low` < or ≤ value ≤ `high`; beyond it a value is a typo, and the
    plant's arithmetic would overflow), what it is with its unit, and whether it is a whole
    number. What a path also needs (a positive duration, a cut-off below Nyquist, a path in reach)
    is `sim.trajectories`' check."""

    # a plain class, not a NamedTuple: `typing` and a generated tuple class would cost the command
    # line's start-up (its help reads this module) more than the rest of the module
    __slots__ = ("shape", "low", "high", "meaning", "open_low", "integer")

    def __init__(
        self,
        shape: tuple[int, ...],
        low: float,
        high: float,
        meaning: str,
        open_low: bool = False,
        integer: bool = False,
    ):
        self.shape, self.low, self.high, self.meaning = shape, low, high, meaning
        self.open_low, self.integer = open_low, integer

    def __repr__(self) -> str:
        fields = ", ".join(f"{name}={getattr(self, name)!r}" for name in self.__slots__)
        return f"{type(self).__name__}({fields})"


WAYPOINT_COLUMNS = ("t", "x", "y", "z", "roll", "pitch", "yaw")
"""The columns of a waypoint, [s, m, m, m, rad, rad, rad]: its time and the pose there (docs/model.md)."""

MAX_WAYPOINTS = 5000
"""Most waypoints a path may have (its spec stays under a megabyte of JSON); the fewest is 2."""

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
    "waypoints": ParameterRange(
        (-1, 7),
        -1e9,
        1e9,
        f"rows [{', '.join(WAYPOINT_COLUMNS)}] [s, m, m, m, rad, rad, rad], 2 to {MAX_WAYPOINTS:,}, times "
        "strictly increasing from 0, the last a whole number of samples",
    ),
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
    # no default path: the waypoints are the user's; the duration defaults to the last waypoint's time
    "waypoints": {"waypoints": None, "duration": None},
}
"""Each path kind of `sim.trajectories`: its parameters, each a name of `PATH_PARAMETERS`, with their
defaults (SI, angles in rad; None: none, see the kind)."""

TRAJECTORIES = tuple(PATH_KINDS)
"""The reference path kinds of `sim.trajectories`: sine, spiral, square, random, waypoints."""

PATH_LENGTH: dict[str, tuple[str, float]] = {kind: ("duration", 1.0) for kind in PATH_KINDS} | {
    "square": ("segment_time", 4.0)
}
"""Per kind, the parameter that sets its length and the factor: the path lasts factor × parameter [s]."""


def path_kinds_taking(name: str) -> tuple[str, ...]:
    """The kinds that take the path parameter `name`, in `PATH_KINDS`' order."""
    return tuple(kind for kind, parameters in PATH_KINDS.items() if name in parameters)
