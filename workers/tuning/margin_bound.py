"""The margin constraints' check inside a job: a bound of each individual's disk margin that never
says a limit is met that the result's reported margin misses.

`constraints.disk_gain_margin_min_db` and `constraints.disk_phase_margin_min_deg` are lower limits
on the disk gain margin 20 log10((1 + α/2)/(1 - α/2)) and the disk phase margin 2 atan(α/2) of the
disk margin α, both increasing in α: so each is a least α, α_req, and the check of both is one of α
against the smaller. Each generation's individuals are checked by `sim.margins.population`'s
three stages (the grid; the refinement `loop_margins` makes; stability), on every distinct
linearised loop among the tuning scenarios and the nominal one (the noise seeds do not change the
loop; the paths, payloads and frictions do): the bound is the least over them. Where it is at or
above α_req, the reported margin (`loop_margins` on the nominal scenario, which a result carries)
is at least the bound; below α_req, the bound is the grid's value (an upper bound of the reported
margin: the miss is at least what it says), the refined one, or 0 for a loop unstable at some pose.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

import numpy as np

import sim
from sim.margins.disk import disk_gain_db, disk_phase_deg
from sim.margins.linearise import frozen_plant
from sim.margins.population import PopulationMargins

from ..spec.jobspec import JobSpec
from ..spec.names import MARGIN_CONSTRAINTS
from ..spec.records import TuningResult
from .scenarios import build_scenario

__all__ = ["MarginBound", "least_alpha", "margin_values", "with_reported_shortfall"]


def least_alpha(name: str, limit: float) -> float:
    """The least disk margin α [1] that meets the margin constraint `name` at `limit` [dB or deg]."""
    if name == "disk_gain_margin_min_db":
        ratio = 10.0 ** (limit / 20.0)
        return 2.0 * (ratio - 1.0) / (ratio + 1.0)
    if name == "disk_phase_margin_min_deg":
        return 2.0 * np.tan(np.radians(limit) / 2.0)
    raise ValueError(f"{name!r} is not a margin constraint ({', '.join(MARGIN_CONSTRAINTS)})")


def margin_values(alpha: np.ndarray) -> dict[str, np.ndarray]:
    """name -> the margin of each disk margin α (N,) [1]: the disk gain margin [dB] (inf from α = 2) and
    the disk phase margin [deg]."""
    return {"disk_gain_margin_min_db": disk_gain_db(alpha), "disk_phase_margin_min_deg": disk_phase_deg(alpha)}


def _loop_key(scenario: sim.Scenario, plant) -> bytes:
    """What makes two scenarios' linearised loops the same: the frozen plants, the controller, its form,
    the lag and the delay (not the noise)."""
    digest = hashlib.sha256()
    for part in (plant.Phi, plant.Gamma, plant.indices):
        digest.update(np.ascontiguousarray(part).tobytes())
    digest.update(repr((scenario.controller, scenario.fic_form, scenario.delay_samples)).encode())
    digest.update(repr(scenario.robot.actuator_time_constant).encode())
    return digest.digest()


def _plant_of(scenario: sim.Scenario, plants: list) -> object | None:
    """The frozen plant among `plants` ((scenario, plant) pairs) of a scenario with the same reference
    path (one object: `sim.Scenario.reference` shares a path among the scenarios that ask for the
    same), robot and sample time, which are all `frozen_plant` reads; None if there is none. A
    nominal job's tuning scenario is its spec's own scenario again, whose plant then is not
    linearised twice."""
    for seen, plant in plants:
        if (
            seen.reference is scenario.reference
            and seen.sample_time == scenario.sample_time
            and seen.robot == scenario.robot
        ):
            return plant
    return None


class MarginBound:
    """The distinct linearised loops of a job's tuning scenarios and its nominal scenario, frozen at the
    spec's `margins.pose_step`, and α_req of its margin constraints."""

    def __init__(self, spec: JobSpec, scenarios: Sequence[sim.Scenario]):
        limits = spec.constraints.limits
        self.required = min(least_alpha(name, limits[name]) for name in MARGIN_CONSTRAINTS if name in limits)
        step = spec.margins.pose_step
        loops: dict[bytes, PopulationMargins] = {}
        plants: list[tuple[sim.Scenario, object]] = []
        for scenario in (build_scenario(spec), *scenarios):
            plant = _plant_of(scenario, plants)
            if plant is None:
                plant = frozen_plant(scenario, step)
                plants.append((scenario, plant))
            key = _loop_key(scenario, plant)
            if key not in loops:
                loops[key] = PopulationMargins(scenario, pose_step=step, plant=plant)
        self.loops = tuple(loops.values())

    def alpha(self, gains: np.ndarray) -> np.ndarray:
        """The bound (N,) [1] of gains (N, G, 6) [SI per joint, the spec's gain order]: the least over the
        loops."""
        out = np.full(gains.shape[0], np.inf)
        for loop in self.loops:
            out = np.minimum(out, loop.bound(gains, self.required).alpha)
        return out


def with_reported_shortfall(spec: JobSpec, result: TuningResult) -> TuningResult:
    """`result` (with its `margins`) whose margin constraints' violations are the larger of the bound's
    and of what its reported margins miss by (an unstable loop: the whole limit), so that a result
    says by how much its own margins miss; where the bound met a limit, the reported margin meets it
    too and the violation stays 0."""
    limits = {name: limit for name, limit in spec.constraints.limits.items() if name in MARGIN_CONSTRAINTS}
    if not limits or result.margins is None:
        return result
    margins = result.margins
    reported = {
        "disk_gain_margin_min_db": np.inf if margins.disk_gain_margin_db is None else margins.disk_gain_margin_db,
        "disk_phase_margin_min_deg": margins.disk_phase_margin_deg,
    }
    violation = dict(result.constraint_violation)
    for name, limit in limits.items():
        bound = violation.get(name)
        if not bound:  # met by the bound: the reported margin meets it too
            continue
        short = limit if not margins.stable else max(0.0, limit - reported[name])
        violation[name] = max(bound, short)
    return result.model_copy(update={"constraint_violation": violation})
