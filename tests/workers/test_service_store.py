"""What the store offers the HTTP service, on SQLite and PostgreSQL: job lists, deletion,
idempotent submission and the registry of workers."""

from __future__ import annotations

import threading
from datetime import UTC, datetime, timedelta

import pytest
from sqlalchemy import func, select

import workers
from tests.helpers.jobs import FAST_QUEUE, TINY, spec_dict
from workers.errors import IdempotencyConflict, InvalidSpec, JobNotFinished, JobNotFound
from workers.runtime import queue
from workers.runtime.worker import Worker
from workers.settings import Settings
from workers.spec.records import HistoryRow
from workers.spec.states import JobStatus
from workers.store import registry
from workers.store.models import GenerationRow, IdempotencyKeyRow

T0 = datetime(2026, 12, 13, 12, 0, 0, tzinfo=UTC)


def _claim(store, owner="w1"):
    with store.write() as session:
        return queue.claim_next(session, owner=owner, lease_seconds=30.0, max_attempts=3)


def _generation(store, claim, generation, cost):
    row = HistoryRow(
        generation=generation,
        evaluations=4 * generation,
        best_cost=cost,
        mean_cost=2 * cost,
        median_cost=2 * cost,
        n_diverged=0,
        best_gains={"K_P": [float(generation)] * 6},
        elapsed_s=0.1,
        objective_value=cost,
        validation_cost=None,
        front_size=3,
        hypervolume=2.5,
        best_effort=0.125,
    )
    with store.write() as session:
        queue.record_generation(session, claim, row=row, state=b"s", lease_seconds=30.0)
    return row


def test_jobs_are_listed_newest_first_with_the_total_and_their_progress(store):
    ids = [workers.submit(TINY, store=store) for _ in range(5)]
    claim = _claim(store)  # the oldest job runs and records two generations
    _generation(store, claim, 1, 3.0)
    last = _generation(store, claim, 2, 2.0)
    workers.cancel(ids[4], store=store)

    page, total = workers.list_jobs(limit=2, store=store)
    assert total == 5 and [job.id for job in page] == [ids[4], ids[3]]
    page, total = workers.list_jobs(limit=10, offset=3, store=store)
    assert total == 5 and [job.id for job in page] == [ids[1], ids[0]]
    assert page[1].generations == 2 and page[1].latest == last and page[0].latest is None
    assert workers.get(ids[0], store=store).latest == last  # the same progress on a single job

    queued, total = workers.list_jobs(status=JobStatus.QUEUED, store=store)
    assert total == 3 and [job.id for job in queued] == [ids[3], ids[2], ids[1]]
    assert workers.list_jobs(status=JobStatus.SUCCEEDED, store=store) == ([], 0)
    assert workers.list_jobs(offset=50, store=store) == ([], 5)


def test_only_a_finished_job_is_deleted_with_its_history(store):
    running = workers.submit(TINY, store=store)
    claim = _claim(store)
    _generation(store, claim, 1, 1.0)
    queued = workers.submit(TINY, store=store)
    for job_id, status in ((running, "running"), (queued, "queued")):
        with pytest.raises(JobNotFinished, match=f"is {status}.*cancel it first"):
            workers.delete(job_id, store=store)
    assert workers.get(running, store=store).status is JobStatus.RUNNING

    with store.write() as session:
        queue.finish(session, claim, status=JobStatus.SUCCEEDED)
    workers.delete(running, store=store)
    with pytest.raises(JobNotFound):
        workers.get(running, store=store)
    with store.read() as session:
        assert session.scalar(select(func.count()).select_from(GenerationRow)) == 0
    workers.cancel(queued, store=store)
    workers.delete(queued, store=store)
    with pytest.raises(JobNotFound):
        workers.delete(queued, store=store)


def test_submit_once_finds_the_first_job_of_a_key(store):
    unseeded = spec_dict(population=4, generations=2, duration=0.1, seed=None)
    job_id, created = workers.submit_once(unseeded, key="k1", store=store)
    assert created
    again, created = workers.submit_once(dict(unseeded), key="k1", store=store)
    assert (again, created) == (job_id, False)
    assert workers.list_jobs(store=store)[1] == 1  # nothing new, and the first job keeps its drawn seed
    assert workers.get(job_id, store=store).spec.ga.seed is not None

    with pytest.raises(IdempotencyConflict, match="'k1' was used for job") as caught:
        workers.submit_once(spec_dict(population=5, generations=2, duration=0.1), key="k1", store=store)
    assert caught.value.job_id == job_id and isinstance(caught.value, ValueError)
    with pytest.raises(InvalidSpec):
        workers.submit_once({"ga": {"population": 0}}, key="k2", store=store)

    # the empty body and {} are one spec; another key is another job
    empty, _ = workers.submit_once(None, key="k3", store=store)
    assert workers.submit_once({}, key="k3", store=store) == (empty, False)
    assert workers.submit_once(unseeded, key="k4", store=store)[0] not in (job_id, empty)

    # deleting the job forgets its key
    workers.cancel(job_id, store=store)
    workers.delete(job_id, store=store)
    with store.read() as session:
        assert session.get(IdempotencyKeyRow, "k1") is None
    assert workers.submit_once(unseeded, key="k1", store=store)[1] is True


def test_submit_once_under_concurrent_requests_makes_one_job(store):
    """Threads racing with one key (on PostgreSQL, the losers' inserts meet the winner's key)."""
    results, errors = [], []
    barrier = threading.Barrier(4)

    def submit():
        barrier.wait()
        try:
            results.append(workers.submit_once(TINY, key="race", store=store))
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=submit) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    assert len({job_id for job_id, _ in results}) == 1
    assert sorted(created for _, created in results) == [False, False, False, True]
    assert workers.list_jobs(store=store)[1] == 1


def test_the_registry_records_workers_and_their_jobs(store):
    with store.write() as session:
        registry.touch_worker(session, name="old", job_id=None, now=T0 - registry.STALE_AFTER * 2)
        registry.touch_worker(session, name="a", job_id=None, now=T0)
    job_id = workers.submit(TINY, store=store)
    with store.write() as session:
        registry.touch_worker(session, name="a", job_id=job_id, now=T0 + timedelta(seconds=5))
    seen = workers.list_workers(store=store)
    assert [w.name for w in seen] == ["a"]  # the new worker pruned the long-silent one
    assert seen[0].started_at == T0 and seen[0].last_heartbeat_at == T0 + timedelta(seconds=5)
    assert seen[0].job_id == job_id
    workers.cancel(job_id, store=store)
    workers.delete(job_id, store=store)  # as after a killed worker's job was reaped
    assert workers.list_workers(store=store)[0].job_id is None
    with store.write() as session:
        registry.remove_worker(session, name="a")
    assert workers.list_workers(store=store) == []


def test_a_worker_is_registered_while_it_runs_and_removed_when_it_stops(store):
    job_id = workers.submit(TINY, store=store)
    worker = Worker(store, settings=Settings(database_url=store.url, **FAST_QUEUE), name="w-test")
    claim = worker.claim()
    seen = workers.list_workers(store=store)
    assert [(w.name, w.job_id) for w in seen] == [("w-test", job_id)]
    worker.run_claim(claim)
    assert worker.claim() is None
    assert [(w.name, w.job_id) for w in workers.list_workers(store=store)] == [("w-test", None)]
    worker.run(once=True)
    assert workers.list_workers(store=store) == []
