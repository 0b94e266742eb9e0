"""The queue: claim a job, renew its lease, and write its progress, every write fenced.

Claim. One statement takes the oldest queued job of highest priority, or a running job whose
lease expired (its worker died), marks it running, counts the attempt and sets the lease:
`UPDATE jobs … WHERE id = (SELECT id … ORDER BY priority DESC, created_at, id LIMIT 1 FOR UPDATE
SKIP LOCKED) AND <still claimable> RETURNING …`, the job's checkpoint among what it returns. On
PostgreSQL the row lock with SKIP LOCKED lets concurrent workers take different jobs; SQLite
ignores the locking clause, and the statement runs in the `BEGIN IMMEDIATE` transaction of
`Store.write()`, which holds the database's write lock, so the compare-and-set cannot interleave
with another claim.

Cost. A tiny job pays for its statements' Python more than for their work in the database, so the
statements a job runs are Core statements built once (`workers.runtime.statements`), their values
bind parameters, and a job reads and writes what it can in statements it runs anyway: its checkpoint
read with the claim, its provenance set by its first fenced write, its stored warnings returned by the
fenced write of its end.

Fence. A claim's `attempt` is the job's attempt counter at claim time. Every later write of the
job (lease renewal, a generation with its checkpoint, the final state, a release) is an UPDATE
conditioned on `attempts = attempt AND status = 'running'`; a worker whose lease expired and
whose job another worker claimed (attempts went up) matches no row and gets `LeaseLost`, in the
same transaction that would have written, so nothing of it is written.

States. Every change of a job's state made here is a `Transition` (`workers.store.models`) built from
`JobStatus`'s table of allowed moves: claim (queued → running, or running → running when a lease
expired), reap (an expired running job → cancelled or failed: `reap`), finish (running → a final state)
and release (running → queued, or → cancelled when a cancel was requested).

Counters. `attempts` counts claims. A claim ends in one of four ways, each counted apart: the
job finishes; its worker hands it back at a clean shutdown (`releases`); a store fault interrupts
it (`store_faults`: the worker hands the job back once the store answers, or notes the fault
after another claim took it over); or its lease expires, its worker dead (`lost_leases`, counted
when the job is claimed again or reaped). Only lost leases are bounded (`max_attempts`): a store
outage of any length costs a job nothing but the generation it was running.

All functions take a write session (`Store.write()`) first and the rest by keyword; `now` is
aware UTC (tests pass their own clock).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from datetime import datetime, timedelta

from sqlalchemy import (
    delete,
    insert,
    update,
)
from sqlalchemy.orm import Session

from ..errors import LeaseLost
from ..spec.jobspec import JobSpec
from ..spec.records import FrontPoint, HistoryRow, JobWarning, TuningResult
from ..spec.states import JobStatus
from ..store.database import utcnow
from ..store.models import CheckpointRow, FrontRow, GenerationRow, JobRow
from .reap import reap as reap_expired
from .statements import (
    CHECKPOINTS,
    FINISH,
    FRONTS,
    HAS_QUEUED,
    INSERT_GENERATION,
    RELEASE,
    STORE_WARNINGS,
    UPSERTS,
    claim_statement,
    fence_statement,
    upsert_statement,
)

__all__ = [
    "Claim",
    "claim_next",
    "renew",
    "record_provenance",
    "record_generation",
    "load_checkpoint",
    "discard_progress",
    "finish",
    "append_warnings",
    "release",
    "release_orphans",
    "count_store_fault",
    "has_queued",
]


@dataclasses.dataclass(frozen=True, kw_only=True)
class Claim:
    """A worker's hold on a job: `attempt` fences its writes; the lease runs to `lease_expires_at`;
    `checkpoint` is the job's (generation, state) to resume from, read with the claim (None before
    its first generation)."""

    job_id: int
    attempt: int
    owner: str
    spec: JobSpec
    lease_expires_at: datetime
    checkpoint: tuple[int, bytes] | None = None


def claim_next(
    session: Session,
    *,
    owner: str,
    lease_seconds: float,
    max_attempts: int,
    now: datetime | None = None,
    reclaim_expired: bool = True,
    reap: bool = True,
) -> Claim | None:
    """Claim the next job for `owner`, or None if none is ready. See the module docstring.

    With `reclaim_expired` false, only queued jobs are claimed and expired leases are left alone
    (a worker just back from a store outage: their workers may be alive and back too). With `reap`
    false, the expired jobs that must not run again are left to a later claim's reap (they are
    never claimed meanwhile): a busy worker reaps once in a while, not at every claim.
    """
    now = now or utcnow()
    if reclaim_expired and reap:
        reap_expired(session, now=now, max_attempts=max_attempts)
    expires = now + timedelta(seconds=lease_seconds)
    row = session.execute(
        claim_statement(reclaim_expired),
        {"claim_now": now, "claim_max_attempts": max_attempts, "claim_owner": owner, "claim_expires": expires},
    ).first()
    if row is None:
        return None
    # a checkpoint's state is never null: a null generation means the job has none
    checkpoint = None if row.checkpoint_generation is None else (row.checkpoint_generation, bytes(row.checkpoint_state))
    return Claim(
        job_id=row.id,
        attempt=row.attempts,
        owner=owner,
        spec=JobSpec.model_validate(row.spec),
        lease_expires_at=expires,
        checkpoint=checkpoint,
    )


def _fence_row(
    session: Session,
    claim: Claim,
    *,
    values: dict,
    counted: tuple[str, ...] = (),
    nulled: tuple[str, ...] = (),
    warnings: bool = False,
    kept: dict | None = None,
):
    """UPDATE the claimed job if the claim still holds: `values` (column -> Python value), each of
    `counted` up by one, each of `nulled` to SQL NULL, each of `kept` (column -> Python value)
    where it is SQL NULL; returns the row of its cancel flag (and with `warnings`, its warnings).

    A claim holds only a running job: the `Transition`s whose values `finish` and `release` pass
    here start from running.
    Raises `LeaseLost` if another claim took the job or it is no longer running.
    """
    kept = kept or {}
    names, kept_names = tuple(sorted(values)), tuple(sorted(kept))
    statement = fence_statement(names, counted, nulled, warnings, kept_names)
    params = {f"fence_{name}": values[name] for name in names}
    params.update({f"fence_{name}": kept[name] for name in kept_names})
    params["fence_job"], params["fence_attempt"] = claim.job_id, claim.attempt
    row = session.execute(statement, params).first()
    if row is None:
        raise LeaseLost(f"job {claim.job_id}: attempt {claim.attempt} no longer holds the lease")
    return row


def _fence(
    session: Session,
    claim: Claim,
    *,
    values: dict,
    counted: tuple[str, ...] = (),
    nulled: tuple[str, ...] = (),
    kept: dict | None = None,
) -> bool:
    """`_fence_row`'s write; returns the job's cancel flag. Raises `LeaseLost`."""
    return bool(_fence_row(session, claim, values=values, counted=counted, nulled=nulled, kept=kept).cancel_requested)


def renew(session: Session, claim: Claim, *, lease_seconds: float, now: datetime | None = None) -> bool:
    """Extend the lease; returns whether a cancel was requested. Raises `LeaseLost`."""
    now = now or utcnow()
    return _fence(session, claim, values={"lease_expires_at": now + timedelta(seconds=lease_seconds)})


def record_provenance(session: Session, claim: Claim, *, provenance: dict) -> None:
    """Set the job's provenance if it has none yet (the first attempt's). Raises `LeaseLost`."""
    _fence(session, claim, values={"lease_owner": claim.owner}, kept={"provenance": provenance})


def record_generation(
    session: Session,
    claim: Claim,
    *,
    row: HistoryRow,
    state: bytes,
    lease_seconds: float,
    front: list[FrontPoint] | None = None,
    provenance: dict | None = None,
    now: datetime | None = None,
) -> bool:
    """Write a generation's row and the checkpoint after it (and a pareto job's front; the
    `provenance`, as `record_provenance` does), renewing the lease, in the caller's transaction.
    Returns whether a cancel was requested. Raises `LeaseLost` (nothing is written).

    The (job, generation) key makes a second write of the same generation an integrity error.
    """
    now = now or utcnow()
    # the provenance, if given, in the fenced write itself: one statement fewer
    kept = None if provenance is None else {"provenance": provenance}
    cancel = _fence(session, claim, values={"lease_expires_at": now + timedelta(seconds=lease_seconds)}, kept=kept)
    # Core statements, not the ORM unit of work: this runs once a generation, on the GA's clock
    session.execute(
        INSERT_GENERATION, {"job_id": claim.job_id, "attempt": claim.attempt, "created_at": now, **row.model_dump()}
    )
    written = {"generation": row.generation, "attempt": claim.attempt, "created_at": now}
    _replace(session, CHECKPOINTS, job_id=claim.job_id, values={**written, "state": state})
    if front is not None:
        points = [point.model_dump(mode="json") for point in front]
        _replace(session, FRONTS, job_id=claim.job_id, values={**written, "points": points})
    return cancel


def _replace(session: Session, table, *, job_id: int, values: dict) -> None:
    """Set the job's one row of `table` (its checkpoint, its front) to `values`; insert it if there is none."""
    dialect = session.get_bind().dialect.name
    if dialect in UPSERTS:
        session.execute(upsert_statement(table, dialect, tuple(sorted(values))), {"job_id": job_id, **values})
        return
    replaced = session.execute(update(table).where(table.c.job_id == job_id).values(**values))
    if replaced.rowcount == 0:
        session.execute(insert(table).values(job_id=job_id, **values))


