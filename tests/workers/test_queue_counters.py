"""How a job's claims end, counted apart (revision 0004): store faults are never bounded, lost
leases are; a worker back from an outage leaves expired leases alone; a claim whose answer was
lost is handed back. On SQLite and PostgreSQL, with an explicit clock (nothing here sleeps)."""

from __future__ import annotations

import json
import threading
from datetime import UTC, datetime, timedelta

import psycopg
import pytest
from sqlalchemy import text
from sqlalchemy.engine import make_url

import workers
from workers.errors import LeaseLost
from workers.runtime import queue
from workers.runtime.wakeup import CHANNEL, Wakeup
from workers.settings import Settings
from workers.spec.states import JobStatus
from workers.store import migrate
from workers.store.database import Store

from .conftest import TINY

T0 = datetime(2026, 12, 13, 12, 0, 0, tzinfo=UTC)
LEASE = 30.0
EXPIRED = timedelta(seconds=LEASE + 1)


def _claim(store, owner="w1", *, now=T0, max_attempts=3, reclaim_expired=True):
    with store.write() as session:
        return queue.claim_next(
            session,
            owner=owner,
            lease_seconds=LEASE,
            max_attempts=max_attempts,
            now=now,
            reclaim_expired=reclaim_expired,
        )


def _counts(store, job_id) -> tuple[int, int, int]:
    job = workers.get(job_id, store=store)
    return job.attempts, job.store_faults, job.lost_leases


def test_store_faults_are_counted_apart_and_never_bounded(store):
    job_id = workers.submit(TINY, store=store)
    for attempt in range(1, 11):  # ten store faults with a bound of one attempt
        claim = _claim(store, now=T0 + timedelta(seconds=attempt), max_attempts=1)
        assert claim is not None and claim.attempt == attempt
        with store.write() as session:
            assert queue.release(session, claim, store_fault=True) is JobStatus.QUEUED
    assert _counts(store, job_id) == (10, 10, 0)
    assert workers.get(job_id, store=store).status is JobStatus.QUEUED


def test_a_lost_lease_is_counted_when_the_job_is_claimed_again_and_bounds_it(store):
    job_id = workers.submit(TINY, store=store)
    first = _claim(store)
    assert _counts(store, job_id) == (1, 0, 0)
    second = _claim(store, owner="w2", now=T0 + EXPIRED, max_attempts=2)
    assert second.attempt == 2 and _counts(store, job_id) == (2, 0, 1)
    with store.write() as session, pytest.raises(LeaseLost):
        queue.renew(session, first, lease_seconds=LEASE)
    assert _claim(store, owner="w3", now=T0 + 2 * EXPIRED, max_attempts=2) is None
    job = workers.get(job_id, store=store)
    assert job.status is JobStatus.FAILED and "gave up after 2 attempts" in job.error and job.lost_leases == 2


def test_a_store_fault_noted_after_a_takeover_turns_the_lost_lease_into_a_store_fault(store):
    job_id = workers.submit(TINY, store=store)
    cut_off = _claim(store)  # its worker lost the store for longer than the lease
    _claim(store, owner="w2", now=T0 + EXPIRED)
    assert _counts(store, job_id) == (2, 0, 1)
    with store.write() as session:
        assert queue.count_store_fault(session, cut_off)
    assert _counts(store, job_id) == (2, 1, 0)


def test_just_after_an_outage_expired_leases_are_left_alone(store):
    expired = workers.submit(TINY, store=store)
    _claim(store)
    waiting = workers.submit(TINY, store=store)
    # max_attempts=1: a reaper would fail the expired job at once; it is neither reaped nor taken
    claim = _claim(store, owner="back", now=T0 + EXPIRED, max_attempts=1, reclaim_expired=False)
    assert claim.job_id == waiting
    assert _claim(store, owner="back", now=T0 + EXPIRED, max_attempts=1, reclaim_expired=False) is None
    assert workers.get(expired, store=store).status is JobStatus.RUNNING
    assert _counts(store, expired) == (1, 0, 0)


def test_a_claim_whose_answer_was_lost_is_handed_back_as_a_store_fault(store):
    job_id = workers.submit(TINY, store=store)
    _claim(store, owner="me")  # committed, but "me" saw an error
    other = workers.submit(TINY, store=store)
    _claim(store, owner="someone else")
    with store.write() as session:
        assert queue.release_orphans(session, owner="me") == [job_id]
    job = workers.get(job_id, store=store)
    assert job.status is JobStatus.QUEUED and job.lease_owner is None and (job.store_faults, job.lost_leases) == (1, 0)
    assert workers.get(other, store=store).status is JobStatus.RUNNING


