"""The library API the HTTP service (and anyone in Python) calls: submit, get, history, cancel;
for the service also submit_once (idempotent submission), submit_and_get (either, and the job, in
one transaction), list_jobs, delete, list_workers, and a pareto job's front (`front`).

Each function takes the store by keyword (default: `get_store()`, from `HEXAROT_DATABASE_URL`),
or a `session` the caller opened and will commit (writes need `Store.write()`'s kind on SQLite).
A store a function opens a session of its own on is first checked to be at this code's schema
(`workers.store.migrate.check_schema`: `SchemaOutdated` names the upgrade command).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Mapping
from typing import Any

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from .errors import IdempotencyConflict
from .spec.jobspec import JobSpec, spec_hash
from .spec.records import FrontPoint, HistoryRow, Job, JobWarning, WorkerSeen
from .spec.states import JobStatus
from .store.database import (
    Store,
    delete_job,
    find_idempotency_key,
    get_store,
    insert_idempotency_key,
    insert_job,
    load_front,
    load_history,
    load_inserted_job,
    load_job,
    load_jobs,
    request_cancel,
)
from .store.migrate import check_schema
from .store.registry import load_workers
from .tuning.validation import parse_spec, validate_submission

__all__ = ["submit", "submit_once", "submit_and_get", "get", "list_jobs", "history", "front", "cancel", "delete"]
__all__ += ["list_workers"]


@contextlib.contextmanager
def _session(store: Store | None, session: Session | None, *, write: bool) -> Iterator[Session]:
    if session is not None:
        yield session
        return
    store = store or get_store()
    check_schema(store)
    with store.write() if write else store.read() as own:
        yield own


def submit(
    spec: JobSpec | Mapping[str, Any] | str | bytes | None = None,
    *,
    store: Store | None = None,
    session: Session | None = None,
) -> int:
    """Validate a spec (a `JobSpec`, its JSON fields, JSON text; None: the default job) and queue
    it; returns the job id. Raises `InvalidSpec` naming the field, and then stores nothing."""
    checked, warnings = validate_submission(spec)  # before any session: a rejected spec never reaches the store
    with _session(store, session, write=True) as s:
        return insert_job(s, spec=checked, warnings=warnings)


def submit_once(
    spec: JobSpec | Mapping[str, Any] | str | bytes | None = None,
    *,
    key: str,
    store: Store | None = None,
    session: Session | None = None,
) -> tuple[int, bool]:
    """Submit a spec under an idempotency key: (job id, True) the first time; (the same job id,
    False) for a repeat with an equal spec. Raises `IdempotencyConflict` if the key was used with
    another spec, `InvalidSpec` as `submit` does.

    Specs are compared as parsed, before a seed is drawn: `{}` and the empty body are equal, and a
    repeat of a spec without `ga.seed` finds the job (and the seed) of the first submission.
    """
    parsed = parse_spec(spec)
    digest = spec_hash(parsed)
    checked = validate_submission(parsed)
    with _session(store, session, write=True) as s:
        return _insert_once(s, checked, key=key, digest=digest)


def submit_and_get(
    spec: JobSpec | Mapping[str, Any] | str | bytes | None = None,
    *,
    key: str | None = None,
    store: Store | None = None,
) -> tuple[Job, bool]:
    """`submit` (no `key`) or `submit_once` (a `key`), and the job as stored, read in the same
    write transaction: (the job, whether this call created it). What the service answers a
    submission with, in one transaction rather than two."""
    parsed = parse_spec(spec)
    digest = None if key is None else spec_hash(parsed)
    checked = validate_submission(parsed)  # before the transaction: the write lock is not held while it checks
    with _session(store, None, write=True) as s:
        if key is None:
            job_id, created = insert_job(s, spec=checked[0], warnings=checked[1]), True
        else:
            job_id, created = _insert_once(s, checked, key=key, digest=digest)
        return (load_inserted_job(s, job_id) if created else load_job(s, job_id)), created


def _insert_once(s: Session, checked: tuple[JobSpec, list[JobWarning]], *, key: str, digest: str) -> tuple[int, bool]:
    """`checked`: what `validate_submission` returned."""
    found = find_idempotency_key(s, key)
    if found is None:
        spec, warnings = checked
        try:
            with s.begin_nested():  # a savepoint: a lost race undoes the job with the key
                job_id = insert_job(s, spec=spec, warnings=warnings)
                insert_idempotency_key(s, key=key, request_hash=digest, job_id=job_id)
            return job_id, True
        except IntegrityError:
            # PostgreSQL: another process stored this key since the lookup and committed first
            # (SQLite's write transactions are serial, so there the lookup cannot be stale)
            found = find_idempotency_key(s, key)
            if found is None:
                raise
    job_id, stored = found
    if stored != digest:
        raise IdempotencyConflict(key, job_id)
    return job_id, False


def get(job_id: int, *, store: Store | None = None, session: Session | None = None) -> Job:
    """The job as stored now. Raises `JobNotFound`."""
    with _session(store, session, write=False) as s:
        return load_job(s, job_id)


def list_jobs(
    *,
    status: JobStatus | None = None,
    limit: int = 50,
    offset: int = 0,
    store: Store | None = None,
    session: Session | None = None,
) -> tuple[list[Job], int]:
    """A page of jobs, newest first (only those in `status`, if given), and the total that match."""
    with _session(store, session, write=False) as s:
        return load_jobs(s, status=status, limit=limit, offset=offset)


def history(job_id: int, *, store: Store | None = None, session: Session | None = None) -> list[HistoryRow]:
    """The job's history rows so far, generation 1 first. Raises `JobNotFound`."""
    with _session(store, session, write=False) as s:
        return load_history(s, job_id)


def front(job_id: int, *, store: Store | None = None, session: Session | None = None) -> list[FrontPoint]:
    """A pareto job's non-dominated front, sorted by cost: after its last finished generation while
    it runs (empty before its first), its final front once it has finished. Raises `JobNotFound`,
    or `JobNotPareto` for a job whose objective is not pareto."""
    with _session(store, session, write=False) as s:
        return load_front(s, job_id)


def cancel(job_id: int, *, store: Store | None = None, session: Session | None = None) -> Job:
    """Cancel a queued job now, a running one at its next generation boundary; returns the job.
    Raises `JobNotFound`, or `JobFinished` for a job that has finished already."""
    with _session(store, session, write=True) as s:
        return request_cancel(s, job_id)


def delete(job_id: int, *, store: Store | None = None, session: Session | None = None) -> None:
    """Delete a finished job with its history. Raises `JobNotFound`, or `JobNotFinished` for a
    queued or running job (cancel it first)."""
    with _session(store, session, write=True) as s:
        delete_job(s, job_id)


def list_workers(*, store: Store | None = None, session: Session | None = None) -> list[WorkerSeen]:
    """The worker processes seen (see `workers.store.registry`), the most recently started first."""
    with _session(store, session, write=False) as s:
        return load_workers(s)
