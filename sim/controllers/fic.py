"""`fic`: the paper's fuzzy controller (Eqs. 14-18, Table 5), in its positional or incremental form.

e' by Eq. 14, E = sat(S_e e) (Eq. 16), DE = sat(S_d e') (Eq. 17), DU from the rules
(`sim.fuzzy.infer`). `positional`: u = S_u DU, a fuzzy PD (the default). `incremental`: Δu = S_u DU
(Eq. 15) and u = u(k-1) + Δu, the paper's Eq. 18, where u(k-1) is the torque actually applied
(after the clip), so the fuzzy integrator does not wind up past the actuator's limit.
"""

from __future__ import annotations

from .base import Controller

FORMS = ("positional", "incremental")
"""positional: a fuzzy PD (the default); incremental: the paper's fuzzy PI, u(k) = u(k-1) + S_u DU (Eq. 18)."""


def law(s):
    """u = S_u DU(sat(S_e e), sat(S_d (e(k) - e(k-1)) / T_s)), plus u(k-1) in the incremental form."""
    g, e = s.gains, s.e
    e_previous = s.first(e, s.state["e_prev"])
    E = s.clip(g["S_e"] * e, 1.0)
    DE = s.clip(g["S_d"] * ((e - e_previous) / s.dt), 1.0)
    u = g["S_u"] * s.fuzzy(E, DE)
    if s.form == "incremental":
        u = s.u_prev + u
    return u, {"e_prev": e}


CONTROLLER = Controller(
    name="fic",
    title="FIC",
    gains={
        "S_e": "scale of the error into E [1/rad]",
        "S_d": "scale of the error's rate into DE [s/rad]",
        "S_u": "scale of DU into the torque [N·m]",
    },
    states={"e_prev": "e(k-1) [rad]"},
    law=law,
    # the two forms differ: the incremental form is a fuzzy PI and needs other scales than the positional PD
    boxes={
        "positional": {"S_e": (0.0, 4.0), "S_d": (-3.0, 1.0), "S_u": (2.0, 5.0)},
        "incremental": {"S_e": (-1.0, 4.0), "S_d": (-4.0, 1.0), "S_u": (-2.0, 3.0)},
    },
    loop_gains=("S_u",),
    forms=FORMS,
    paper=True,
)