def test_a_store_fault_release_of_a_job_asked_to_cancel_cancels_it(store):
    job_id = workers.submit(TINY, store=store)
    claim = _claim(store)
    workers.cancel(job_id, store=store)
    with store.write() as session:
        assert queue.release(session, claim, store_fault=True) is JobStatus.CANCELLED
    assert _counts(store, job_id) == (1, 1, 0)


def test_has_queued(store):
    with store.read() as session:
        assert not queue.has_queued(session)
    workers.submit(TINY, store=store)
    with store.read() as session:
        assert queue.has_queued(session)
    _claim(store)
    with store.read() as session:
        assert not queue.has_queued(session)


def test_upgrading_a_0002_store_counts_the_lost_leases_its_counters_imply(store_url):
    store = Store(store_url)
    migrate.upgrade(store, "0002")
    spec = json.dumps(workers.validate_spec(TINY).model_dump(mode="json"))
    # (status, attempts, releases) -> the lost leases 0004 infers
    jobs = {("queued", 0, 0): 0, ("queued", 3, 1): 2, ("running", 3, 0): 2, ("succeeded", 1, 0): 0}
    with store.write() as session:
        for i, (status, attempts, releases) in enumerate(jobs, start=1):
            session.execute(
                text(
                    "INSERT INTO jobs (id, spec, spec_hash, status, priority, attempts, releases, cancel_requested, "
                    "created_at) VALUES (:id, :spec, :hash, :status, 0, :attempts, :releases, false, "
                    "'2026-12-13 12:00:00')"
                ),
                {"id": i, "spec": spec, "hash": "x" * 64, "status": status, "attempts": attempts, "releases": releases},
            )
    migrate.upgrade(store)
    for i, lost in enumerate(jobs.values(), start=1):
        job = workers.get(i, store=store)
        assert (job.lost_leases, job.store_faults) == (lost, 0)
    migrate.downgrade(store, "0002")
    migrate.upgrade(store)
    store.dispose()


@pytest.mark.postgres
def test_postgres_notifies_when_a_job_is_queued(pg_url):
    store = Store(pg_url)
    migrate.upgrade(store)
    url = make_url(pg_url)
    with psycopg.connect(
        host=url.host, port=url.port, user=url.username, dbname=url.database, autocommit=True
    ) as listener:
        listener.execute(f"LISTEN {CHANNEL}")
        job_id = workers.submit(TINY, store=store)
        claim = _claim(store)
        with store.write() as session:
            queue.release(session, claim)
        payloads = [note.payload for note in listener.notifies(timeout=5, stop_after=2)]
    assert payloads == [str(job_id), str(job_id)]  # submitted, then handed back
    store.dispose()


@pytest.mark.parametrize("backend", ["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def test_an_idle_worker_wakes_for_a_new_job_before_its_next_claim(backend, request):
    """The poll between claims is long here (60 s): only the wakeup (NOTIFY, or the cheap read) can
    make the waiting worker return promptly. The timeout guards a hang; it is not a speed test."""
    store = Store(request.getfixturevalue("sqlite_url" if backend == "sqlite" else "pg_url"))
    migrate.upgrade(store)
    settings = Settings(database_url=store.url, idle_check_seconds=0.05 if backend == "sqlite" else 60.0)
    wakeup = Wakeup(store, check_seconds=settings.idle_check_seconds)
    stop = threading.Event()
    assert wakeup.wait(0.0, stop) is False  # nothing queued; on PostgreSQL it listens from now on
    woke = []
    waiter = threading.Thread(target=lambda: woke.append(wakeup.wait(60.0, stop)))
    waiter.start()
    try:
        workers.submit(TINY, store=store)
        waiter.join(timeout=30)
        assert woke == [True]
    finally:
        stop.set()
        waiter.join()
        wakeup.close()
        store.dispose()


@pytest.mark.postgres
def test_notifications_that_came_while_the_worker_was_busy_wake_it_once(pg_url):
    store = Store(pg_url)
    migrate.upgrade(store)
    wakeup = Wakeup(store, check_seconds=60.0)
    stop = threading.Event()
    try:
        assert wakeup.wait(0.0, stop) is False  # listening from now on
        for _ in range(20):  # submitted while the worker runs a job
            workers.submit(TINY, store=store)
        assert wakeup.wait(30.0, stop) is True
        # one claim answers them all: not a wake per submission (a straggler may still come late)
        assert sum(wakeup.wait(0.2, stop) for _ in range(10)) <= 2
    finally:
        wakeup.close()
        store.dispose()
