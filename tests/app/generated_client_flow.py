"""What a team's own code does with a Python client generated from the service's document
(openapi-python-client, the configuration of openapi-client-config.yaml): every call here goes
through the generated package `hexarot_client` alone, with no conversion between twin types.

tests/app/test_generated_client.py generates the package into a temporary folder, copies this
module beside it, type-checks it with mypy (strict) and runs it against a live service and worker.
"""

from __future__ import annotations

import json
import time
from typing import Any

from hexarot_client import AuthenticatedClient, Client
from hexarot_client.api.evaluate import evaluate
from hexarot_client.api.jobs import cancel_job, get_events, get_history, get_job, list_jobs, submit_job
from hexarot_client.api.workers import list_workers
from hexarot_client.models import (
    ErrorPublic,
    EvaluatePublic,
    EvaluateRequest,
    FinalEvent,
    GASpec,
    GenerationEvent,
    HistoryPublic,
    HistoryRow,
    HTTPValidationError,
    JobPublic,
    JobSpec,
    JobsPublic,
    ObjectiveSpec,
    ScenarioSpec,
    TuningResult,
)
from hexarot_client.models.engine import check_engine
from hexarot_client.types import UNSET, Response, Unset

FINISHED = ("succeeded", "failed", "cancelled")


def _parsed(response: Response[Any], kind: type[Any]) -> Any:
    if not isinstance(response.parsed, kind):
        raise AssertionError(f"{response.status_code}: {response.content[:300]!r}")
    return response.parsed


def submit_default(client: Client) -> tuple[int, JobPublic]:
    """POST /jobs with no body at all: the default job."""
    response = submit_job.sync_detailed(client=client)
    job: JobPublic = _parsed(response, JobPublic)
    return response.status_code, job


def cancel(client: Client, job_id: int) -> JobPublic:
    job: JobPublic = _parsed(cancel_job.sync_detailed(job_id, client=client), JobPublic)
    return job


def small_spec(engine: str, population: int = 8, generations: int = 3) -> JobSpec:
    """A small job, built from the generated models."""
    return JobSpec(
        ga=GASpec(population=population, generations=generations, seed=11),
        scenario=ScenarioSpec(duration=0.5, engine=check_engine(engine)),
    )


def submit(client: Client, spec: JobSpec, key: str | None = None) -> tuple[int, JobPublic]:
    """POST /jobs with `spec`, under an idempotency key or none."""
    if key is None:
        response = submit_job.sync_detailed(client=client, body=spec)
    else:
        response = submit_job.sync_detailed(client=client, body=spec, idempotency_key=key)
    job: JobPublic = _parsed(response, JobPublic)
    return response.status_code, job


def wait(client: Client, job_id: int, timeout: float = 60.0) -> JobPublic:
    """Poll GET /jobs/{id} until the job has finished."""
    deadline = time.monotonic() + timeout
    while True:
        job = get_job.sync(job_id, client=client)
        if not isinstance(job, JobPublic):
            raise AssertionError(f"job {job_id}: {job!r}")
        if job.status in FINISHED or time.monotonic() > deadline:
            return job
        time.sleep(0.05)


def history(client: Client, job_id: int) -> HistoryPublic:
    rows: HistoryPublic = _parsed(get_history.sync_detailed(job_id, client=client), HistoryPublic)
    return rows


def result_of(job: JobPublic) -> TuningResult:
    if job.result is None:
        raise AssertionError(f"job {job.id} has no result ({job.status}: {job.error})")
    return job.result


def evaluate_result(client: Client, job: JobPublic) -> EvaluatePublic:
    """POST /evaluate with the job's own controller, scenario and result gains, as they came."""
    objective = job.spec.objective
    torque_ref: float | None | Unset = objective.torque_ref if isinstance(objective, ObjectiveSpec) else UNSET
    request = EvaluateRequest(
        gains=result_of(job).gains, controller=job.spec.controller, scenario=job.spec.scenario, torque_ref=torque_ref
    )
    figures: EvaluatePublic = _parsed(evaluate.sync_detailed(client=client, body=request), EvaluatePublic)
    return figures


def events(client: Client, job_id: int) -> list[tuple[GenerationEvent | FinalEvent, HistoryRow | JobPublic]]:
    """GET /jobs/{id}/events, read whole: each event with its data parsed as the document says."""
    text = get_events.sync(job_id, client=client)
    if not isinstance(text, str):
        raise AssertionError(repr(text))
    parsed: list[tuple[GenerationEvent | FinalEvent, HistoryRow | JobPublic]] = []
    for block in text.replace("\r\n", "\n").strip().split("\n\n"):
        fields: dict[str, str] = {}
        for line in block.split("\n"):
            name, _, value = line.partition(":")
            fields[name] = value[1:] if value.startswith(" ") else value
        data = json.loads(fields["data"])
        if fields.get("event") == "generation":
            parsed.append((GenerationEvent.from_dict(fields), HistoryRow.from_dict(data)))
        else:
            parsed.append((FinalEvent.from_dict(fields), JobPublic.from_dict(data)))
    return parsed


def page(client: Client, limit: int, offset: int) -> JobsPublic:
    jobs: JobsPublic = _parsed(list_jobs.sync_detailed(client=client, limit=limit, offset=offset), JobsPublic)
    return jobs


def invalid(client: Client) -> HTTPValidationError:
    """A spec the service refuses (population below 4): the 422, typed."""
    spec = JobSpec(ga=GASpec(population=3))
    error: HTTPValidationError = _parsed(submit_job.sync_detailed(client=client, body=spec), HTTPValidationError)
    return error


def with_and_without_token(base_url: str, token: str) -> tuple[int, int, ErrorPublic]:
    """GET /workers from a service with a token: with it (200), then without it (401, typed)."""
    with AuthenticatedClient(base_url=base_url, token=token) as authenticated:
        allowed = list_workers.sync_detailed(client=authenticated).status_code
    with Client(base_url=base_url) as anonymous:
        refused = list_workers.sync_detailed(client=anonymous)
    error: ErrorPublic = _parsed(refused, ErrorPublic)
    return allowed, refused.status_code, error
