"""The job store: one SQLAlchemy engine per URL, its sessions, and the persistence of jobs.

The store's engine connects as `workers.store.connections.make_engine` says: SQLite with WAL mode,
`BEGIN IMMEDIATE` write transactions and a bounded write-ahead log; PostgreSQL with a connect
timeout and TCP keepalives, and a worker's sessions (`Store.for_worker`) bounded by its lease. The
queue's claim uses `FOR UPDATE SKIP LOCKED` there (`workers.runtime.queue`).

Thread safety: a `Store` may be shared by threads (the engine pools connections); a `Session`
from `read()` or `write()` belongs to the thread that opened it. Persistence functions take the
session as their first argument and everything else by keyword, so the HTTP service can run them
in its own sessions. Driver errors are re-raised as `StoreError`, as `StoreUnavailable` when they
may pass with time (`workers.store.faults.is_transient`: the one place that decides).
"""

from __future__ import annotations

import contextlib
import functools
import threading
from collections.abc import Iterator, Sequence
from datetime import UTC, datetime

from sqlalchemy import bindparam, delete, func, insert, select, update
from sqlalchemy import exc as sa_exc
from sqlalchemy.engine import make_url
from sqlalchemy.orm import Session, aliased, sessionmaker

from ..errors import JobFinished, JobNotFinished, JobNotFound, JobNotPareto, StoreUnavailable
from ..settings import Settings, get_settings
from ..spec.jobspec import JobSpec, spec_hash, stored_json
from ..spec.records import FrontPoint, HistoryRow, Job, JobWarning, TuningResult
from ..spec.states import JobStatus
from .connections import IMMEDIATE, give_back_wal_space, is_full_disk, make_engine
from .faults import store_error
from .models import FrontRow, GenerationRow, IdempotencyKeyRow, JobRow, Transition

__all__ = [
    "Store",
    "get_store",
    "make_engine",
    "utcnow",
    "insert_job",
    "load_job",
    "load_inserted_job",
    "load_jobs",
    "load_history",
    "load_front",
    "request_cancel",
    "delete_job",
    "find_idempotency_key",
    "insert_idempotency_key",
]

# The driver's errors that `read()` and `write()` turn into `StoreError`s: the DBAPI's, and the
# pool's own when it cannot hand out a connection
_STORE_ERRORS = (sa_exc.DBAPIError, sa_exc.TimeoutError, sa_exc.DisconnectionError)

# the one change of a job's state made here (a submitted job starts queued; see `JobStatus`)
_CANCEL_QUEUED = Transition(JobStatus.QUEUED, JobStatus.CANCELLED)


def utcnow() -> datetime:
    """The current time, aware UTC (the store's clock is the workers' clock; keep hosts in sync)."""
    return datetime.now(UTC)


