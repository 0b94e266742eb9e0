"""The four joint controllers of the paper, discrete at the sample time, batched over a population.

Each controller acts per joint on the measured error e(k) = ψ_ref(k) - ψ_measured(k), arrays
(N, 6) [rad], and returns the commanded torque u(k) (N, 6) [N·m] before saturation. Gains are
(N, 6) arrays in SI units. Initial states: e(-1) = e(0), integrators and observer estimates 0,
the incremental FIC's u(-1) = 0 (docs/model.md, "Controllers").
"""

from __future__ import annotations

import numpy as np

from . import fuzzy
from .dynamics import gravity_torque, inverse_dynamics
from .errors import InvalidParameter
from .names import CONTROLLERS, FEEDFORWARD, FIC_FORMS
from .robot import Robot

__all__ = [
    "PID",
    "FIC",
    "ObserverPD",
    "ModelBased",
    "feedforward_torque",
    "make_controller",
]


class _Controller:
    """State arrays (N, 6) listed in `_state`; `keep` drops the individuals that left the batch.

    `control(k, e, u_prev)`: the command u(k) (N, 6) [N·m] at sample k from the measured error
    e(k) (N, 6) [rad] and the torque applied over the previous step u_prev (N, 6) [N·m].
    """

    _state: tuple[str, ...] = ()

    def __init__(self, gains: dict, sample_time: float):
        self.gains = dict(gains)
        self.dt = sample_time
        n = next(iter(gains.values())).shape[0]
        for name in self._state:
            setattr(self, name, np.zeros((n, 6)))

    def keep(self, index: np.ndarray) -> None:
        self.gains = {name: value[index] for name, value in self.gains.items()}
        for name in self._state:
            setattr(self, name, getattr(self, name)[index])

    def _previous_error(self, k, e):
        # e(-1) = e(0): no derivative kick at the first sample
        return e if k == 0 else self.e_prev


class PID(_Controller):
    """The paper's common PID: u = K_P e + K_I T_s Σ_{j≤k} e(j) + K_D (e(k) - e(k-1)) / T_s, no anti-windup."""

    _state = ("e_prev", "integral")

    def control(self, k, e, u_prev):
        g = self.gains
        e_prev = self._previous_error(k, e)
        self.integral = self.integral + e
        u = g["K_P"] * e + g["K_I"] * (self.dt * self.integral) + g["K_D"] * ((e - e_prev) / self.dt)
        self.e_prev = e
        return u


class FIC(_Controller):
    """Fuzzy control (Eqs. 14-18, Table 5): e' by Eq. 14, E = sat(S_e e) (Eq. 16), DE = sat(S_d e')
    (Eq. 17), DU from the rules (`sim.fuzzy.infer`).

    `positional`: u = S_u DU (a fuzzy PD, the default). `incremental`: Δu = S_u DU (Eq. 15) and
    u = u(k-1) + Δu, the paper's Eq. 18, where u(k-1) is the torque actually applied (after saturation).
    """

    _state = ("e_prev",)

    def __init__(self, gains, sample_time, *, form="positional"):
        if form not in FIC_FORMS:
            raise InvalidParameter("fic_form", f"must be one of {', '.join(map(repr, FIC_FORMS))}, got {form!r}")
        super().__init__(gains, sample_time)
        self.incremental = form == "incremental"

    def control(self, k, e, u_prev):
        g = self.gains
        e_prev = self._previous_error(k, e)
        E = np.clip(g["S_e"] * e, -1.0, 1.0)
        DE = np.clip(g["S_d"] * ((e - e_prev) / self.dt), -1.0, 1.0)
        self.e_prev = e
        u = g["S_u"] * fuzzy.infer(E, DE)
        return u_prev + u if self.incremental else u


class ObserverPD(_Controller):
    """A linear observer of the error and its rate (Eq. 11), then a PD on the estimate (u_c of Eq. 10).

    ê(k+1) = ê(k) + T_s (ê'(k) + L_D (e(k) - ê(k))), ê'(k+1) = ê'(k) + T_s L_P (e(k) - ê(k));
    u_c(k) = K_P ê(k) + K_D ê'(k), from the estimate before its update with e(k) (the paper's sign
    convention is the opposite one: docs/model.md, "Decisions and deviations").
    """

    _state = ("e_hat", "e_hat_rate")

    def control(self, k, e, u_prev):
        g = self.gains
        u = g["K_P"] * self.e_hat + g["K_D"] * self.e_hat_rate
        innovation = e - self.e_hat
        self.e_hat = self.e_hat + self.dt * (self.e_hat_rate + g["L_D"] * innovation)
        self.e_hat_rate = self.e_hat_rate + self.dt * (g["L_P"] * innovation)
        return u


class ModelBased(ObserverPD):
    """The paper's model-based controller, Eq. 10: u(k) = u_ID(k) + u_c(k), observer-PD plus feedforward.

    feedforward: (K, 6) [N·m], u_ID at every sample from `feedforward_torque`. It depends on the
    reference and the controller's model of the robot, not on the gains, so a scenario computes
    it once for all its individuals.
    """

    def __init__(self, gains, sample_time, *, feedforward: np.ndarray):
        if np.ndim(feedforward) != 2 or np.shape(feedforward)[1] != 6:
            raise InvalidParameter(
                "feedforward", f"must be a (K, 6) array of torques, got shape {np.shape(feedforward)}"
            )
        super().__init__(gains, sample_time)
        self.feedforward = feedforward

    def control(self, k, e, u_prev):
        return super().control(k, e, u_prev) + self.feedforward[k]


def feedforward_torque(model: Robot, kind: str, X, Xd, Xdd) -> np.ndarray:
    """u_ID of Eq. 10 along a reference path, from the controller's model of the robot.

    kind "gravity" (the paper's): gravity_torque(model, X_ref(t_k)), the gravity terms of Eq. 8;
    "full": inverse_dynamics(model, X_ref, X_ref', X_ref'') at t_k. X, Xd, Xdd: (K, 6) the
    reference pose, rates and accelerations [m, rad | m/s, rad/s | m/s², rad/s²] -> (K, 6) [N·m].
    """
    if kind == "gravity":
        return gravity_torque(model, X)
    if kind == "full":
        return inverse_dynamics(model, X, Xd, Xdd)
    raise InvalidParameter("feedforward", f"must be one of {', '.join(map(repr, FEEDFORWARD))}, got {kind!r}")


def make_controller(
    controller: str,
    gains: dict,
    sample_time: float,
    *,
    fic_form: str = "positional",
    feedforward: np.ndarray | None = None,
):
    """A fresh controller for a batch. gains: name -> (N, 6) [SI]; sample_time [s]; fic_form for
    `fic`; feedforward (K, 6) [N·m] for `model_based` (see `ModelBased`). Raises
    `InvalidParameter` for a name outside `CONTROLLERS`."""
    if controller == "pid":
        return PID(gains, sample_time)
    if controller == "fic":
        return FIC(gains, sample_time, form=fic_form)
    if controller == "observer_pd":
        return ObserverPD(gains, sample_time)
    if controller == "model_based":
        return ModelBased(gains, sample_time, feedforward=feedforward)
    raise InvalidParameter("controller", f"must be one of {', '.join(map(repr, CONTROLLERS))}, got {controller!r}")
