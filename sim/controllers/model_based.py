"""`model_based`: the paper's model-based controller, Eq. 10: u(k) = u_ID(k) + u_c(k), observer-PD plus
a feedforward.

u_ID is the scenario's `feedforward` of the controller's model of the robot along the reference:
the paper's gravity torque (`gravity`, the gravity terms of Eq. 8) or the full inverse dynamics
(`full`). It depends on the reference and the model, not on the gains, so a scenario computes it
once for all its individuals (`sim.controllers.tracks`).
"""

from __future__ import annotations

from . import observer_pd
from .base import Controller, Track


def law(s):
    """u = u_c + u_ID(k), u_c observer-PD's law."""
    u, state = observer_pd.law(s)
    return u + s.track["feedforward"], state


CONTROLLER = Controller(
    name="model_based",
    title="model-based",
    gains=observer_pd.GAINS,
    states=observer_pd.STATES,
    law=law,
    boxes={"": observer_pd.BOX},
    loop_gains=("K_P", "K_D"),
    tracks={"feedforward": Track((6,), "u_ID of Eq. 10 along the reference, of the model robot [N·m]")},
    paper=True,
)
