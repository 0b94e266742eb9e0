"""SQLite faults under running jobs, for real: the store's disk filled up (a 1 MiB tmpfs, as root)
and freed, the database locked by another connection past the busy timeout. Every job ends
succeeded, bit-identical to a run on a normal disk; no job is logged as failed.

Timeouts guard against a hang; they assert nothing about speed.
"""

from __future__ import annotations

import sqlite3
import time

import pytest

import workers
from tests.helpers.faults import (
    FAULT_QUEUE,
    assert_as_uninterrupted,
    assert_consistent,
    assert_no_failure_logged,
    fill,
    generations_of,
    outage_lines,
    wait_finished,
)
from tests.helpers.jobs import spec_dict, wait_until
from workers.store import migrate
from workers.store.database import Store

# slow: jobs riding out locked and full stores
pytestmark = pytest.mark.slow

JOB = spec_dict(population=20, generations=30, duration=0.5)
SEEDS = (11, 12)


@pytest.fixture(scope="module")
def references():
    """Each seed's job run uninterrupted in this process, no store at all."""
    return {seed: workers.run(workers.validate_spec({**JOB, "ga": {**JOB["ga"], "seed": seed}})) for seed in SEEDS}


def _submit_all(store) -> dict[int, int]:
    return {workers.submit({**JOB, "ga": {**JOB["ga"], "seed": seed}}, store=store): seed for seed in SEEDS}


def test_a_full_disk_then_freed_loses_no_job(small_tmpfs, worker_thread, references):
    url = f"sqlite:///{small_tmpfs / 'jobs.db'}"
    store = Store(url)
    migrate.upgrade(store)
    jobs = _submit_all(store)
    worker_thread(url, **FAULT_QUEUE)
    first = next(iter(jobs))
    wait_until(lambda: generations_of(store, first) >= 3, timeout=120, what="three generations")
    filler = fill(small_tmpfs)
    wait_until(
        lambda: "interrupted by a store fault (OperationalError: database or disk is full)" in worker_thread.log(),
        timeout=60,
        what="a write to meet the full disk",
    )
    for job_id in jobs:  # readers still see consistent jobs while the disk is full
        assert_consistent(store, job_id)
    time.sleep(0.5)  # the worker keeps trying against the full disk
    filler.unlink()
    wait_finished(store, jobs)
    for job_id, seed in jobs.items():
        assert_as_uninterrupted(store, job_id, references[seed])
    faults = [workers.get(job_id, store=store) for job_id in jobs]
    assert sum(job.store_faults for job in faults) >= 1 and all(job.lost_leases == 0 for job in faults)
    assert_no_failure_logged(worker_thread.log())
    store.dispose()


def test_a_store_locked_past_the_busy_timeout_loses_no_job(sqlite_url, worker_thread, references):
    """Another process holds the write lock longer than the workers' busy timeout ("database is locked")."""
    store = Store(sqlite_url)
    migrate.upgrade(store)
    jobs = _submit_all(store)
    worker_thread(sqlite_url, **FAULT_QUEUE, sqlite_busy_timeout_seconds=0.2)
    first = next(iter(jobs))
    wait_until(lambda: generations_of(store, first) >= 3, timeout=120, what="three generations")
    locker = sqlite3.connect(sqlite_url.removeprefix("sqlite:///"), isolation_level=None)
    locker.execute("BEGIN IMMEDIATE")  # the write lock, as a long transaction of another program holds it
    try:
        wait_until(
            lambda: "interrupted by a store fault (OperationalError: database is locked)" in worker_thread.log(),
            timeout=60,
            what="a write to time out on the lock",
        )
        assert_consistent(store, first)
        time.sleep(0.5)
    finally:
        locker.execute("ROLLBACK")
        locker.close()
    wait_finished(store, jobs)
    for job_id, seed in jobs.items():
        assert_as_uninterrupted(store, job_id, references[seed])
    assert workers.get(first, store=store).store_faults >= 1
    log = worker_thread.log()
    assert_no_failure_logged(log)
    went, back = outage_lines(log)
    assert went == back >= 1
    store.dispose()