def discard_progress(session: Session, claim: Claim) -> None:
    """Delete the job's generations, checkpoint and front, and forget its provenance, so that it
    starts again from its first generation under this software (its checkpoint cannot be resumed
    bit for bit). Raises `LeaseLost` (nothing is deleted)."""
    # SQL NULL, not JSON's null: `record_provenance` then records this attempt's
    _fence(session, claim, values={"lease_owner": claim.owner}, nulled=("provenance",))
    for table in (GenerationRow, CheckpointRow, FrontRow):
        session.execute(delete(table).where(table.job_id == claim.job_id).execution_options(synchronize_session=False))


def load_checkpoint(session: Session, job_id: int) -> tuple[int, bytes] | None:
    """(generation, state) of the job's checkpoint, or None before its first generation."""
    row = session.get(CheckpointRow, job_id, populate_existing=True)
    return None if row is None else (row.generation, row.state)


def finish(
    session: Session,
    claim: Claim,
    *,
    status: JobStatus,
    result: TuningResult | None = None,
    error: str | None = None,
    warnings: Sequence[JobWarning] = (),
    now: datetime | None = None,
) -> None:
    """End the job as succeeded (with its result), failed (with the error) or cancelled, appending
    `warnings` (what the run found, such as saturation) to those of its submission. Raises `LeaseLost`."""
    if not status.finished:
        raise ValueError(f"finish needs a final state, got {status}")
    move = FINISH[status]
    now = now or utcnow()
    fenced = _fence_row(
        session,
        claim,
        warnings=bool(warnings),
        values={
            **move.values,
            "finished_at": now,
            "lease_owner": None,
            "lease_expires_at": None,
            "result": None if result is None else result.model_dump(mode="json"),
            "error": error,
        },
    )
    if warnings:  # the fenced write returned the stored ones: no read of them
        _store_warnings(session, claim.job_id, [*fenced.warnings, *(w.model_dump(mode="json") for w in warnings)])


