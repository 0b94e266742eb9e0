"""What a job's paths ask of the actuators, found at submission: warnings, not refusals.

The inverse dynamics along a reference path (`sim.dynamics.inverse_dynamics`, friction included)
is the torque a perfect controller would apply on that plant. Where its peak exceeds the plant's
τ_max, the actuators saturate on the path whatever the gains, so the job is worth a second look;
it still runs (a tuned controller may track well enough clipped), so this is a `JobWarning`.
"""

from __future__ import annotations

import math
import threading
import weakref
from collections.abc import Iterable

import numpy as np

import sim
from sim.dynamics import inverse_dynamics

from ..spec.records import JobWarning

__all__ = ["TORQUE_ABOVE_MAX", "peak_torque", "torque_warnings"]

TORQUE_ABOVE_MAX = "torque_above_max"
"""The code of the warning that a path's inverse dynamics need more than τ_max."""


# path -> plant -> its peak: a path and a robot are immutable and shared by the submissions that
# ask for the same (`sim._paths`, the spec's cache of robots), and the inverse dynamics of the
# default path cost 25 ms, more than the rest of a submission's checks; kept while both live
_peaks: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_lock = threading.Lock()


def peak_torque(scenario: sim.Scenario) -> tuple[float, int, float]:
    """(peak |τ| [N·m], its joint 1…6, its time [s]) of the inverse dynamics along the scenario's
    reference path on its plant. The path must be checked for reach (`scenario.reference`)."""
    path, robot = scenario.reference, scenario.robot
    with _lock:
        known = _peaks.get(path, {}).get(robot)
    if known is not None:
        return known
    tau = np.abs(inverse_dynamics(robot, path.X, path.Xd, path.Xdd))  # (K, 6) [N·m]
    k, joint = np.unravel_index(int(np.argmax(tau)), tau.shape)
    peak = (float(tau[k, joint]), int(joint) + 1, float(path.t[k]))
    with _lock:
        _peaks.setdefault(path, weakref.WeakKeyDictionary())[robot] = peak
    return peak


def torque_warnings(labelled: Iterable[tuple[str, sim.Scenario]]) -> list[JobWarning]:
    """One warning per (path, plant) whose inverse dynamics exceed the plant's τ_max, in order.

    `labelled`: (what to call the path in the message, such as "the spiral path", its scenario);
    scenarios that differ only by their noise seed share one path and plant and are checked once.
    """
    out, seen, kept = [], set(), []
    for label, scenario in labelled:
        kept.append(scenario)  # alive until the end, so that no id of a path or robot is reused meanwhile
        key = (id(scenario.reference), id(scenario.robot))
        tau_max = scenario.robot.tau_max
        if key in seen or not math.isfinite(tau_max):
            continue
        seen.add(key)
        peak, joint, time = peak_torque(scenario)
        if peak > tau_max:
            out.append(
                JobWarning(
                    code=TORQUE_ABOVE_MAX,
                    message=(
                        f"{label} needs {peak:.4g} N·m at joint {joint} at t = {time:.4g} s by its inverse "
                        f"dynamics, above tau_max = {tau_max:.4g} N·m: the actuators saturate there whatever the gains"
                    ),
                )
            )
    return out
