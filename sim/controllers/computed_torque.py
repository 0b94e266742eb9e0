"""`computed_torque`: computed-torque control in its reference-trajectory form, with observer-PD's observer.

τ(k) = M_q(ψ_ref) (ψ''_ref + K_D ê' + K_P ê) + n(ψ_ref, ψ'_ref): the textbook controller for
parallel robots, which the paper does not compare against. ê, ê' are observer-PD's estimates of the
error and its rate (Eq. 11, gains L_P, L_D); M_q is the joint-space inertia and n the bias torques
(Coriolis and centrifugal, gravity, the actuators' friction) of the controller's model of the robot,
both along the reference, so that a scenario computes them once for all its individuals (K × 6 × 6
values: `sim.controllers.tracks`). Where the model is the plant and the loop tracks, the outer loop
is a double integrator per joint, ê'' = -K_D ê' - K_P ê: K_P = ω², K_D = 2ζω.
"""

from __future__ import annotations

from . import observer_pd
from .base import Controller, Track


def law(s):
    """τ = M_q (ψ''_ref + K_D ê' + K_P ê) + n, then the observer's update."""
    g = s.gains
    acceleration = s.let(
        "acceleration", s.track["psi_dd_ref"] + g["K_D"] * s.state["e_hat_rate"] + g["K_P"] * s.state["e_hat"]
    )
    u = s.times(s.track["inertia"], acceleration) + s.track["bias"]
    return u, observer_pd.observe(s)


CONTROLLER = Controller(
    name="computed_torque",
    title="computed torque",
    gains={
        "K_P": "stiffness of the outer loop, ω² [1/s²]",
        "K_D": "damping of the outer loop, 2ζω [1/s]",
        "L_P": observer_pd.GAINS["L_P"],
        "L_D": observer_pd.GAINS["L_D"],
    },
    states=observer_pd.STATES,
    law=law,
    # a decade around where three GA seeds' best gains landed in a wide box (benchmarks/computed_torque.py,
    # docs/model.md "Computed torque: its box and beside model-based")
    boxes={"": {"K_P": (2.25, 3.3), "K_D": (0.85, 1.9), "L_P": (5.15, 6.2), "L_D": (2.55, 3.6)}},
    loop_gains=("K_P", "K_D"),
    tracks={
        "inertia": Track((6, 6), "M_q(ψ_ref), the model robot's joint-space inertia along the reference [kg·m²]"),
        "psi_dd_ref": Track((6,), "ψ''_ref, the joint accelerations of the reference [rad/s²]"),
        "bias": Track((6,), "n(ψ_ref, ψ'_ref), the model robot's bias torques along the reference [N·m]"),
    },
)