class Store:
    """The job store behind one SQLAlchemy URL: sessions for reading and for writing.

    Its schema is `workers.store.migrate`'s business (`upgrade(store)`, `check_schema(store)`): the
    migrations build on the store, not the store on them.
    """

    def __init__(self, url: str, *, busy_timeout_seconds: float = 30.0, worker_lease_seconds: float | None = None):
        """`busy_timeout_seconds` [s]: SQLite's busy timeout; `worker_lease_seconds` [s]: the lease of
        the worker this store serves, which bounds its PostgreSQL sessions (None: not a worker's)."""
        self.url = url
        self.engine = make_engine(
            url, busy_timeout_seconds=busy_timeout_seconds, worker_lease_seconds=worker_lease_seconds
        )
        self.backend = self.engine.dialect.name
        write_engine = self.engine.execution_options(**{IMMEDIATE: True}) if self.backend == "sqlite" else self.engine
        self._read_sessions = sessionmaker(bind=self.engine, expire_on_commit=False)
        self._write_sessions = sessionmaker(bind=write_engine, expire_on_commit=False)
        self.write_engine = write_engine
        # SQLite takes one writer at a time; its busy handler makes the others sleep and retry, in
        # naps growing to 100 ms, so under a burst of writes from this process's threads a writer
        # may sleep long after the lock is free. They queue on this lock instead (other processes
        # still meet the busy timeout). Bounded like the busy timeout: a lock not had in that time is
        # a store that cannot take the write now.
        self._writers = threading.RLock() if self.backend == "sqlite" else None
        self._writer_wait = busy_timeout_seconds

    @classmethod
    def from_settings(cls, settings: Settings | None = None) -> Store:
        """A new store for the settings' URL (default: `get_settings()`), owned by the caller."""
        settings = settings or get_settings()
        return cls(settings.database_url, busy_timeout_seconds=settings.sqlite_busy_timeout_seconds)

    @classmethod
    def for_worker(cls, settings: Settings | None = None) -> Store:
        """A new store for a worker of the settings (default: `get_settings()`), owned by the caller:
        on PostgreSQL its sessions are bounded by the lease (`connections.worker_session_options`),
        so that a worker cut off or frozen inside a transaction never holds its job past the lease."""
        settings = settings or get_settings()
        return cls(
            settings.database_url,
            busy_timeout_seconds=settings.sqlite_busy_timeout_seconds,
            worker_lease_seconds=settings.lease_seconds,
        )

    @property
    def display_url(self) -> str:
        """The URL with any password hidden, for messages and logs."""
        return make_url(self.url).render_as_string(hide_password=True)

    def __repr__(self) -> str:
        return f"Store({self.display_url!r})"

    @contextlib.contextmanager
    def read(self) -> Iterator[Session]:
        """A session for reads; its transaction is rolled back at the end.

        Raises `StoreUnavailable` for a fault that may pass (see `workers.store.faults`), else `StoreError`."""
        try:
            with self._read_sessions() as session:
                yield session
        except _STORE_ERRORS as exc:
            raise store_error(exc, doing=f"reading the job store {self.display_url}") from exc

    @contextlib.contextmanager
    def write(self) -> Iterator[Session]:
        """A session in one write transaction (BEGIN IMMEDIATE on SQLite), committed at the end.

        Raises `StoreUnavailable` for a fault that may pass (see `workers.store.faults`), else `StoreError`;
        either way nothing of the transaction is written."""
        with self._local_writer():
            try:
                with self._write_sessions.begin() as session:
                    yield session
            except _STORE_ERRORS as exc:
                if is_full_disk(exc):
                    give_back_wal_space(self.engine)
                raise store_error(exc, doing=f"writing to the job store {self.display_url}") from exc

    @contextlib.contextmanager
    def _local_writer(self) -> Iterator[None]:
        if self._writers is None:
            yield
            return
        if not self._writers.acquire(timeout=self._writer_wait):
            raise StoreUnavailable(
                f"writing to the job store {self.display_url} failed: this process's other writes held it "
                f"longer than the busy timeout ({self._writer_wait:g} s)"
            )
        try:
            yield
        finally:
            self._writers.release()

    def dispose(self) -> None:
        """Close the pooled connections (at exit, or before a process forks)."""
        self.engine.dispose()


@functools.lru_cache(maxsize=8)
def _store_for(url: str, busy_timeout_seconds: float) -> Store:
    return Store(url, busy_timeout_seconds=busy_timeout_seconds)


def get_store(settings: Settings | None = None) -> Store:
    """The process's store for the settings' URL, built once per URL and busy timeout and shared
    by every caller. `settings`: a `Settings` or a subclass of it (the service's); default
    `get_settings()`. `Store.from_settings` builds a store of one's own instead."""
    settings = settings or get_settings()
    return _store_for(settings.database_url, settings.sqlite_busy_timeout_seconds)


