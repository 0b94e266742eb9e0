"""/algorithms: the optimisers a job may choose (`algorithm.name` of its spec) and their options."""

from __future__ import annotations

from fastapi import APIRouter, Depends

import workers

from ..deps import require_token
from ..errors import error_responses
from ..schemas import AlgorithmsPublic

__all__ = ["router"]

router = APIRouter(
    prefix="/algorithms", tags=["algorithms"], dependencies=[Depends(require_token)], responses=error_responses(401)
)


@router.get("", response_model=AlgorithmsPublic, summary="List the optimisers and their options")
def list_algorithms() -> AlgorithmsPublic:
    """Every optimiser a job may choose, in the registry's order (ga, the paper's, is the default;
    nsga2 is the pareto objective's): each with what it is, the objectives it takes and its options
    (name, type, default, meaning, choices). An option is a field of the spec's `algorithm` beside
    its `name`."""
    listed = workers.algorithms()
    return AlgorithmsPublic(data=listed, count=len(listed))
