"""What a job costs the store, kept small without changing what the queue promises.

A claim reads the job's checkpoint in its own statement, and a job's end writes its last
generation, checkpoint, provenance, result and warnings in five; a busy worker reaps now and then, not
at every claim, and no claim meanwhile takes a job the reap would finish; the last generation is
written in one transaction with the job's end, so a fault there loses both and the job resumes to
the same history. And the pool's fork server loads what its processes need without starting the
kernel's OpenMP threads, which a fork would break.
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import time
from datetime import timedelta

import pytest
from sqlalchemy import event

import workers
from tests.helpers.jobs import ENGINE, FAST_QUEUE, REPO, TINY, loaded_by, without_elapsed
from workers.errors import StoreUnavailable
from workers.runtime import queue, writer
from workers.runtime.worker import Outcome, Worker
from workers.settings import Settings
from workers.spec.records import JobWarning
from workers.spec.states import JobStatus
from workers.store.database import utcnow
from workers.store.models import JobRow
from workers.tuning.tuner import Tuner

from .exactly_once import claim_counts, generations_written


def _claim(store, *, now=None, lease_seconds=30.0, max_attempts=3, reap=True):
    with store.write() as session:
        return queue.claim_next(
            session, owner="w", lease_seconds=lease_seconds, max_attempts=max_attempts, now=now, reap=reap
        )


def _submit(store, seed: int) -> int:
    return workers.submit({**TINY, "ga": {**TINY["ga"], "seed": seed}}, store=store)


def _status(store, job_id) -> JobStatus:
    with store.read() as session:
        return JobStatus(session.get(JobRow, job_id, populate_existing=True).status)


def test_a_claim_carries_the_checkpoint_it_resumes_from(store, reference_tiny):
    job_id = workers.submit(TINY, store=store)
    first = _claim(store)
    assert first.job_id == job_id and first.checkpoint is None  # no generation yet
    row = reference_tiny[0][0]
    with store.write() as session:
        queue.record_generation(session, first, row=row, state=b"after one", lease_seconds=30.0)
        queue.release(session, first)
    again = _claim(store)
    assert again.attempt == 2 and again.checkpoint == (1, b"after one")
    with store.read() as session:
        assert queue.load_checkpoint(session, job_id) == again.checkpoint


@contextlib.contextmanager
def _statements(store):
    """The SQL statements the store's driver runs meanwhile (not the transactions' BEGIN and COMMIT)."""
    seen: list[str] = []

    def note(conn, cursor, statement, parameters, context, executemany):
        if statement.split(None, 1)[0].upper() in {"SELECT", "INSERT", "UPDATE", "DELETE"}:
            seen.append(statement)

    event.listen(store.engine, "before_cursor_execute", note)
    try:
        yield seen
    finally:
        event.remove(store.engine, "before_cursor_execute", note)


def test_a_claim_and_a_jobs_end_take_one_statement_each_of_what_they_write(store, reference_tiny):
    job_id = workers.submit(TINY, store=store)
    first = _claim(store, reap=False)
    history = reference_tiny[0]
    with store.write() as session:
        queue.record_generation(session, first, row=history[0], state=b"one", lease_seconds=30.0)
        queue.release(session, first)
    with _statements(store) as claimed:
        again = _claim(store, reap=False)
    # the claim's UPDATE … RETURNING brings the checkpoint: no read of its own
    assert len(claimed) == 1 and again.checkpoint == (1, b"one"), claimed
    found = JobWarning(code="saturated", message="clipped")
    with _statements(store) as ended, store.write() as session:
        queue.record_generation(
            session, again, row=history[1], state=b"two", lease_seconds=30.0, provenance={"by": "this test"}
        )
        queue.finish(session, again, status=JobStatus.SUCCEEDED, result=reference_tiny[1], warnings=[found])
    # fenced write with the provenance, generation, checkpoint (one upsert), fenced end returning
    # the stored warnings, the warnings written back
    assert len(ended) == 5, ended
    job = workers.get(job_id, store=store)
    assert job.status is JobStatus.SUCCEEDED and job.generations == 2 and job.provenance == {"by": "this test"}
    assert job.warnings[-1] == found and job.result == reference_tiny[1]
    with store.read() as session:
        assert queue.load_checkpoint(session, job_id) == (2, b"two")


def test_a_claim_without_the_reap_never_takes_a_job_the_reap_would_finish(store):
    cancelled, spent, fresh = (
        workers.submit({**TINY, "ga": {**TINY["ga"], "seed": s}}, store=store) for s in (1, 2, 3)
    )
    t0 = utcnow()
    held = {_claim(store, now=t0, lease_seconds=1.0, max_attempts=2).job_id for _ in range(3)}
    assert held == {cancelled, spent, fresh}
    workers.cancel(cancelled, store=store)  # a running job: the request waits for its worker, which died
    # the leases expire: the oldest job that may run again is claimed again (a lost lease), `cancelled` is skipped
    t1 = t0 + timedelta(seconds=2)
    assert _claim(store, now=t1, lease_seconds=1.0, max_attempts=2, reap=False).job_id == spent
    # expired again: `spent` has lost as many leases as it may; only `fresh` is claimed without the reap
    t2 = t1 + timedelta(seconds=2)
    assert _claim(store, now=t2, max_attempts=2, reap=False).job_id == fresh
    assert _claim(store, now=t2, max_attempts=2, reap=False) is None
    assert _status(store, cancelled) is JobStatus.RUNNING and _status(store, spent) is JobStatus.RUNNING
    # the reap finishes both, each with its lost lease counted
    assert _claim(store, now=t2, max_attempts=2, reap=True) is None
    assert _status(store, cancelled) is JobStatus.CANCELLED and _status(store, spent) is JobStatus.FAILED
    assert [claim_counts(store, job)["lost_leases"] for job in (cancelled, spent, fresh)] == [1, 2, 1]


def test_a_busy_worker_reaps_once_a_poll_period(store):
    waiting = workers.submit(TINY, store=store)
    worker = Worker(store, settings=Settings(database_url=store.url, **{**FAST_QUEUE, "poll_seconds": 60.0}))
    assert worker.claim().job_id == waiting  # its first claim reaps
    dead = _submit(store, 5)
    _claim(store, lease_seconds=0.01)  # another worker's claim, which it never renews
    workers.cancel(dead, store=store)
    time.sleep(0.05)  # the lease expires
    assert worker.claim() is None  # not reaped within the poll period, and not claimed either
    assert _status(store, dead) is JobStatus.RUNNING
    worker._reaped_at -= 60.0  # the period passed
    assert worker.claim() is None and _status(store, dead) is JobStatus.CANCELLED


def test_a_fault_at_the_jobs_end_loses_its_last_generation_with_it(store, reference_tiny, monkeypatch):
    job_id = workers.submit(TINY, store=store)
    real, calls = writer.finish, []

    def failing_once(session, claim, **values):
        calls.append(values["status"])
        if len(calls) == 1:
            raise StoreUnavailable("the store went away as the job ended")
        return real(session, claim, **values)

    monkeypatch.setattr(writer, "finish", failing_once)
    worker = Worker(store, settings=Settings(database_url=store.url, **FAST_QUEUE))
    assert worker.run_claim(worker.claim()) is Outcome.INTERRUPTED
    # generation 2's row and checkpoint went with the job's end: the job resumes after generation 1
    assert generations_written(store, job_id) == [(1, 1)] and _status(store, job_id) is JobStatus.QUEUED
    claim = worker.claim()
    assert claim.checkpoint[0] == 1
    assert worker.run_claim(claim) is Outcome.SUCCEEDED
    assert calls == [JobStatus.SUCCEEDED, JobStatus.SUCCEEDED]
    job = workers.get(job_id, store=store)
    assert without_elapsed(workers.history(job_id, store=store)) == without_elapsed(reference_tiny[0])
    assert job.result == reference_tiny[1] and generations_written(store, job_id) == [(1, 1), (2, 2)]
    assert job.provenance is not None and claim_counts(store, job_id)["store_faults"] == 1


def test_the_pools_parent_loads_none_of_the_workers_code():
    # its fork server loads it meanwhile, once for all the pool's processes
    assert loaded_by("import workers.runtime.process", of=("numpy", "numba", "pymoo", "scipy")) == []


@pytest.mark.skipif(ENGINE != "compiled" or sys.platform != "linux", reason="the fork server's OpenMP case")
def test_the_fork_servers_preload_leaves_the_kernel_to_the_forked_processes():
    # GNU OpenMP aborts a forked process that uses it after its parent did; a preload that loaded the
    # kernel would kill every worker at its first job
    code = """
