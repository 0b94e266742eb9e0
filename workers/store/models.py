"""The job store's tables (SQLAlchemy 2.0 declarative models); the migrations create exactly these.

- jobs: one row per submitted spec: its state, lease, counters, result and provenance; the
  counters of store faults and lost leases came with revision 0004.
- generations: one row per finished generation of a job, (job_id, generation) unique, so a
  generation can never be written twice; `attempt` says which claim wrote it.
- checkpoints: the GA state after a job's last finished generation, written in the same
  transaction as that generation's row.
- idempotency_keys: a client's key for a submission, the hash of what it submitted and the job it
  made (revision 0002), so a repeated request finds its job across service restarts and processes.
- workers: one row per live worker process, touched at every claim and heartbeat (revision 0002).
- fronts: a pareto job's non-dominated front after its last finished generation, written in the
  same transaction as that generation's row (revision 0003, with the generations' objective value,
  validation cost, front size, hypervolume and lowest effort).
- generations.feasible (revision 0006): whether the generation's best meets every constraint
  (null for the rows written before it).
- jobs.warnings (revision 0005): a job's `workers.spec.records.JobWarning`s as a JSON list, set at
  submission and appended to when it finishes; `[]` when none.
Times are stored as naive UTC (the same on SQLite and PostgreSQL) and read back as aware UTC.
"""

from __future__ import annotations

import dataclasses
from datetime import UTC, datetime

from sqlalchemy import (
    JSON,
    Boolean,
    CheckConstraint,
    DateTime,
    Double,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    MetaData,
    String,
    Text,
    TypeDecorator,
)
from sqlalchemy.dialects.postgresql import JSONB
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

from ..spec.states import JobStatus

__all__ = [
    "Base",
    "JobRow",
    "GenerationRow",
    "CheckpointRow",
    "IdempotencyKeyRow",
    "WorkerRow",
    "FrontRow",
    "UTCDateTime",
    "WARNINGS_JSON",
    "Transition",
]

# named constraints, so that migrations can name them on every backend
NAMING = {
    "ix": "ix_%(table_name)s_%(column_0_N_name)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class UTCDateTime(TypeDecorator):
    """An aware UTC datetime, stored naive UTC so both backends compare the same values."""

    impl = DateTime
    cache_ok = True

    def process_bind_param(self, value, dialect):
        if value is None:
            return None
        if value.tzinfo is None:
            raise ValueError("UTCDateTime needs an aware datetime")
        return value.astimezone(UTC).replace(tzinfo=None)

    def process_result_value(self, value, dialect):
        return None if value is None else value.replace(tzinfo=UTC)


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING)


# jsonb on PostgreSQL, whose json type has no equality: a column default (and Alembic's comparison
# of it with the models') needs one
WARNINGS_JSON = JSON().with_variant(JSONB(), "postgresql")

_STATUSES = ", ".join(f"'{status.value}'" for status in JobStatus)


class JobRow(Base):
    __tablename__ = "jobs"
    __table_args__ = (
        CheckConstraint(f"status IN ({_STATUSES})", name="status"),
        Index("ix_jobs_claim", "status", "priority", "created_at"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    spec: Mapped[dict] = mapped_column(JSON, nullable=False)
    spec_hash: Mapped[str] = mapped_column(String(64), nullable=False, index=True)
    status: Mapped[str] = mapped_column(String(16), nullable=False)
    priority: Mapped[int] = mapped_column(Integer, nullable=False)
    attempts: Mapped[int] = mapped_column(Integer, nullable=False)  # claims so far; also the write fence
    releases: Mapped[int] = mapped_column(Integer, nullable=False)  # claims handed back at a clean shutdown
    # claims a store fault interrupted: the job resumed from its checkpoint (no bound: `workers.store.faults`)
    store_faults: Mapped[int] = mapped_column(Integer, nullable=False, server_default="0")
    # claims whose lease expired before they ended (their worker died): bounded by max_attempts
    lost_leases: Mapped[int] = mapped_column(Integer, nullable=False, server_default="0")
    cancel_requested: Mapped[bool] = mapped_column(Boolean, nullable=False)
    lease_owner: Mapped[str | None] = mapped_column(String(255))
    lease_expires_at: Mapped[datetime | None] = mapped_column(UTCDateTime())
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), nullable=False)
    started_at: Mapped[datetime | None] = mapped_column(UTCDateTime())
    finished_at: Mapped[datetime | None] = mapped_column(UTCDateTime())
    error: Mapped[str | None] = mapped_column(Text)
    result: Mapped[dict | None] = mapped_column(JSON)
    provenance: Mapped[dict | None] = mapped_column(JSON)
    # revision 0005: [{"code", "message"}, ...]; the default fills the jobs stored before it
    warnings: Mapped[list] = mapped_column(WARNINGS_JSON, nullable=False, server_default="[]")


