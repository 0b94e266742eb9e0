"""One gain set's disk margins at finer grain than `loop_margins` returns them: against frequency at a
frozen pose, and along the path (each pose's minimum over the grid); and its loop at that pose as
state-space parts, for an independent check (python-control's multi-loop margin).

`loop_margins` keeps the worst over poses and frequencies; a plot needs the values at each. Every
number here is the margins' own computation: the same frozen plant, loop, grid and sensitivity, and
the same μ upper bound of the multi-loop margin (`sim.margins.disk.mu_upper`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import InvalidParameter
from .disk import mu_upper
from .frequency import grid, point_sensitivity, sweep
from .report import prepare
from .stability import spectral_radius

__all__ = ["DiskCurves", "LoopParts", "disk_margin_curves"]


class LoopParts(NamedTuple):
    """The discrete loop L = lag · z⁻ᵈ · K · P of one gain set at one frozen pose, broken at the plant's
    input: the plant x(k+1) = Phi x + Gamma τ, ψ = the first six states (Phi (12, 12), Gamma (12, 6);
    x = (δψ [rad], δψ' [rad/s]), τ [N·m]); the controller's linear form x_c(k+1) = A x_c + B e,
    u = C x_c + D e (A (n, n), B (n, 6), C (6, n), D (6, 6); e = -δψ [rad], u [N·m]); `delay` whole
    samples of measurement delay; the actuator lag y(k) = lag y(k-1) + (1 - lag) u(k) (0: none);
    sample_time [s]. With e = -δψ, L is the return ratio: S = (I + L)⁻¹."""

    Phi: np.ndarray
    Gamma: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    delay: int
    lag: float
    sample_time: float


class DiskCurves(NamedTuple):
    """omega: (F,) [rad/s] the margins' grid; joint_alpha: (F, 6) [1] each loop's disk margin
    1/|S_jj - 1/2| at the pose; multi_alpha: (F,) [1] the multi-loop bound 1/μ̄(S - I/2) there; times:
    (P,) [s] the frozen poses; path_alpha: (P, 6) [1] each loop's disk margin at each pose, the
    minimum over the grid; pose: the index into times of the pose of joint_alpha; loop: `LoopParts`
    at that pose."""

    omega: np.ndarray
    joint_alpha: np.ndarray
    multi_alpha: np.ndarray
    times: np.ndarray
    path_alpha: np.ndarray
    pose: int
    loop: LoopParts


def disk_margin_curves(scenario, gains, *, pose_step: float = 0.1, at_time: float | None = None) -> DiskCurves | None:
    """The disk margin curves of one gain set on `scenario`'s linearised loops frozen every `pose_step` [s]:
    against frequency at the frozen pose nearest `at_time` [s] (None: the first pose; the reported
    margin's `worst_time` gives its worst pose), and along the path. None for a loop unstable at some
    pose, which has no margins.

    gains: one gain set as `loop_margins` takes it ((p,) or (p, 6) [SI] in the controller's gain
    order, or a mapping name -> scalar, (6,) or (1, 6)). Raises `InvalidParameter` (field "gains")
    for more than one."""
    scenario, plant, loop, sets = prepare(None, scenario, scenario.controller, gains, pose_step)
    if sets.shape[0] != 1:
        raise InvalidParameter("gains", f"must be one gain set, got {sets.shape[0]}")
    if spectral_radius(loop).max() >= 1.0:
        return None
    omega = grid(plant.sample_time)
    swept = sweep(loop, omega, np.array([0]))
    pose = int(np.argmin(np.abs(plant.times - (at_time or 0.0))))
    S = point_sensitivity(loop, omega, np.zeros(omega.size, dtype=int), np.full(omega.size, pose))
    joint_alpha = 1.0 / np.abs(np.einsum("fii->fi", S) - 0.5)
    multi_alpha = 1.0 / mu_upper(S - 0.5 * np.eye(6))
    A, B, C, D = (part[0, pose if part.shape[1] > 1 else 0] for part in loop.forms)
    parts = LoopParts(
        plant.Phi[pose].copy(), plant.Gamma[pose].copy(), A, B, C, D, loop.delay, loop.lag, plant.sample_time
    )
    return DiskCurves(omega, joint_alpha, multi_alpha, plant.times.copy(), swept.disk[0], pose, parts)
