"""The workers seen: one row per worker process, for `GET /workers` and for people watching a queue.

A worker touches its row in the transactions it writes anyway (every claim attempt, every lease
renewal), so the registry adds no transaction of its own while a worker runs; it removes its row
when it stops cleanly. A killed worker's row stays, its heartbeat growing old, until a worker
starting later prunes rows older than `STALE_AFTER`.

Functions take a session (`Store.write()` for writes) first and the rest by keyword.
"""

from __future__ import annotations

from datetime import datetime, timedelta

from sqlalchemy import Integer, String, bindparam, delete, insert, select, update
from sqlalchemy.orm import Session

from ..spec.records import WorkerSeen
from .database import utcnow
from .models import UTCDateTime, WorkerRow

__all__ = ["STALE_AFTER", "touch_worker", "remove_worker", "load_workers"]

STALE_AFTER = timedelta(days=1)
"""A worker silent this long is forgotten (its row pruned) when another worker starts."""


_WORKERS = WorkerRow.__table__  # Core statements: an ORM entity's cost more than they do, at every claim

_TOUCH = (
    update(_WORKERS)
    .where(_WORKERS.c.name == bindparam("touch_name", type_=String()))
    .values(
        last_heartbeat_at=bindparam("touch_now", type_=_WORKERS.c.last_heartbeat_at.type),
        job_id=bindparam("touch_job", type_=Integer()),
    )
)
_PRUNE = delete(_WORKERS).where(_WORKERS.c.last_heartbeat_at < bindparam("prune_before", type_=UTCDateTime()))
_INSERT = insert(_WORKERS)  # its columns are the parameters it is executed with


def touch_worker(session: Session, *, name: str, job_id: int | None, now: datetime | None = None) -> None:
    """Record that worker `name` is alive now and holds `job_id` (None: idle)."""
    now = now or utcnow()
    # one writer per name (the worker itself), so update-then-insert cannot race with itself
    touched = session.execute(_TOUCH, {"touch_name": name, "touch_now": now, "touch_job": job_id})
    if touched.rowcount == 0:  # a new worker: prune the long-dead ones first
        session.execute(_PRUNE, {"prune_before": now - STALE_AFTER})
        session.execute(_INSERT, {"name": name, "started_at": now, "last_heartbeat_at": now, "job_id": job_id})


def remove_worker(session: Session, *, name: str) -> None:
    """Forget worker `name` (it stopped cleanly)."""
    session.execute(delete(WorkerRow).where(WorkerRow.name == name).execution_options(synchronize_session=False))


def load_workers(session: Session) -> list[WorkerSeen]:
    """Every worker seen, the most recently started first."""
    rows = session.scalars(
        select(WorkerRow)
        .order_by(WorkerRow.started_at.desc(), WorkerRow.name)
        .execution_options(populate_existing=True)
    ).all()
    return [
        WorkerSeen(name=r.name, started_at=r.started_at, last_heartbeat_at=r.last_heartbeat_at, job_id=r.job_id)
        for r in rows
    ]
