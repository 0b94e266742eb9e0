"""A store written before spec version 2 (schema 0002, checkpoint format 1), upgraded: its jobs keep
their meaning and numbers, the queued one runs, the half-run one starts again, none fails.

`data/store_0002.json` holds the rows the previous release wrote (a succeeded job, a job killed
after two of its four generations, a queued job) and the history and result the previous release
computed for each spec uninterrupted.
"""

from __future__ import annotations

import base64
import json
from datetime import UTC, datetime
from pathlib import Path

import pytest
from sqlalchemy import insert, select

import workers
from tests.helpers.recorded import approx_recorded
from workers.runtime.worker import Worker
from workers.settings import Settings
from workers.spec.jobspec import spec_hash
from workers.store import migrate
from workers.store.database import Store
from workers.store.models import CheckpointRow, GenerationRow, JobRow

FIXTURE = json.loads((Path(__file__).parent / "data" / "store_0002.json").read_text())
OLD_ROW_FIELDS = set(FIXTURE["reference"]["1"]["history"][0])
OLD_RESULT_FIELDS = set(FIXTURE["reference"]["1"]["result"])
DONE, HALF, QUEUED = 1, 2, 3


def _value(column, value):
    if value is None:
        return None
    if isinstance(value, dict) and "base64" in value:
        return base64.b64decode(value["base64"])
    if column in ("spec", "result", "provenance", "best_gains"):
        return json.loads(value) if isinstance(value, str) else value
    if column.endswith("_at"):
        return datetime.fromisoformat(value).replace(tzinfo=UTC)
    if column == "cancel_requested":
        return bool(value)
    return value


def _old_store(url: str) -> Store:
    store = Store(url)
    migrate.upgrade(store, FIXTURE["revision"])
    with store.write() as session:
        for model in (JobRow, GenerationRow, CheckpointRow):
            for row in FIXTURE["tables"][model.__tablename__]:
                # a null left out stays SQL NULL (a JSON column would store JSON's null)
                values = {column: _value(column, value) for column, value in row.items() if value is not None}
                if model is JobRow and values["status"] == "running":
                    values["lease_expires_at"] = datetime(2000, 1, 1, tzinfo=UTC)  # its worker was killed
                    values["provenance"] = _value(
                        "provenance", FIXTURE["tables"]["jobs"][0]["provenance"]
                    )  # and had recorded
                session.execute(insert(model).values(**values))
    return store


def _old_fields(rows):
    return [{key: value for key, value in row.model_dump(mode="json").items() if key in OLD_ROW_FIELDS} for row in rows]


def _attempts(store, job_id):
    with store.read() as session:
        return session.scalars(
            select(GenerationRow.attempt).where(GenerationRow.job_id == job_id).order_by(GenerationRow.generation)
        ).all()


@pytest.fixture
def upgraded(store_url):
    store = _old_store(store_url)
    migrate.upgrade(store)
    yield store
    store.dispose()


def test_stored_jobs_keep_their_spec_hash_and_their_results_read(upgraded):
    for row in FIXTURE["tables"]["jobs"]:
        job = workers.get(row["id"], store=upgraded)
        assert job.spec.spec_version == 1 and job.spec.validation.noise_seeds == []
        assert job.spec_hash == row["spec_hash"] == spec_hash(job.spec)
    done = workers.get(DONE, store=upgraded)
    assert done.result.model_dump(mode="json", include=OLD_RESULT_FIELDS) == FIXTURE["reference"]["1"]["result"]
    assert done.result.objective_value == done.result.cost and done.result.scenario_costs == [done.result.cost]
    assert done.result.feasible and done.result.validation is None and done.result.effort is None
    history = workers.history(DONE, store=upgraded)
    assert _old_fields(history) == FIXTURE["reference"]["1"]["history"]  # stored, not computed: exact
    assert all(row.objective_value == row.best_cost and row.validation_cost is None for row in history)


def test_queued_and_half_run_jobs_run_after_the_upgrade_with_the_old_numbers(upgraded):
    settings = Settings(database_url=upgraded.url, lease_seconds=60, heartbeat_seconds=30, poll_seconds=0.05)
    assert Worker(upgraded, settings=settings).run(once=True) == 2
    for job_id in (HALF, QUEUED):
        job = workers.get(job_id, store=upgraded)
        assert job.status is workers.JobStatus.SUCCEEDED, job.error
        reference = FIXTURE["reference"][str(job_id)]
        # computed again here: to 1e-9 of the numbers recorded on the machine that wrote the store
        assert _old_fields(workers.history(job_id, store=upgraded)) == approx_recorded(reference["history"])
        assert job.result.model_dump(mode="json", include=OLD_RESULT_FIELDS) == approx_recorded(reference["result"])
    # the half-run job's format-1 checkpoint could not be resumed: its second attempt ran it all again
    half = workers.get(HALF, store=upgraded)
    assert half.attempts == 2 and half.provenance == workers.get(QUEUED, store=upgraded).provenance  # this software's
    assert "cma" in half.provenance and "cma" not in workers.get(DONE, store=upgraded).provenance
    assert _attempts(upgraded, HALF) == [2, 2, 2, 2]
    assert _attempts(upgraded, QUEUED) == [1, 1, 1, 1]
