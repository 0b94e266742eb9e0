"""The controllers, one module each, in their canonical order: the order of `sim.names.CONTROLLERS`, of
the job spec's `Controller` enum and of the compiled kernel's controller codes.

To add a controller: its module beside these (a `Controller` named `CONTROLLER`: see
`sim.controllers.base`), a line here, and, if its law reads a new per-sample input, that input's
computation in `sim.controllers.tracks`; then regenerate the kernel
(`python -m sim.engines.compiled.generate`). Pure Python, like the modules it lists.
"""

from __future__ import annotations

from ..errors import InvalidParameter
from . import computed_torque, fic, model_based, observer_pd, pid
from .base import Controller

__all__ = ["REGISTRY", "controller"]

REGISTRY: dict[str, Controller] = {
    module.CONTROLLER.name: module.CONTROLLER for module in (pid, fic, observer_pd, model_based, computed_torque)
}
"""Controller name -> its declaration, in the canonical order."""


def controller(name: str) -> Controller:
    """The declaration of the controller `name`; raises `InvalidParameter` (field "controller") for another name."""
    try:
        return REGISTRY[name]
    except (KeyError, TypeError):
        raise InvalidParameter("controller", f"must be one of {', '.join(map(repr, REGISTRY))}, got {name!r}") from None
