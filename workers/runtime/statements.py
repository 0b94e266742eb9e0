"""The queue's SQL, built once: every statement a job's claim, progress and end run (`workers.runtime.queue`).

A tiny job pays for its statements' Python more than for their work in the database, so they are Core
statements on the tables (not the ORM entities, whose bulk machinery runs at every execution), built
once per shape, their values bind parameters; and the job's state changes are `Transition`s.
"""

from __future__ import annotations

import functools

from sqlalchemy import (
    Integer,
    String,
    and_,
    bindparam,
    case,
    func,
    insert,
    literal_column,
    null,
    or_,
    select,
    update,
)
from sqlalchemy.dialects import postgresql, sqlite

from ..spec.states import JobStatus
from ..store.models import CheckpointRow, FrontRow, GenerationRow, JobRow, Transition, UTCDateTime

RUNNING = JobStatus.RUNNING.value

# Core tables, not the ORM entities: a statement on an entity goes through the ORM's bulk
# machinery at every execution, which costs more than the statement itself on a tiny job
JOBS = JobRow.__table__
GENERATIONS = GenerationRow.__table__
CHECKPOINTS = CheckpointRow.__table__
FRONTS = FrontRow.__table__

# every change of a job's state the queue makes (`JobStatus` allows each; see `Transition`)
CLAIM = Transition(JobStatus.QUEUED, JobStatus.RUNNING)
RECLAIM = Transition(JobStatus.RUNNING, JobStatus.RUNNING)  # its worker died: its lease expired
RELEASE = Transition(JobStatus.RUNNING, JobStatus.QUEUED)
# a claim's end, one per final state (`finish`)
FINISH = {status: Transition(JobStatus.RUNNING, status) for status in JobStatus if status.finished}


def claimable_where(table, *, now, max_attempts, reclaim_expired: bool):
    """The condition on `table`'s columns of a job a claim may take: queued, or (`reclaim_expired`) running with
    its lease expired before `now` and fewer than `max_attempts` lost leases."""
    if not reclaim_expired:
        return CLAIM.where(table)
    # never one the reap would finish (`reap`), so that a claim without the reap takes what it would after it
    expired = and_(
        RECLAIM.where(table),
        table.lease_expires_at < now,
        table.cancel_requested.is_(False),
        table.lost_leases + 1 < max_attempts,
    )
    return or_(CLAIM.where(table), expired)


@functools.cache
def claim_statement(reclaim_expired: bool):
    """The claim's UPDATE … RETURNING, built once, its values bind parameters (`claim_next`):
    building it costs a few milliseconds of Python, more than running it. It returns the job's
    checkpoint too (correlated subqueries: no second statement to read it)."""
    now = bindparam("claim_now", type_=UTCDateTime())
    claimable = functools.partial(
        claimable_where,
        now=now,
        max_attempts=bindparam("claim_max_attempts", type_=Integer()),
        reclaim_expired=reclaim_expired,
    )
    inner = JOBS.alias("candidate")
    candidate = (
        select(inner.c.id)
        .where(claimable(inner.c))
        .order_by(inner.c.priority.desc(), inner.c.created_at, inner.c.id)
        .limit(1)
        .with_for_update(skip_locked=True)
        .scalar_subquery()
    )
    jobs = JOBS.c

    # the outer row named in full: SQLite's RETURNING renders columns unqualified, and an
    # unqualified `id` would mean the checkpoints' own if that table ever had one
    outer_id = literal_column(f"{JOBS.name}.{jobs.id.name}", Integer())

    def checkpoint(column):
        return select(column).where(CHECKPOINTS.c.job_id == outer_id).scalar_subquery()

    return (
        update(JOBS)
        .where(jobs.id == candidate, claimable(jobs))
        .values(
            **CLAIM.values,  # the same as RECLAIM's
            attempts=jobs.attempts + 1,
            # SET sees the row as it was: a running job here is one whose lease expired
            lost_leases=jobs.lost_leases + case((RECLAIM.where(jobs), 1), else_=0),
            lease_owner=bindparam("claim_owner", type_=String()),
            lease_expires_at=bindparam("claim_expires", type_=UTCDateTime()),
            started_at=func.coalesce(jobs.started_at, now),
        )
        .returning(
            jobs.id,
            jobs.attempts,
            jobs.spec,
            checkpoint(CHECKPOINTS.c.generation).label("checkpoint_generation"),
            checkpoint(CHECKPOINTS.c.state).label("checkpoint_state"),
        )
    )


@functools.cache
def fence_statement(
    names: tuple[str, ...], counted: tuple[str, ...], nulled: tuple[str, ...], warnings: bool, kept: tuple[str, ...]
):
    """The fenced UPDATE of the claimed job (`_fence`), built once per shape: `names` set from
    bind parameters `fence_<name>`, `counted` go up by one, `nulled` become SQL NULL, `kept` set
    from theirs only where SQL NULL; it returns the cancel flag (and with `warnings`, the job's warnings)."""
    jobs = JOBS.c
    values = {name: bindparam(f"fence_{name}", type_=jobs[name].type) for name in names}
    values.update({name: func.coalesce(jobs[name], bindparam(f"fence_{name}", type_=jobs[name].type)) for name in kept})
    values.update({name: jobs[name] + 1 for name in counted})
    values.update({name: null() for name in nulled})  # SQL NULL, not JSON's null
    returned = (jobs.cancel_requested, jobs.warnings) if warnings else (jobs.cancel_requested,)
    return (
        update(JOBS)
        .where(
            jobs.id == bindparam("fence_job", type_=Integer()),
            jobs.attempts == bindparam("fence_attempt", type_=Integer()),
            jobs.status == RUNNING,
        )
        .values(values)
        .returning(*returned)
    )


INSERT_GENERATION = insert(GENERATIONS)  # its columns are the parameters it is executed with

# the job's one row of a table keyed by job_id (its checkpoint, its front), per backend
UPSERTS = {"sqlite": sqlite.insert, "postgresql": postgresql.insert}


@functools.cache
def upsert_statement(table, dialect: str, columns: tuple[str, ...]):
    """INSERT … ON CONFLICT (job_id) DO UPDATE of `columns`: one statement for either case."""
    statement = UPSERTS[dialect](table)
    return statement.on_conflict_do_update(
        index_elements=[table.c.job_id], set_={name: statement.excluded[name] for name in columns}
    )


STORE_WARNINGS = (
    update(JOBS)
    .where(JOBS.c.id == bindparam("warnings_job", type_=Integer()))
    .values(warnings=bindparam("warnings_value", type_=JOBS.c.warnings.type))
)

HAS_QUEUED = select(JOBS.c.id).where(CLAIM.where(JOBS.c)).limit(1)