import os, numpy as np, sim, workers.runtime.preload
scenario = sim.Scenario(controller="observer_pd", duration=0.01)
gains = {name: np.full((3, 6), 1e3) for name in sim.gain_names("observer_pd")}
pid = os.fork()
if pid == 0:
    cost = sim.evaluate(scenario, gains).cost
    os._exit(0 if np.all(np.isfinite(cost)) else 3)
print(os.waitpid(pid, 0)[1])
"""
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and done.stdout.strip() == "0", done.stderr[-2000:]


@pytest.mark.skipif(sys.platform != "linux", reason="the fork server's case")
def test_the_preload_leaves_cma_to_a_processs_first_cmaes_job_with_the_same_numbers():
    # cma imports scipy.stats, which would cost every pool's start more than the rest of the
    # optimisers together; the driver of a worker's PostgreSQL store is loaded once, before the forks
    spec = {
        "scenario": {"engine": "numpy", "duration": 0.01},
        "algorithm": {"name": "cmaes"},
        "ga": {"seed": 3, "population": 8, "generations": 2},
    }
    code = f"""
import json, os, sys
import workers.runtime.preload
assert "cma" not in sys.modules and "scipy.stats" not in sys.modules and "psycopg" in sys.modules
from workers.tuning.tuner import Tuner
from workers.tuning.validation import validate_spec
read, write = os.pipe()
pid = os.fork()
if pid == 0:
    row = Tuner(validate_spec({spec!r})).step()
    os.write(write, row.model_dump_json(exclude={{"elapsed_s"}}).encode())
    os._exit(0)
os.close(write)
print(os.read(read, 1 << 20).decode())
print(os.waitpid(pid, 0)[1])
"""
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    row, status = done.stdout.strip().splitlines()
    assert status == "0"
    expected = Tuner(workers.validate_spec(spec)).step()
    assert row == expected.model_dump_json(exclude={"elapsed_s"})
