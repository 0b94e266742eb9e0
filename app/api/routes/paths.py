"""/paths/check: a path checked before a job is submitted on it, as its submission would check it.

A path file's text (`csv`: waypoints, header `t,x,y,z,roll,pitch,yaw`, in `units`) or a scenario's
own path, with the rest of the scenario (sample time, duration, plant): the answer is
`workers.PathReport`, what a submission would refuse (each naming its field) and warn of, the
path's duration and peak speeds, and a preview to draw. A file that is not a path is a 422 naming
its line (`loc` ["body", "csv"]), and the rest of the scenario is checked as in POST /jobs (a bad
robot override is a 422 naming it); nothing is stored either way. The route is a `def`: the path is
built in FastAPI's threadpool, not on the event loop.
"""

from __future__ import annotations

from fastapi import APIRouter, Depends

import workers
from workers import InvalidSpec, JobSpec, PathFileError, PathReport, read_waypoints_csv

from ..deps import require_token
from ..errors import error_responses
from ..schemas import PathCheckRequest

__all__ = ["router"]

router = APIRouter(prefix="/paths", tags=["paths"], dependencies=[Depends(require_token)])


def _scenario(body: PathCheckRequest):
    """The body's scenario, on the file's waypoints when it sends a file (its other path parameters
    but `duration` dropped: they belong to another kind)."""
    scenario = body.scenario
    if body.csv is None:
        return scenario
    try:
        rows = read_waypoints_csv(body.csv, units=body.units, sample_time=scenario.sample_time)
    except PathFileError as exc:
        field = "units" if exc.line is None and "units" in exc.message else "csv"
        raise InvalidSpec([(field, str(exc))]) from exc
    params = {"waypoints": rows}
    if "duration" in scenario.trajectory_params:
        params["duration"] = scenario.trajectory_params["duration"]
    return scenario.model_copy(update={"trajectory": "waypoints", "trajectory_params": params})


@router.post(
    "/check",
    response_model=PathReport,
    responses=error_responses(400, 401),
    summary="Check a path before submitting a job on it",
)
def check_path(body: PathCheckRequest) -> PathReport:
    """What a job's submission would say of the path (`errors`, `warnings`), its duration and peak
    speeds, and the sampled path to draw; `csv` a path file's text, or the scenario's own path."""
    return workers.check_path(JobSpec(scenario=_scenario(body)))