# ----------------------------------------------------------------------------- persistence
def insert_job(
    session: Session, *, spec: JobSpec, warnings: Sequence[JobWarning] = (), now: datetime | None = None
) -> int:
    """Store a validated spec (ga.seed set) as a queued job with the warnings of its submission
    (`workers.tuning.validation.validate_submission`); returns its id."""
    if spec.ga.seed is None:
        raise ValueError("insert_job needs a validated spec with ga.seed set (workers.validate_spec)")
    row = JobRow(
        spec=stored_json(spec),
        spec_hash=spec_hash(spec),
        status=JobStatus.QUEUED.value,
        priority=spec.priority,
        attempts=0,
        releases=0,
        cancel_requested=False,
        created_at=now or utcnow(),
        # the columns' server defaults, set here too: the row is then whole without a read back
        store_faults=0,
        lost_leases=0,
        warnings=[warning.model_dump(mode="json") for warning in warnings],
    )
    session.add(row)
    session.flush()
    return row.id


def _history_row(r: GenerationRow) -> HistoryRow:
    return HistoryRow.model_validate(r, from_attributes=True)  # the row's fields by name; its keys left out


@functools.cache
def _latest_statement():
    # built once: composing the statement costs more than the query of a job with no history
    newer = aliased(GenerationRow)
    last = select(func.max(newer.generation)).where(newer.job_id == GenerationRow.job_id).scalar_subquery()
    ids = bindparam("job_ids", expanding=True)
    return select(GenerationRow).where(GenerationRow.job_id.in_(ids), GenerationRow.generation == last)


def _latest_rows(session: Session, job_ids: list[int]) -> dict[int, HistoryRow]:
    """The last history row of each of `job_ids` that has one, in one query."""
    if not job_ids:
        return {}
    rows = session.scalars(_latest_statement(), {"job_ids": list(job_ids)}).all()
    return {r.job_id: _history_row(r) for r in rows}


def _job(row: JobRow, latest: HistoryRow | None) -> Job:
    return Job(
        id=row.id,
        status=JobStatus(row.status),
        spec=JobSpec.model_validate(row.spec),
        spec_hash=row.spec_hash,
        priority=row.priority,
        attempts=row.attempts,
        cancel_requested=row.cancel_requested,
        # generations are written in order, once each (their key is (job, generation)): the
        # last one's number is their count
        generations=0 if latest is None else latest.generation,
        created_at=row.created_at,
        started_at=row.started_at,
        finished_at=row.finished_at,
        lease_owner=row.lease_owner,
        lease_expires_at=row.lease_expires_at,
        error=row.error,
        result=None if row.result is None else TuningResult.from_stored(row.result),
        provenance=row.provenance,
        latest=latest,
        store_faults=row.store_faults,
        lost_leases=row.lost_leases,
        warnings=tuple(JobWarning.model_validate(warning) for warning in row.warnings),
    )


def load_job(session: Session, job_id: int) -> Job:
    """The job `job_id`; raises `JobNotFound`."""
    row = session.get(JobRow, job_id, populate_existing=True)
    if row is None:
        raise JobNotFound(job_id)
    return _job(row, _latest_rows(session, [job_id]).get(job_id))


def load_inserted_job(session: Session, job_id: int) -> Job:
    """The job `job_id` that this session has just inserted (`insert_job`), as `load_job` would
    read it, taken from the session without a query: a new job has no history yet."""
    row = session.get(JobRow, job_id)
    if row is None:
        raise JobNotFound(job_id)
    return _job(row, None)


def load_jobs(
    session: Session, *, status: JobStatus | None = None, limit: int = 50, offset: int = 0
) -> tuple[list[Job], int]:
    """A page of jobs, newest first (optionally only those in `status`), and how many match in all."""
    if limit < 0 or offset < 0:
        raise ValueError(f"limit and offset must be >= 0, got {limit} and {offset}")
    where = [] if status is None else [JobRow.status == JobStatus(status).value]
    total = session.scalar(select(func.count()).select_from(JobRow).where(*where))
    rows = session.scalars(
        select(JobRow)
        .where(*where)
        .order_by(JobRow.created_at.desc(), JobRow.id.desc())
        .limit(limit)
        .offset(offset)
        .execution_options(populate_existing=True)
    ).all()
    latest = _latest_rows(session, [row.id for row in rows])
    return [_job(row, latest.get(row.id)) for row in rows], int(total or 0)


