"""PostgreSQL faults under running jobs, for real: the tests' own server SIGKILLed and restarted,
a worker's backend terminated mid-write, the database turned read-only. Every job ends succeeded
with the history and result of an uninterrupted run; no job is logged as failed; an outage counts
as a store fault of the job, never as an attempt.

The first test runs worker processes; the others run a worker in a thread of the test process
(the same code, without a process start's kernel load). Timeouts guard against a hang; they
assert nothing about speed.
"""

from __future__ import annotations

import time

import pytest
from sqlalchemy import text

import workers
from tests.helpers.faults import (
    DEFAULT_QUEUE,
    FAULT_QUEUE,
    LONG,
    assert_as_uninterrupted,
    assert_consistent,
    assert_no_failure_logged,
    generations_of,
    outage_lines,
    wait_finished,
)
from tests.helpers.jobs import log_text, wait_until
from workers.spec.states import JobStatus
from workers.store.database import Store

# slow: a PostgreSQL server of its own, killed and restarted under jobs
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def reference_long():
    return workers.run(workers.validate_spec(LONG))


def _running_past(store: Store, job_ids, generation: int) -> list[int]:
    jobs = [workers.get(job_id, store=store) for job_id in job_ids]
    return [job.id for job in jobs if job.status is JobStatus.RUNNING and job.generations >= generation]


@pytest.mark.processes
def test_a_server_killed_and_restarted_under_running_jobs_loses_nothing(
    pg_server, own_pg_url, spawn_worker, reference_long
):
    store = Store(own_pg_url)
    job_ids = [workers.submit(LONG, store=store) for _ in range(2)]
    processes = [spawn_worker(own_pg_url, **FAULT_QUEUE) for _ in range(2)]
    running = wait_until(
        lambda: len(_running_past(store, job_ids, 3)) == 2 and _running_past(store, job_ids, 3),
        timeout=120,
        what="both jobs running, past generation 3",
    )
    pg_server.kill()
    time.sleep(FAULT_QUEUE["lease_seconds"] + 1.0)  # longer than a lease: the leases expire in the outage
    pg_server.start()
    wait_finished(store, job_ids)
    for job_id in job_ids:
        assert_as_uninterrupted(store, job_id, reference_long)
    jobs = [workers.get(job_id, store=store) for job_id in job_ids]
    # both running jobs were interrupted, and that counts as a store fault, not as a lost lease
    assert sorted(running) == sorted(job_ids) and all(job.store_faults >= 1 for job in jobs)
    assert all(job.lost_leases == 0 and job.attempts == 1 + job.store_faults for job in jobs)
    for process in processes:  # one line when the store went away, one when it answered again
        assert_no_failure_logged(log_text(process))
        assert outage_lines(log_text(process)) == (1, 1)
    store.dispose()


def _lock_waiters(admin) -> list[int]:
    with admin.connect() as connection:
        return list(
            connection.execute(
                text(
                    "SELECT pid FROM pg_stat_activity WHERE datname = current_database() "
                    "AND wait_event_type = 'Lock' AND pid <> pg_backend_pid()"
                )
            ).scalars()
        )


def test_a_worker_backend_terminated_mid_write_does_not_fail_the_job(
    pg_server, own_pg_url, worker_thread, reference_long
):
    """The issue's reproduction: a row lock held on the running job (as from psql), then the
    worker's waiting backends terminated with pg_terminate_backend (AdminShutdown)."""
    store = Store(own_pg_url)
    job_id = workers.submit(LONG, store=store)
    worker_thread(own_pg_url, **FAULT_QUEUE)
    wait_until(lambda: generations_of(store, job_id) >= 2, timeout=120, what="two generations")
    admin = pg_server.admin(own_pg_url.rsplit("/", 1)[1])
    with admin.connect() as holder:
        holder.execute(text("BEGIN"))
        holder.execute(text("SELECT id FROM jobs WHERE id = :id FOR UPDATE"), {"id": job_id})
        # the generation writer and the heartbeat both come to wait for the row
        waiters = wait_until(
            lambda: len(_lock_waiters(admin)) >= 2 and _lock_waiters(admin),
            timeout=60,
            what="the worker's writes to wait on the row lock",
        )
        assert_consistent(store, job_id)
        with admin.connect() as killer:
            for pid in waiters:
                killer.execute(text("SELECT pg_terminate_backend(:pid)"), {"pid": pid})
        holder.execute(text("ROLLBACK"))
    wait_finished(store, [job_id])
    assert_as_uninterrupted(store, job_id, reference_long)
    job = workers.get(job_id, store=store)
    assert job.store_faults == 1 and job.lost_leases == 0 and job.attempts == 2
    log = worker_thread.log()
    assert_no_failure_logged(log)
    assert "interrupted by a store fault (AdminShutdown: terminating connection due to administrator command" in log
    admin.dispose()
    store.dispose()


# long enough that the third outage still finds it running: the job gets through its generations
# between two outages faster than the test notices the progress it waits for
THREE_OUTAGES = {**LONG, "ga": {**LONG["ga"], "generations": 200}}


def test_three_outages_in_one_job_with_the_default_settings(pg_server, own_pg_url, worker_thread):
    reference_long = workers.run(workers.validate_spec(THREE_OUTAGES))
    store = Store(own_pg_url)
    job_id = workers.submit(THREE_OUTAGES, store=store)
    worker_thread(own_pg_url, **DEFAULT_QUEUE)
    written = 0
    for outage in range(3):
        # each outage after the job has moved on from the last one: two kills close together would
        # be one outage to the worker, still backing off from the first
        wait_until(
            lambda at=written + 3: generations_of(store, job_id) >= at,
            timeout=120,
            what=f"progress before outage {outage + 1}",
        )
        written = generations_of(store, job_id)
        pg_server.kill()
        time.sleep(1.0)
        pg_server.start()
    wait_finished(store, [job_id])
    assert_as_uninterrupted(store, job_id, reference_long)
    job = workers.get(job_id, store=store)
    # three store faults, no lease lost: HEXAROT_MAX_ATTEMPTS (3 by default) was never approached
    assert (job.store_faults, job.lost_leases, job.attempts) == (3, 0, 4)
    log = worker_thread.log()
    assert_no_failure_logged(log)
    assert outage_lines(log) == (3, 3)
    store.dispose()


def test_a_database_turned_read_only_and_back_loses_nothing(pg_server, own_pg_url, worker_thread, reference_long):
    """As after a failover to a standby: writes fail with ReadOnlySqlTransaction (SQLSTATE 25006)."""
    store = Store(own_pg_url)
    job_id = workers.submit(LONG, store=store)
    worker_thread(own_pg_url, **FAULT_QUEUE)
    wait_until(lambda: generations_of(store, job_id) >= 2, timeout=120, what="two generations")
    admin = pg_server.admin()
    with admin.connect() as connection:
        connection.execute(text("ALTER SYSTEM SET default_transaction_read_only = on"))
        connection.execute(text("SELECT pg_reload_conf()"))
        wait_until(lambda: "ReadOnlySqlTransaction" in worker_thread.log(), timeout=60, what="a read-only fault")
        assert_consistent(store, job_id)
        connection.execute(text("SET default_transaction_read_only = off"))  # this session may write again
        connection.execute(text("ALTER SYSTEM RESET default_transaction_read_only"))
        connection.execute(text("SELECT pg_reload_conf()"))
    admin.dispose()
    wait_finished(store, [job_id])
    assert_as_uninterrupted(store, job_id, reference_long)
    assert workers.get(job_id, store=store).store_faults >= 1
    assert_no_failure_logged(worker_thread.log())
    store.dispose()
