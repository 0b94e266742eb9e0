"""What the store hands out: history rows, results and job records (their states: `workers.spec.states`).

These are the public shapes the HTTP service turns into responses; the SQLAlchemy tables of
`workers.store.models` never leave the store. Gains are per joint, in SI units: each gain name maps to
its six values, joints 1…6 in order. Floats are exact: JSON's shortest float repr round-trips
float64, so a stored cost equals the simulated one bit for bit.
"""

from __future__ import annotations

import dataclasses
from datetime import datetime

from pydantic import BaseModel, ConfigDict
from typing_extensions import TypeAliasType

from .jobspec import JobSpec
from .margins import GainDrift, LoopMargins
from .states import JobStatus
from .types import Engine, Gains

__all__ = [
    "ConstraintViolation",
    "HistoryRow",
    "SimulatedFigures",
    "TuningResult",
    "ValidationResult",
    "FrontPoint",
    "JobWarning",
    "Job",
    "WorkerSeen",
]


ConstraintViolation = TypeAliasType("ConstraintViolation", dict[str, float | None])
"""A gain set's constraint violations: constraint name -> max(0, value − limit) in its unit (null
where not finite); empty without constraints."""


class _Record(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class HistoryRow(_Record):
    """One generation of a job's optimiser (generation 1 is the initial population).

    The best so far is the individual the optimiser ranks first (feasible ones before infeasible
    ones, then by objective; for a pareto job the front's point of lowest J). evaluations:
    individuals evaluated so far (simulated, or proved infeasible by a GA's margin bound);
    best_cost: the best's J (Eq. 12, aggregated over a robust job's scenarios; for the paper's
    objective it never rises once the best is feasible, see `feasible`);
    mean_cost, median_cost: J over this generation's simulated individuals that did not diverge
    (null if all diverged); n_diverged: how many of them diverged; best_gains: the best's gains,
    name -> six per-joint SI values; elapsed_s [s]: compute time of the job so far, summed over its
    attempts (the only field that differs between two runs of one spec).

    objective_value: what the optimiser minimised, of the best (J; J + w·E for a weighted
    objective; its J for a pareto job); validation_cost: the best's mean J over the validation
    seeds (null without validation); front_size, hypervolume, best_effort: for a pareto job, the
    non-dominated front's size, its hypervolume (pymoo's, against the spec's
    `objective.reference_point`) and its lowest E (null for other jobs).

    feasible: whether the best meets every constraint (true for a job without constraints; null in
    rows written before revision 0006). Until a first feasible individual appears, the best is the
    least infeasible one (the smallest constraint violation), whatever its J: best_cost may rise
    then, and when `feasible` turns true; from then on the best is the best feasible one.
    """

    # `feasible` defaults to null for the rows and cached histories written before it existed; a
    # response always carries it, so the document marks it required like every other field
    model_config = ConfigDict(extra="forbid", frozen=True, json_schema_serialization_defaults_required=True)

    generation: int
    evaluations: int
    best_cost: float
    mean_cost: float | None
    median_cost: float | None
    n_diverged: int
    best_gains: Gains
    elapsed_s: float
    objective_value: float
    validation_cost: float | None
    front_size: int | None
    hypervolume: float | None
    best_effort: float | None
    feasible: bool | None = None


class ValidationResult(_Record):
    """The best individual re-simulated on the validation seeds (nominal plant): noise_seeds; costs,
    J (Eq. 12) on each [SI]; mean: their mean; gap: mean − the tuning cost (positive: worse on
    noise it was not tuned on)."""

    noise_seeds: list[int]
    costs: list[float]
    mean: float
    gap: float


class SimulatedFigures(_Record):
    """What the simulation of one individual gives under its job's spec (docs/model.md, "Tuning goals").

    cost: J (Eq. 12) [SI], aggregated over a robust job's scenarios; e_ms (Eq. 13) [deg²],
    aggregated alike, null if it diverged; diverged: on any scenario; torque_peak, torque_rms: (6,)
    [N·m], each joint's worst scenario; effort: E, the mean squared applied torque over τ_ref,
    aggregated (null if it diverged or τ_ref is undefined); saturation: the share of samples with
    a clipped joint, worst scenario (null where not computed); objective_value: what the optimiser
    minimised (J, J + w·E, or J of a pareto job); feasible: every constraint met (true without
    constraints); constraint_violation: name -> max(0, value − limit) in the constraint's unit
    (null where not finite); scenario_costs: J on each tuning scenario, in the order of the set.
    """

    cost: float
    e_ms: float | None
    diverged: bool
    torque_peak: list[float]
    torque_rms: list[float]
    effort: float | None
    saturation: float | None
    objective_value: float
    feasible: bool
    constraint_violation: ConstraintViolation
    scenario_costs: list[float]


class TuningResult(SimulatedFigures):
    """A finished job's best individual (the best of `HistoryRow`): its `SimulatedFigures` and
    gains: name -> six per-joint SI values; at_bound: variables that ended within 1 % of the box
    width of a bound; engine; spec_hash; validation: its validation (null when off); margins: the
    stability margins of its gains' linearised loop on the nominal scenario (`LoopMargins`);
    drift: its J and e_MS on the nominal plant under a drift of the loop gains and of the delay
    (`GainDrift`). Both null in results stored before they were computed."""

    # margins and drift default to null for the results stored before them; a response always
    # carries them, so the document marks them required like every other field
    model_config = ConfigDict(extra="forbid", frozen=True, json_schema_serialization_defaults_required=True)

    gains: Gains
    at_bound: list[str]
    engine: Engine
    spec_hash: str
    validation: ValidationResult | None
    margins: LoopMargins | None = None
    drift: GainDrift | None = None

    @classmethod
    def from_stored(cls, data: dict) -> TuningResult:
        """A result as stored, also one stored before spec version 2 (its job had the paper's
        objective, one scenario, no constraints and no validation; effort and saturation were not
        computed)."""
        if "objective_value" not in data:
            data = {
                **data,
                "effort": None,
                "saturation": None,
                "objective_value": data["cost"],
                "feasible": True,
                "constraint_violation": {},
                "scenario_costs": [data["cost"]],
                "validation": None,
            }
        return cls.model_validate(data)


class FrontPoint(_Record):
    """A point of a pareto job's non-dominated front: cost J [SI] and effort E of its gains, e_ms
    [deg²], gains (name -> six per-joint SI values), torque_peak and torque_rms (6,) [N·m], the
    worst scenario's, saturation (null where not computed), margins: its gains' stability margins
    (`LoopMargins`), computed once for the front of the job's last generation (null in the fronts
    of the generations before, and of jobs finished before margins were computed)."""

    model_config = ConfigDict(extra="forbid", frozen=True, json_schema_serialization_defaults_required=True)

    cost: float
    effort: float
    e_ms: float | None
    gains: Gains
    torque_peak: list[float]
    torque_rms: list[float]
    saturation: float | None
    margins: LoopMargins | None = None


class JobWarning(_Record):
    """Something a job's owner should know that does not stop the job: `code`, a stable name to
    match on (such as "torque_above_max"); `message`, one sentence for people. Set at submission
    (the checks of `workers.tuning.validation`) and appended by the worker when the job finishes."""

    code: str
    message: str


@dataclasses.dataclass(frozen=True, kw_only=True)
class Job:
    """A job as stored. Times are UTC. `attempts` counts claims (a resumed job has more than one);
    of them, `store_faults` were interrupted by a store fault (the job resumed from its checkpoint;
    they are not bounded) and `lost_leases` ended with their lease expired, their worker dead
    (bounded by HEXAROT_MAX_ATTEMPTS); the others were handed back at a worker's clean shutdown,
    or are the one running or that ended the job.
    `generations` is the number of generations recorded so far and `latest` the last of their
    history rows (None before the first: its best cost and gains are the job's progress);
    `provenance` (package, numpy, pymoo and Python versions, robot digests) is set when a worker
    first starts the job. `warnings`: the `JobWarning`s of its submission, then those its worker
    appended when it finished (empty when none)."""

    id: int
    status: JobStatus
    spec: JobSpec
    spec_hash: str
    priority: int
    attempts: int
    cancel_requested: bool
    generations: int
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None
    lease_owner: str | None
    lease_expires_at: datetime | None
    error: str | None
    result: TuningResult | None
    provenance: dict | None
    latest: HistoryRow | None = None
    store_faults: int = 0
    lost_leases: int = 0
    warnings: tuple[JobWarning, ...] = ()


@dataclasses.dataclass(frozen=True, kw_only=True)
class WorkerSeen:
    """A worker process as the store last saw it (UTC): `last_heartbeat_at` is its latest claim
    attempt or lease renewal, `job_id` the job it held then (None: idle). A worker that stops
    cleanly removes its row; one that was killed keeps it, its heartbeat growing old."""

    name: str
    started_at: datetime
    last_heartbeat_at: datetime
    job_id: int | None
