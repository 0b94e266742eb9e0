"""/healthz: is the store reachable and its schema this code's? The one route that needs no token."""

from __future__ import annotations

from fastapi import APIRouter, Response, status

from workers import UPGRADE_COMMAND, StoreError, current_revision, head_revision

from ..deps import StoreDep
from ..schemas import HealthPublic

__all__ = ["router"]

router = APIRouter(tags=["health"])


@router.get(
    "/healthz",
    response_model=HealthPublic,
    responses={503: {"model": HealthPublic, "description": "The store is unreachable or its schema is not current"}},
    summary="Health of the service and its store",
)
def healthz(store: StoreDep, response: Response) -> HealthPublic:
    """200 when the store answers and is at this code's schema revision, else 503 saying why."""
    head = head_revision()
    try:
        revision = current_revision(store)
    except StoreError as exc:
        response.status_code = status.HTTP_503_SERVICE_UNAVAILABLE
        # the driver's error class, not its message: that names the store's address, and this route needs no token
        detail = f"the job store does not answer: {type(exc.__cause__ or exc).__name__}"
        return HealthPublic(status="unavailable", backend=store.backend, revision=None, head=head, detail=detail)
    if revision != head:
        response.status_code = status.HTTP_503_SERVICE_UNAVAILABLE
        detail = f"the store is at schema revision {revision}, this code needs {head}: run `{UPGRADE_COMMAND}`"
        return HealthPublic(status="unavailable", backend=store.backend, revision=revision, head=head, detail=detail)
    return HealthPublic(status="ok", backend=store.backend, revision=revision, head=head, detail=None)
