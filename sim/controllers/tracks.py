"""The controllers' per-sample inputs (their tracks, `sim.controllers.base.Track`), computed from a scenario
before the loop: from the reference and the controller's model of the robot, never from the gains, so
a scenario computes them once for all its individuals (`sim.Scenario.prepared`).

One computation per track name (`COMPUTE`), whichever controllers read it: `feedforward` (u_ID of
Eq. 10, model_based's), `inertia`, `psi_dd_ref` and `bias` (computed torque's). Each takes the
model robot, the reference path and the scenario's `feedforward` option, and returns (K, 6) or
(K, 6, 6) in SI units.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ..dynamics import bias_torque, gravity_torque, inverse_dynamics, joint_space_inertia
from ..errors import InvalidParameter
from ..kinematics import jacobian, jacobian_dot_xd
from ..names import FEEDFORWARD
from ..robot import Robot
from .base import Controller
from .registry import REGISTRY

if TYPE_CHECKING:
    from ..trajectories import Trajectory

__all__ = ["COMPUTE", "feedforward_torque", "joint_accelerations", "controller_tracks"]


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


def joint_accelerations(model: Robot, X, Xd, Xdd) -> np.ndarray:
    """ψ'' = J X'' + J' X' (Eq. 4) along a path. X, Xd, Xdd: (K, 6) -> (K, 6) [rad/s²]."""
    return np.einsum("...ij,...j->...i", jacobian(model, X), Xdd) + jacobian_dot_xd(model, X, Xd)


COMPUTE: dict[str, Callable[[Robot, Trajectory, str], np.ndarray]] = {
    "feedforward": lambda model, path, kind: feedforward_torque(model, kind, path.X, path.Xd, path.Xdd),
    "inertia": lambda model, path, _kind: joint_space_inertia(model, path.X),
    "psi_dd_ref": lambda model, path, _kind: joint_accelerations(model, path.X, path.Xd, path.Xdd),
    "bias": lambda model, path, _kind: bias_torque(model, path.X, path.Xd),
}
"""Track name -> its computation (model robot, reference path, the scenario's feedforward) -> (K, *shape)."""


def controller_tracks(definition: Controller, model: Robot, path: Trajectory, *, feedforward: str) -> dict:
    """The tracks `definition`'s law reads, along `path` for the model robot `model`: name -> a read-only
    (K, 6) or (K, 6, 6) array. feedforward: the scenario's option, one of `sim.names.FEEDFORWARD`."""
    out = {}
    for name in definition.tracks:
        values = np.ascontiguousarray(COMPUTE[name](model, path, feedforward), dtype=float)
        values.flags.writeable = False
        out[name] = values
    return out


def _check_catalogue() -> None:
    # a track of one name means one thing: each has its computation, and its controllers agree on its shape
    shapes = {}
    for definition in REGISTRY.values():
        for name, track in definition.tracks.items():
            if name not in COMPUTE:
                raise AssertionError(f"{definition.name} reads the track {name!r}, which has no computation here")
            if shapes.setdefault(name, track.shape) != track.shape:
                raise AssertionError(f"the track {name!r} has two shapes, {shapes[name]} and {track.shape}")


_check_catalogue()