@dataclasses.dataclass(frozen=True)
class Transition:
    """A move of a job from `source` to `target`, for an UPDATE of `jobs`: `where(table)` is the
    condition that the row is in `source`, `values` sets `target`. Making one raises `ValueError`
    unless `JobStatus` allows the move, so every writer of a job's state is built from its table."""

    source: JobStatus
    target: JobStatus

    def __post_init__(self):
        self.source.check_move(self.target)

    def where(self, table=JobRow):
        """`table.status = source`; `table` is `JobRow` or an alias of it."""
        return table.status == self.source.value

    @property
    def values(self) -> dict[str, str]:
        return {"status": self.target.value}


class GenerationRow(Base):
    __tablename__ = "generations"

    job_id: Mapped[int] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"), primary_key=True)
    generation: Mapped[int] = mapped_column(Integer, primary_key=True)
    attempt: Mapped[int] = mapped_column(Integer, nullable=False)
    evaluations: Mapped[int] = mapped_column(Integer, nullable=False)
    best_cost: Mapped[float] = mapped_column(Double, nullable=False)
    mean_cost: Mapped[float | None] = mapped_column(Double)
    median_cost: Mapped[float | None] = mapped_column(Double)
    n_diverged: Mapped[int] = mapped_column(Integer, nullable=False)
    best_gains: Mapped[dict] = mapped_column(JSON, nullable=False)
    elapsed_s: Mapped[float] = mapped_column(Double, nullable=False)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), nullable=False)
    # revision 0003: always written (the migration filled older rows with their best cost, the
    # paper's objective); nullable only so that SQLite adds the column without rebuilding the table
    objective_value: Mapped[float | None] = mapped_column(Double)
    validation_cost: Mapped[float | None] = mapped_column(Double)
    front_size: Mapped[int | None] = mapped_column(Integer)
    hypervolume: Mapped[float | None] = mapped_column(Double)
    best_effort: Mapped[float | None] = mapped_column(Double)
    # revision 0006: whether the generation's best meets every constraint; null in rows written before
    feasible: Mapped[bool | None] = mapped_column(Boolean)


class CheckpointRow(Base):
    __tablename__ = "checkpoints"

    job_id: Mapped[int] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"), primary_key=True)
    generation: Mapped[int] = mapped_column(Integer, nullable=False)
    attempt: Mapped[int] = mapped_column(Integer, nullable=False)
    state: Mapped[bytes] = mapped_column(LargeBinary, nullable=False)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), nullable=False)


class IdempotencyKeyRow(Base):
    __tablename__ = "idempotency_keys"

    key: Mapped[str] = mapped_column(String(255), primary_key=True)
    request_hash: Mapped[str] = mapped_column(String(64), nullable=False)  # of the spec as submitted, before its seed
    # deleting a job forgets its key: a repeat of the request then makes a new job
    job_id: Mapped[int] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"), nullable=False, index=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), nullable=False)


class WorkerRow(Base):
    __tablename__ = "workers"

    name: Mapped[str] = mapped_column(String(255), primary_key=True)  # `workers.runtime.worker.worker_name()`
    started_at: Mapped[datetime] = mapped_column(UTCDateTime(), nullable=False)
    last_heartbeat_at: Mapped[datetime] = mapped_column(UTCDateTime(), nullable=False)
    # the job it holds; a job is deleted only when finished, and then no worker should point at it
    job_id: Mapped[int | None] = mapped_column(ForeignKey("jobs.id", ondelete="SET NULL"))


class FrontRow(Base):
    __tablename__ = "fronts"

    job_id: Mapped[int] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"), primary_key=True)
    generation: Mapped[int] = mapped_column(Integer, nullable=False)
    attempt: Mapped[int] = mapped_column(Integer, nullable=False)
    points: Mapped[list] = mapped_column(JSON, nullable=False)  # `workers.spec.records.FrontPoint`s, sorted by cost
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), nullable=False)
