"""/workers: the worker processes the store has seen, with their last heartbeat and current job."""

from __future__ import annotations

from datetime import timedelta

from fastapi import APIRouter, Depends

import workers
from workers import utcnow

from ..deps import SettingsDep, StoreDep, require_token
from ..errors import error_responses
from ..schemas import WorkerPublic, WorkersPublic

__all__ = ["router"]

router = APIRouter(
    prefix="/workers",
    tags=["workers"],
    dependencies=[Depends(require_token)],
    responses=error_responses(401, 503),
)


@router.get("", response_model=WorkersPublic, summary="List the workers seen")
def list_workers(store: StoreDep, settings: SettingsDep) -> WorkersPublic:
    """Every worker seen, the most recently started first. A worker touches the store at least
    every poll period when idle and every heartbeat period when it runs a job, so one silent for
    longer than the lease plus a poll period is reported `alive: false` (killed, or cut off)."""
    seen = workers.list_workers(store=store)
    cutoff = utcnow() - timedelta(seconds=settings.lease_seconds + settings.poll_seconds)
    data = [WorkerPublic.from_seen(w, alive=w.last_heartbeat_at >= cutoff) for w in seen]
    return WorkersPublic(data=data, count=len(data))
