"""How a job's claims end, counted apart (revision 0004): store faults are never bounded, lost
leases are; every claim but the one that finishes the job is counted by how it ended; a worker back
from an outage leaves expired leases alone; a claim whose answer was lost is handed back; a worker
that finds its lease lost says so naming the job once. On SQLite and PostgreSQL, with an explicit
clock (nothing here sleeps)."""

from __future__ import annotations

import json
import logging
import threading
from datetime import UTC, datetime, timedelta

import psycopg
import pytest
from sqlalchemy import text
from sqlalchemy.engine import make_url

import sim
import workers
from tests.helpers.jobs import FAST_QUEUE, TINY, spec_dict
from workers.errors import LeaseLost
from workers.runtime import queue
from workers.runtime import worker as worker_module
from workers.runtime.wakeup import CHANNEL, Wakeup
from workers.runtime.worker import Outcome, Worker
from workers.settings import Settings
from workers.spec.states import JobStatus
from workers.store import migrate
from workers.store.database import Store, utcnow

from .exactly_once import LEASE_LOST, claim_counts, claims_not_ended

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
    assert claims_not_ended(claim_counts(store, job_id)) == 0  # reaped: its last claim ended with its lease


def test_every_claim_but_the_one_that_finishes_the_job_is_counted_by_how_it_ended(store):
    """attempts = releases + store_faults + lost_leases + the claims no counter ended (1 while a
    claim runs and after the claim that finished the job, 0 while the job is queued): the invariant
    the exactly-once tests assert of jobs whose leases expired under load."""
    job_id = workers.submit(TINY, store=store)

    def counted(not_ended: int) -> dict[str, int]:
        counts = claim_counts(store, job_id)
        assert claims_not_ended(counts) == not_ended, counts
        return counts

    def claim(owner: str, now: datetime):
        claimed = _claim(store, owner, now=now, max_attempts=10)
        assert claimed is not None and claimed.job_id == job_id
        counted(1)
        return claimed

    with store.write() as session:  # a clean shutdown hands it back
        queue.release(session, claim("w1", T0))
    counted(0)
    with store.write() as session:  # a store fault interrupts it
        queue.release(session, claim("w2", T0), store_fault=True)
    counted(0)
    claim("w3", T0)
    cut_off = claim("w4", T0 + EXPIRED)  # w3's lease expired: w3 lost it
    claim("w5", T0 + 2 * EXPIRED)  # w4's too, but w4 was cut off from the store: a store fault
    with store.write() as session:
        assert queue.count_store_fault(session, cut_off)
        assert queue.release_orphans(session, owner="w5") == [job_id]  # w5 never heard of its claim
    counted(0)
    last = claim("w6", T0 + 2 * EXPIRED)
    with store.write() as session:
        queue.finish(session, last, status=JobStatus.SUCCEEDED)
    assert counted(1) == {"attempts": 6, "releases": 1, "store_faults": 3, "lost_leases": 1}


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


# ----------------------------------------------------------------------------- the lost lease's log line
def _lease_lost_lines(caplog) -> list[str]:
    """What the worker logged of the lease it lost."""
    return [record.getMessage() for record in caplog.records if LEASE_LOST in record.getMessage()]


def _take_over(store, job_id: int) -> None:
    """Claim the job as another worker does once its lease expired."""
    taken = _claim(store, owner="the other worker", now=utcnow() + EXPIRED, max_attempts=10)
    assert taken is not None and taken.job_id == job_id and taken.attempt == 2


def _worker(store, **changes) -> Worker:
    return Worker(store, settings=Settings(database_url=store.url, **{**FAST_QUEUE, **changes}), name="late")


def test_a_worker_whose_write_finds_its_lease_lost_logs_the_job_once(sqlite_store, caplog):
    caplog.set_level(logging.WARNING, logger=worker_module.__name__)
    job_id = workers.submit(TINY, store=sqlite_store)
    late = _worker(sqlite_store)
    claim = late.claim()
    _take_over(sqlite_store, job_id)  # before the late worker's first write
    assert late.run_claim(claim) is Outcome.LOST
    assert _lease_lost_lines(caplog) == [f"job {job_id}: attempt 1 no longer holds the lease; stopping without writing"]


class _Told(threading.Event):
    """An event that also sets `also` once set itself."""

    def __init__(self, also: threading.Event):
        super().__init__()
        self.also = also

    def set(self) -> None:
        super().set()
        self.also.set()


def test_a_worker_whose_heartbeat_finds_its_lease_lost_logs_the_job_once(sqlite_store, caplog, monkeypatch):
    """The job is taken over while its first generation simulates; the generation waits until the
    heartbeat has found the lease lost, so the worker learns it from the heartbeat."""
    caplog.set_level(logging.WARNING, logger=worker_module.__name__)
    job_id = workers.submit(spec_dict(population=4, generations=3, duration=0.1), store=sqlite_store)
    noticed = threading.Event()

    class TellingHeartbeat(worker_module.Heartbeat):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.lost = _Told(noticed)

    real = sim.evaluate_scenarios

    def taken_over_meanwhile(scenarios, gains, **kwargs):
        if not noticed.is_set():
            _take_over(sqlite_store, job_id)
            assert noticed.wait(timeout=60), "the heartbeat never found the lease lost"
        return real(scenarios, gains, **kwargs)

    monkeypatch.setattr(worker_module, "Heartbeat", TellingHeartbeat)
    monkeypatch.setattr(sim, "evaluate_scenarios", taken_over_meanwhile)
    late = _worker(sqlite_store, heartbeat_seconds=0.05)
    assert late.run_claim(late.claim()) is Outcome.LOST
    assert _lease_lost_lines(caplog) == [
        f"job {job_id}: attempt 1 no longer holds the lease (seen by the heartbeat); stopping without writing"
    ]
    assert workers.history(job_id, store=sqlite_store) == []  # its first generation was fenced out
