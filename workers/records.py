"""What the store hands out: history rows, results and job records (their states: `workers.states`).

These are the public shapes the HTTP service turns into responses; the SQLAlchemy tables of
`workers.models` never leave the store. Gains are per joint, in SI units: each gain name maps to
its six values, joints 1…6 in order. Floats are exact: JSON's shortest float repr round-trips
float64, so a stored cost equals the simulated one bit for bit.
"""

from __future__ import annotations

import dataclasses
from datetime import datetime

from pydantic import BaseModel, ConfigDict

from .spec import JobSpec
from .states import JobStatus

__all__ = ["HistoryRow", "TuningResult", "Job", "WorkerSeen"]


class _Record(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class HistoryRow(_Record):
    """One generation of a job's GA (generation 1 is the initial population).

    evaluations: individuals simulated so far; best_cost: best J so far (elitism: never rises);
    mean_cost, median_cost: over this generation's simulated individuals that did not diverge
    (null if all diverged); n_diverged: how many of them diverged; best_gains: the best gains so
    far, name -> six per-joint SI values; elapsed_s [s]: compute time of the job so far, summed
    over its attempts (the only field that differs between two runs of one spec).
    """

    generation: int
    evaluations: int
    best_cost: float
    mean_cost: float | None
    median_cost: float | None
    n_diverged: int
    best_gains: dict[str, list[float]]
    elapsed_s: float


class TuningResult(_Record):
    """A finished job's best individual: cost J (Eq. 12) [SI]; e_ms (Eq. 13) [deg²], null if it
    diverged; gains: name -> six per-joint SI values; torque_peak, torque_rms: (6,) [N·m];
    at_bound: variables that ended within 1 % of the box width of a bound; engine; spec_hash."""

    cost: float
    e_ms: float | None
    diverged: bool
    gains: dict[str, list[float]]
    torque_peak: list[float]
    torque_rms: list[float]
    at_bound: list[str]
    engine: str
    spec_hash: str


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
    first starts the job."""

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


@dataclasses.dataclass(frozen=True, kw_only=True)
class WorkerSeen:
    """A worker process as the store last saw it (UTC): `last_heartbeat_at` is its latest claim
    attempt or lease renewal, `job_id` the job it held then (None: idle). A worker that stops
    cleanly removes its row; one that was killed keeps it, its heartbeat growing old."""

    name: str
    started_at: datetime
    last_heartbeat_at: datetime
    job_id: int | None