def load_history(session: Session, job_id: int) -> list[HistoryRow]:
    """The job's history rows, generation 1 first; raises `JobNotFound`."""
    if session.get(JobRow, job_id) is None:
        raise JobNotFound(job_id)
    rows = session.scalars(
        select(GenerationRow).where(GenerationRow.job_id == job_id).order_by(GenerationRow.generation)
    ).all()
    return [_history_row(r) for r in rows]


def load_front(session: Session, job_id: int) -> list[FrontPoint]:
    """A pareto job's front after its last finished generation, sorted by cost (empty before its
    first). Raises `JobNotFound`, or `JobNotPareto` for a job whose objective is not pareto."""
    row = session.get(JobRow, job_id, populate_existing=True)
    if row is None:
        raise JobNotFound(job_id)
    kind = JobSpec.model_validate(row.spec).objective.kind
    if kind != "pareto":
        raise JobNotPareto(job_id, kind)
    front = session.get(FrontRow, job_id, populate_existing=True)
    return [] if front is None else [FrontPoint.model_validate(point) for point in front.points]


def request_cancel(session: Session, job_id: int, *, now: datetime | None = None) -> Job:
    """Cancel a job: a queued one at once, a running one at its next generation boundary (its
    worker sees the request). Returns the job as it now stands. Raises `JobNotFound`, or
    `JobFinished` for a job that had finished before the request (it is left as it is)."""
    now = now or utcnow()
    # conditional updates, not read-then-write: a worker may claim the job between the two
    queued = session.execute(
        update(JobRow)
        .where(JobRow.id == job_id, _CANCEL_QUEUED.where())
        .values(**_CANCEL_QUEUED.values, cancel_requested=True, finished_at=now)
        .execution_options(synchronize_session=False)
    )
    if queued.rowcount == 0:
        # a running job keeps its state: its worker (or the reaper, if its lease expires) cancels it
        running = session.execute(
            update(JobRow)
            .where(JobRow.id == job_id, JobRow.status == JobStatus.RUNNING.value)
            .values(cancel_requested=True)
            .execution_options(synchronize_session=False)
        )
        if running.rowcount == 0:
            raise JobFinished(load_job(session, job_id))  # load_job raises JobNotFound if there is none
    return load_job(session, job_id)


def delete_job(session: Session, job_id: int) -> None:
    """Delete a finished job with its history, checkpoint and idempotency key.

    Raises `JobNotFound`, or `JobNotFinished` for a queued or running job (cancel it first).
    """
    finished = [status.value for status in JobStatus if status.finished]
    # one conditional statement, not read-then-delete: a worker may claim a queued job meanwhile
    deleted = session.execute(
        delete(JobRow)
        .where(JobRow.id == job_id, JobRow.status.in_(finished))
        .execution_options(synchronize_session=False)
    )
    if deleted.rowcount == 0:
        raise JobNotFinished(load_job(session, job_id))  # load_job raises JobNotFound if there is none


def find_idempotency_key(session: Session, key: str) -> tuple[int, str] | None:
    """(job id, request hash) stored under an idempotency key, or None."""
    row = session.get(IdempotencyKeyRow, key, populate_existing=True)
    return None if row is None else (row.job_id, row.request_hash)


def insert_idempotency_key(
    session: Session, *, key: str, request_hash: str, job_id: int, now: datetime | None = None
) -> None:
    """Store `key` for the job it made; a key stored already is an integrity error at flush."""
    session.execute(
        insert(IdempotencyKeyRow).values(key=key, request_hash=request_hash, job_id=job_id, created_at=now or utcnow())
    )
