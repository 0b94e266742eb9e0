"""`pid`: the paper's common PID, discrete at T_s, no anti-windup."""

from __future__ import annotations

from .base import Controller


def law(s):
    """u = K_P e + K_I T_s Σ_{j≤k} e(j) + K_D (e(k) - e(k-1)) / T_s, with e(-1) = e(0)."""
    g, e = s.gains, s.e
    e_previous = s.first(e, s.state["e_prev"])
    integral = s.let("integral", s.state["integral"] + e)
    u = g["K_P"] * e + g["K_I"] * (s.dt * integral) + g["K_D"] * ((e - e_previous) / s.dt)
    return u, {"e_prev": e, "integral": integral}


CONTROLLER = Controller(
    name="pid",
    title="PID",
    gains={
        "K_P": "proportional gain [N·m/rad]",
        "K_I": "integral gain [N·m/(rad·s)]",
        "K_D": "derivative gain [N·m·s/rad]",
    },
    states={"e_prev": "e(k-1) [rad]", "integral": "Σ_{j≤k} e(j) [rad]"},
    law=law,
    boxes={"": {"K_P": (3.0, 6.5), "K_I": (0.0, 8.0), "K_D": (1.0, 4.1)}},
    loop_gains=("K_P", "K_I", "K_D"),
    paper=True,
)
