"""`observer_pd`: a linear observer of the error and its rate (Eq. 11), then a PD on the estimate (u_c of Eq. 10).

ê(k+1) = ê(k) + T_s (ê'(k) + L_D (e(k) - ê(k))), ê'(k+1) = ê'(k) + T_s L_P (e(k) - ê(k));
u_c(k) = K_P ê(k) + K_D ê'(k), from the estimate before its update with e(k) (the paper's sign
convention is the opposite one: docs/model.md, "Decisions and deviations"). On its own the
observer is stable iff T_s L_P < L_D < (2 + T_s² L_P / 2) / T_s.
"""

from __future__ import annotations

from .base import Controller

GAINS = {
    "K_P": "proportional gain on ê [N·m/rad]",
    "K_D": "derivative gain on ê' [N·m·s/rad]",
    "L_P": "observer gain of the rate estimate [1/s²]",
    "L_D": "observer gain of the error estimate [1/s]",
}
STATES = {"e_hat": "ê, the error's estimate [rad]", "e_hat_rate": "ê', its rate's estimate [rad/s]"}
BOX = {"K_P": (4.5, 5.8), "K_D": (2.0, 3.5), "L_P": (5.0, 6.5), "L_D": (2.5, 3.45)}
"""The default box of docs/model.md, found on the spiral with σ = 1e-3 rad (model_based's too)."""


def observe(s) -> dict:
    """The observer's new state (ê, ê') from e(k) (Eq. 11), for the laws that estimate the error with it."""
    g, e_hat, e_hat_rate = s.gains, s.state["e_hat"], s.state["e_hat_rate"]
    innovation = s.let("innovation", s.e - e_hat)
    return {
        "e_hat": e_hat + s.dt * (e_hat_rate + g["L_D"] * innovation),
        "e_hat_rate": e_hat_rate + s.dt * (g["L_P"] * innovation),
    }


def law(s):
    """u_c = K_P ê + K_D ê', then the observer's update."""
    g = s.gains
    u = g["K_P"] * s.state["e_hat"] + g["K_D"] * s.state["e_hat_rate"]
    return u, observe(s)


CONTROLLER = Controller(
    name="observer_pd",
    title="observer-PD",
    gains=GAINS,
    states=STATES,
    law=law,
    boxes={"": BOX},
    loop_gains=("K_P", "K_D"),
    paper=True,
)
