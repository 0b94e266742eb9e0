"""The library API the HTTP service (and anyone in Python) calls: submit, get, history, cancel.

Each function takes the store by keyword (default: `get_store()`, from `HEXAROT_DATABASE_URL`),
or a `session` the caller opened and will commit (writes need `Store.write()`'s kind on SQLite).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Mapping
from typing import Any

from sqlalchemy.orm import Session

from .records import HistoryRow, Job
from .spec import JobSpec
from .store import Store, get_store, insert_job, load_history, load_job, request_cancel
from .validation import validate_spec

__all__ = ["submit", "get", "history", "cancel"]


@contextlib.contextmanager
def _session(store: Store | None, session: Session | None, *, write: bool) -> Iterator[Session]:
    if session is not None:
        yield session
        return
    store = store or get_store()
    store.check_schema()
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
    checked = validate_spec(spec)  # before any session: a rejected spec never reaches the store
    with _session(store, session, write=True) as s:
        return insert_job(s, spec=checked)


def get(job_id: int, *, store: Store | None = None, session: Session | None = None) -> Job:
    """The job as stored now. Raises `JobNotFound`."""
    with _session(store, session, write=False) as s:
        return load_job(s, job_id)


def history(job_id: int, *, store: Store | None = None, session: Session | None = None) -> list[HistoryRow]:
    """The job's history rows so far, generation 1 first. Raises `JobNotFound`."""
    with _session(store, session, write=False) as s:
        return load_history(s, job_id)


def cancel(job_id: int, *, store: Store | None = None, session: Session | None = None) -> Job:
    """Cancel a queued job now, a running one at its next generation boundary; returns the job.
    A finished job is returned unchanged. Raises `JobNotFound`."""
    with _session(store, session, write=True) as s:
        return request_cancel(s, job_id)
