"""The controllers' laws on a population: the numpy engine's controllers, one `BatchController` per batch.

Each controller acts per joint on the measured error e(k) = ψ_ref(k) - ψ_measured(k), arrays (N, 6)
[rad], and returns the commanded torque u(k) (N, 6) [N·m] before the lag and the clip. Gains are
(N, 6) arrays in SI units. Its law is the one of its module (`sim.controllers.base`), run here on
arrays; initial states 0, e(-1) = e(0), the incremental FIC's u(-1) = 0 (docs/model.md, "Controllers").
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .. import fuzzy
from ..errors import InvalidParameter
from .base import Controller, Sample
from .registry import controller as declaration

__all__ = [
    "BatchController",
    "make_controller",
    "checked_form",
    "PID",
    "FIC",
    "ObserverPD",
    "ModelBased",
    "ComputedTorque",
]


class _Arrays(Sample):
    """A law's sample k on (N, 6) arrays; a track's value is its row k, (6,) or (6, 6)."""

    __slots__ = ("k",)

    def __init__(self, k, e, u_prev, dt, gains, state, track, form):
        self.k, self.e, self.u_prev, self.dt = k, e, u_prev, dt
        self.gains, self.state, self.track, self.form = gains, state, track, form

    def first(self, at_start, later):
        return at_start if self.k == 0 else later

    def clip(self, value, limit):
        return np.clip(value, -limit, limit)

    def fuzzy(self, E, DE):
        return fuzzy.infer(E, DE)

    def times(self, matrix, vector):
        rows = []
        for i in range(matrix.shape[0]):
            total = matrix[i, 0] * vector[..., 0]
            for j in range(1, matrix.shape[1]):
                total = total + matrix[i, j] * vector[..., j]
            rows.append(total)
        return np.stack(rows, axis=-1)

    def let(self, name, value):
        return value


class BatchController:
    """A controller's law on a batch of N individuals, one sample at a time.

    definition: the controller's declaration; gains: name -> (N, 6) [SI]; sample_time T_s [s];
    form: one of its forms ("" or the first for the default); tracks: name -> (K, 6) or (K, 6, 6),
    each of its tracks at every sample (`sim.controllers.tracks`). Its state: name -> (N, 6) in `state`.
    """

    def __init__(
        self,
        definition: Controller,
        gains: Mapping[str, np.ndarray],
        sample_time: float,
        *,
        form: str = "",
        tracks: Mapping[str, np.ndarray] | None = None,
    ):
        self.definition = definition
        self.gains = {name: gains[name] for name in definition.gains}
        self.dt = sample_time
        self.form = checked_form(definition, form)
        self.tracks = _checked_tracks(definition, tracks or {})
        n = next(iter(self.gains.values())).shape[0]
        self.state = {name: np.zeros((n, 6)) for name in definition.states}

    def control(self, k: int, e: np.ndarray, u_prev: np.ndarray) -> np.ndarray:
        """The command u(k) (N, 6) [N·m] at sample k from the measured error e(k) (N, 6) [rad] and the torque
        applied over the previous step u_prev (N, 6) [N·m]; the state moves on to sample k + 1."""
        track = {name: values[k] for name, values in self.tracks.items()}
        sample = _Arrays(k, e, u_prev, self.dt, self.gains, self.state, track, self.form)
        command, state = self.definition.law(sample)
        if set(state) != set(self.definition.states):
            raise AssertionError(f"{self.definition.name}'s law returned the states {sorted(state)}")
        self.state = state
        return command

    def keep(self, index: np.ndarray) -> None:
        """Keep only the individuals `index` (those still in the loop), in that order."""
        self.gains = {name: value[index] for name, value in self.gains.items()}
        self.state = {name: value[index] for name, value in self.state.items()}


def checked_form(definition: Controller, form: str) -> str:
    """`form` of a controller with forms ("" for its default), "" for one without; raises `InvalidParameter`
    (field "<name>_form", the FIC's `fic_form`) for a form it does not have."""
    if not definition.forms:
        return ""
    form = form or definition.forms[0]
    if form not in definition.forms:
        raise InvalidParameter(
            f"{definition.name}_form", f"must be one of {', '.join(map(repr, definition.forms))}, got {form!r}"
        )
    return form


def _checked_tracks(definition: Controller, tracks: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    checked = {}
    for name, track in definition.tracks.items():
        values = tracks.get(name)
        if values is None:
            raise InvalidParameter(name, f"is missing: {definition.name} reads it at every sample ({track.meaning})")
        if np.ndim(values) != 1 + len(track.shape) or np.shape(values)[1:] != track.shape:
            shape = ", ".join(("K", *map(str, track.shape)))
            raise InvalidParameter(name, f"must be a ({shape}) array ({track.meaning}), got shape {np.shape(values)}")
        checked[name] = values
    return checked


def make_controller(
    controller: str,
    gains: dict,
    sample_time: float,
    *,
    fic_form: str = "positional",
    feedforward: np.ndarray | None = None,
    tracks: Mapping[str, np.ndarray] | None = None,
) -> BatchController:
    """A fresh controller for a batch. gains: name -> (N, 6) [SI]; sample_time [s]; fic_form: the form of
    a controller with forms (the FIC's); tracks: its per-sample inputs by name (`Scenario.prepared.tracks`),
    feedforward the same as tracks={"feedforward": ...} (model_based's u_ID, (K, 6) [N·m]). Raises
    `InvalidParameter` for a name outside `CONTROLLERS`, a form outside its forms, a missing track."""
    definition = declaration(controller)
    tracks = dict(tracks or {})
    if feedforward is not None:
        tracks["feedforward"] = feedforward
    return BatchController(definition, gains, sample_time, form=fic_form, tracks=tracks)


# The classes of the paper's controllers before the laws moved into their modules, kept for their callers.
class PID(BatchController):
    """The paper's PID on a batch (`sim.controllers.pid`)."""

    def __init__(self, gains, sample_time):
        super().__init__(declaration("pid"), gains, sample_time)


class FIC(BatchController):
    """The fuzzy controller on a batch (`sim.controllers.fic`), in `form` positional or incremental."""

    def __init__(self, gains, sample_time, *, form="positional"):
        super().__init__(declaration("fic"), gains, sample_time, form=form)


class ObserverPD(BatchController):
    """Observer-PD on a batch (`sim.controllers.observer_pd`)."""

    def __init__(self, gains, sample_time):
        super().__init__(declaration("observer_pd"), gains, sample_time)


class ModelBased(BatchController):
    """The model-based controller on a batch (`sim.controllers.model_based`); feedforward (K, 6) [N·m]."""

    def __init__(self, gains, sample_time, *, feedforward):
        super().__init__(declaration("model_based"), gains, sample_time, tracks={"feedforward": feedforward})


class ComputedTorque(BatchController):
    """Computed torque on a batch (`sim.controllers.computed_torque`); tracks: its inertia, psi_dd_ref, bias."""

    def __init__(self, gains, sample_time, *, tracks):
        super().__init__(declaration("computed_torque"), gains, sample_time, tracks=tracks)
