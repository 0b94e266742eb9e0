"""The margins' curves a report draws: the disk margin against frequency at the worst pose, the
disk margin along the path, and python-control's multi-loop disk margin at the worst pose.

Every number but python-control's is `sim.margins.curves.disk_margin_curves`' (the margins' own
frozen plant, loop, grid, sensitivity and μ bound, at each pose and frequency rather than the worst
`sim.margins.loop_margins` keeps). python-control (`control.disk_margins`, which calls SLICOT's
AB13MD through slycot for a MIMO loop) is the independent check of the multi-loop bound: it is
handed the same discrete loop L = lag · z⁻ᵈ · K · P at the worst pose (`LoopParts`) as a
state-space system.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping

import numpy as np

from sim.margins import LoopParts, disk_margin_curves
from sim.margins.disk import disk_gain_db

__all__ = ["Curves", "margin_curves", "python_control_margin"]


@dataclasses.dataclass(frozen=True)
class Curves:
    """omega: (F,) [rad/s] the margins' grid; joint_alpha: (F, 6) [1] each loop's disk margin
    1/|S_jj - 1/2| at the worst pose; multi_alpha: (F,) [1] the multi-loop bound 1/μ̄(S - I/2) there;
    control_alpha: (F,) [1] python-control's multi-loop disk margin there (None: not available, with
    `control_note` saying why); times: (P,) [s] the frozen poses; path_alpha: (P, 6) [1] each loop's
    disk margin at each pose, the minimum over the grid; worst_pose: the index into times."""

    omega: np.ndarray
    joint_alpha: np.ndarray
    multi_alpha: np.ndarray
    control_alpha: np.ndarray | None
    control_note: str
    times: np.ndarray
    path_alpha: np.ndarray
    worst_pose: int

    @property
    def control_margin(self) -> float | None:
        """python-control's multi-loop disk margin α at the worst pose (min over the grid)."""
        return None if self.control_alpha is None else float(np.min(self.control_alpha))

    @property
    def control_gain_db(self) -> float | None:
        return None if self.control_alpha is None else float(disk_gain_db(self.control_margin))


def margin_curves(
    scenario, gains: Mapping[str, np.ndarray], *, pose_step: float, worst_time: float | None
) -> Curves | None:
    """The curves of one gain set `gains` (name -> (6,) per-joint SI) on `scenario`'s linearised loop,
    frozen every `pose_step` [s]; the worst pose the one at `worst_time` [s] (the reported margin's).
    None for a loop unstable at some pose, which has no margins."""
    one = {name: np.asarray(value, dtype=float)[None, :] for name, value in gains.items()}
    found = disk_margin_curves(scenario, one, pose_step=pose_step, at_time=worst_time)
    if found is None:
        return None
    control_alpha, note = python_control_margin(found.loop, found.omega)
    return Curves(
        found.omega,
        found.joint_alpha,
        found.multi_alpha,
        control_alpha,
        note,
        found.times,
        found.path_alpha,
        found.pose,
    )


def _state_space_loop(control, loop: LoopParts):
    """L = lag · z⁻ᵈ · K · P of `loop` as a python-control system."""
    ts = loop.sample_time
    sensor = np.hstack([np.eye(6), np.zeros((6, 6))])
    plant = control.ss(loop.Phi, loop.Gamma, sensor, np.zeros((6, 6)), dt=ts)
    A, B, C, D = loop.A, loop.B, loop.C, loop.D
    L = (control.ss(A, B, C, D, dt=ts) if A.shape[0] else control.ss([], [], [], D, dt=ts)) * plant
    if loop.delay:
        n = 6 * loop.delay
        shift_A = np.zeros((n, n))
        shift_A[6:, :-6] = np.eye(n - 6)
        shift_B = np.zeros((n, 6))
        shift_B[:6] = np.eye(6)
        shift_C = np.zeros((6, n))
        shift_C[:, -6:] = np.eye(6)
        L = L * control.ss(shift_A, shift_B, shift_C, np.zeros((6, 6)), dt=ts)
    if loop.lag:
        a = loop.lag
        L = control.ss(a * np.eye(6), a * (1 - a) * np.eye(6), np.eye(6), (1 - a) * np.eye(6), dt=ts) * L
    return L


def python_control_margin(loop: LoopParts, omega: np.ndarray) -> tuple[np.ndarray | None, str]:
    """(python-control's multi-loop disk margin α per frequency of `omega` (F,) [rad/s] of `loop` (one
    pose's `LoopParts`), a note): None with the reason where python-control or slycot is missing."""
    try:
        import control
        import slycot  # noqa: F401 - control.disk_margins needs it for a MIMO loop
    except ImportError as exc:
        return None, f"python-control with slycot is not installed ({exc.name})"
    L = _state_space_loop(control, loop)
    with warnings.catch_warnings():
        # python-control warns of frequencies above Nyquist for discrete systems; the grid ends at π/T_s
        warnings.simplefilter("ignore")
        alpha, _, _ = control.disk_margins(L, omega, returnall=True)
    version = getattr(control, "__version__", "?")
    return np.asarray(alpha, dtype=float), f"python-control {version} (disk_margins, SLICOT AB13MD μ upper bound)"
