"""The names of the plant's choices: controllers and their gains, FIC forms, trajectories, engines.

Each list is defined here once and imported wherever it is needed (the plant itself, the job
spec's JSON schema, the command line's help). This module is pure Python (it imports only
`sim.errors` and `sim.parameters`), so a client that only needs the names (the `hexarot-tune`
CLI) does not pay for numpy or numba.
"""

from __future__ import annotations

from .errors import InvalidParameter
from .parameters import PATH_KINDS

__all__ = [
    "CONTROLLERS",
    "FIC_FORMS",
    "GAINS",
    "TRAJECTORIES",
    "ENGINES",
    "FEEDFORWARD",
    "INTEGRATORS",
    "gain_names",
]

CONTROLLERS = ("pid", "fic", "observer_pd", "model_based")
"""The four controllers of the paper; `model_based` is observer-PD plus the feedforward (Eq. 10)."""

FIC_FORMS = ("positional", "incremental")
"""positional: a fuzzy PD (the default); incremental: the paper's fuzzy PI, u(k) = u(k-1) + S_u DU (Eq. 18)."""

GAINS = {
    "pid": ("K_P", "K_I", "K_D"),
    "fic": ("S_e", "S_d", "S_u"),
    "observer_pd": ("K_P", "K_D", "L_P", "L_D"),
    "model_based": ("K_P", "K_D", "L_P", "L_D"),
}
"""Per controller, its gains in their canonical order (the order of a tuning job's variables)."""

TRAJECTORIES = tuple(PATH_KINDS)
"""The reference path kinds of `sim.trajectories`: sine, spiral, square, random (their parameters: `sim.parameters`)."""

ENGINES = ("numpy", "compiled")
"""numpy: the readable reference closed loop; compiled: the numba kernel (the default)."""

FEEDFORWARD = ("gravity", "full")
"""The model-based controller's feedforward: the paper's gravity torque, or the full inverse dynamics."""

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