def append_warnings(session: Session, claim: Claim, *, warnings: Sequence[JobWarning]) -> None:
    """Append `warnings` to the running job's own, keeping those already there. Raises `LeaseLost`
    (nothing is written)."""
    # the fenced write holds the row's lock (PostgreSQL) or the database's write lock (SQLite)
    # until the warnings are written back: a read-modify-write nothing can slip into
    fenced = _fence_row(session, claim, values={"lease_owner": claim.owner}, warnings=True)
    if warnings:
        _store_warnings(session, claim.job_id, [*fenced.warnings, *(w.model_dump(mode="json") for w in warnings)])


def _store_warnings(session: Session, job_id: int, warnings: list[dict]) -> None:
    """Set the job's warnings (JSON dicts) after a fenced write of the same transaction."""
    session.execute(STORE_WARNINGS, {"warnings_job": job_id, "warnings_value": warnings})


def release(session: Session, claim: Claim, *, store_fault: bool = False) -> JobStatus:
    """Hand the job back to the queue, at a clean shutdown or (`store_fault`) once the store
    answers again after a fault interrupted the claim; the next claim resumes it. A job whose
    cancel was requested is cancelled instead. Returns the job's new state. Raises `LeaseLost`."""
    # the first fenced write locks the row (PostgreSQL) or holds the write lock (SQLite), so no
    # cancel request can slip in between reading the flag and handing the job back
    fault = ("store_faults",) if store_fault else ()
    if _fence(session, claim, values={"lease_owner": claim.owner}, counted=fault):
        finish(session, claim, status=JobStatus.CANCELLED)
        return JobStatus.CANCELLED
    handed_back = () if store_fault else ("releases",)
    _fence(
        session,
        claim,
        values={**RELEASE.values, "lease_owner": None, "lease_expires_at": None},
        counted=handed_back,
    )
    return JobStatus.QUEUED


def release_orphans(session: Session, *, owner: str) -> list[int]:
    """Hand back the running jobs leased to `owner` that it does not know it holds: claims whose
    commit went through while `owner` saw the store fail (the answer was lost). Each counts as a
    store fault. Call it only while `owner` holds no claim; returns the ids handed back."""
    rows = session.execute(
        update(JobRow)
        .where(RELEASE.where(JobRow), JobRow.lease_owner == owner)
        .values(**RELEASE.values, lease_owner=None, lease_expires_at=None, store_faults=JobRow.store_faults + 1)
        .returning(JobRow.id)
        .execution_options(synchronize_session=False)
    ).all()
    return [row.id for row in rows]


def count_store_fault(session: Session, claim: Claim) -> bool:
    """Count a store fault that interrupted `claim` after another claim took the job over (its
    lease expired meanwhile, and the takeover counted a lost lease): the lost lease becomes a
    store fault. Returns whether the job was found so."""
    moved = session.execute(
        update(JobRow)
        .where(JobRow.id == claim.job_id, JobRow.attempts > claim.attempt, JobRow.lost_leases > 0)
        .values(store_faults=JobRow.store_faults + 1, lost_leases=JobRow.lost_leases - 1)
        .execution_options(synchronize_session=False)
    )
    return moved.rowcount > 0


def has_queued(session: Session) -> bool:
    """Whether a job waits in the queue: one read an idle worker can afford every few milliseconds."""
    return session.execute(HAS_QUEUED).first() is not None
