"""The four joint controllers, discrete at the sample time, batched over a population.

Each controller acts per joint on the measured error e(k) = ψ_ref(k) - ψ_measured(k), arrays
(N, 6) [rad], and returns the commanded torque u(k) (N, 6) [N·m] before saturation. Gains are
(N, 6) arrays in SI units. Initial states: e(-1) = e(0), integrators and observer estimates 0,
the incremental FIC's u(-1) = 0. `model_based` is the observer-PD law here; the simulator adds the
inverse-dynamics feedforward, which does not depend on the gains.
"""

from __future__ import annotations

import numpy as np

from . import fuzzy
from .names import CONTROLLERS, FIC_FORMS, gain_names

__all__ = ["CONTROLLERS", "FIC_FORMS", "gain_names", "make_controller"]


class _Controller:
    """State arrays (N, 6) listed in `_state`; `keep` drops the individuals that left the batch."""

    _state: tuple[str, ...] = ()

    def __init__(self, gains: dict, sample_time: float):
        self.gains = dict(gains)
        self.dt = sample_time
        n = next(iter(gains.values())).shape[0]
        for name in self._state:
            setattr(self, name, np.zeros((n, 6)))
        self.started = False

    def keep(self, index: np.ndarray) -> None:
        self.gains = {name: value[index] for name, value in self.gains.items()}
        for name in self._state:
            setattr(self, name, getattr(self, name)[index])

    def _previous_error(self, e):
        # e(-1) = e(0): no derivative kick at the first sample
        if not self.started:
            self.started = True
            return e
        return self.e_prev


class PID(_Controller):
    """u = K_P e + K_I T_s Σ_{j≤k} e(j) + K_D (e(k) - e(k-1)) / T_s, no anti-windup."""

    _state = ("e_prev", "integral")

    def control(self, e, u_prev):
        g = self.gains
        e_prev = self._previous_error(e)
        self.integral = self.integral + e
        u = g["K_P"] * e + g["K_I"] * (self.dt * self.integral) + g["K_D"] * ((e - e_prev) / self.dt)
        self.e_prev = e
        return u


class FIC(_Controller):
    """Fuzzy control (Eqs. 14-18, Table 5): E = sat(S_e e), DE = sat(S_d e'), DU from the rules.

    `positional`: u = S_u DU (a fuzzy PD, the default). `incremental`: u = u(k-1) + S_u DU, the
    paper's Eq. 18, where u(k-1) is the torque actually applied (after saturation).
    """

    _state = ("e_prev",)

    def __init__(self, gains, sample_time, *, form="positional"):
        super().__init__(gains, sample_time)
        self.incremental = form == "incremental"

    def control(self, e, u_prev):
        g = self.gains
        e_prev = self._previous_error(e)
        E = np.clip(g["S_e"] * e, -1.0, 1.0)
        DE = np.clip(g["S_d"] * ((e - e_prev) / self.dt), -1.0, 1.0)
        self.e_prev = e
        u = g["S_u"] * fuzzy.infer(E, DE)
        return u_prev + u if self.incremental else u


class ObserverPD(_Controller):
    """A linear observer of the error and its rate, then a PD on the estimate (Eqs. 10-11).

    ê(k+1) = ê(k) + T_s (ê'(k) + L_D (e(k) - ê(k))), ê'(k+1) = ê'(k) + T_s L_P (e(k) - ê(k));
    u_c(k) = K_P ê(k) + K_D ê'(k), from the estimate before its update with e(k).
    """

    _state = ("e_hat", "e_hat_rate")

    def control(self, e, u_prev):
        g = self.gains
        u = g["K_P"] * self.e_hat + g["K_D"] * self.e_hat_rate
        innovation = e - self.e_hat
        self.e_hat = self.e_hat + self.dt * (self.e_hat_rate + g["L_D"] * innovation)
        self.e_hat_rate = self.e_hat_rate + self.dt * (g["L_P"] * innovation)
        return u


def make_controller(controller: str, gains: dict, sample_time: float, *, fic_form: str = "positional"):
    """A fresh controller for a batch. gains: name -> (N, 6) [SI]; sample_time [s]."""
    if controller == "pid":
        return PID(gains, sample_time)
    if controller == "fic":
        return FIC(gains, sample_time, form=fic_form)
    return ObserverPD(gains, sample_time)
