"""Real worker processes: killed with SIGKILL, stopped with SIGTERM, four at once on one queue.

Timeouts here guard against a hang; they assert nothing about speed.
"""

from __future__ import annotations

import re
import signal

import pytest
from sqlalchemy import select

import workers
from workers.spec.states import JobStatus
from workers.store import migrate
from workers.store.database import Store
from workers.store.models import GenerationRow
from workers.tuning.tuner import Tuner

from .conftest import ENGINE, SMALL, TINY, log_text, spec_dict, wait_until, without_elapsed

pytestmark = pytest.mark.processes

# A job long enough to be killed in its middle: SMALL on the numpy engine; on the
# much faster compiled engine, more generations of the whole 2 s spiral.
CRASH = SMALL if ENGINE == "numpy" else spec_dict(population=20, generations=40, duration=2.0)
# SIGTERM lets the running generation finish and be written first: a job of many short
# generations (200, the most a spec allows), so that it is still running however late the signal arrives
LONG = SMALL if ENGINE == "numpy" else spec_dict(population=20, generations=200, duration=0.5)
CLAIMED = re.compile(r"job (\d+): claimed \(attempt (\d+)\) by (\S+)")
# each optimiser, and a pareto job whose front is stored with each generation
OPTIMISERS = {
    "ga": {},
    "de": {"algorithm": {"name": "de"}},
    "cmaes": {"algorithm": {"name": "cmaes"}},
    "pso": {"algorithm": {"name": "pso"}, "constraints": {"torque_rms_max": 900}},
    "nsga2-pareto": {"objective": {"kind": "pareto"}, "robust": {"noise_seed_count": 2}},
}


@pytest.fixture(scope="module")
def reference_long():
    return workers.run(workers.validate_spec(LONG))


@pytest.fixture(scope="module", params=list(OPTIMISERS))
def crash_job(request):
    """(spec, the history, result and front of its uninterrupted run) of CRASH with each optimiser."""
    spec = {**CRASH, **OPTIMISERS[request.param]}
    tuner, history = Tuner(workers.validate_spec(spec)), []
    while not tuner.done:
        history.append(tuner.step())
    return spec, (history, tuner.result(), tuner.front())


def _job(store, job_id):
    return workers.get(job_id, store=store)


def _attempts_by_generation(store, job_id):
    with store.read() as session:
        rows = session.execute(
            select(GenerationRow.generation, GenerationRow.attempt)
            .where(GenerationRow.job_id == job_id)
            .order_by(GenerationRow.generation)
        ).all()
    return [tuple(row) for row in rows]


def _stop(process, *, timeout=60.0) -> int:
    process.send_signal(signal.SIGTERM)
    return process.wait(timeout=timeout)


def test_a_killed_worker_job_is_resumed_by_another_bit_for_bit(sqlite_store, spawn_worker, crash_job):
    spec, reference_crash = crash_job
    job_id = workers.submit(spec, store=sqlite_store)
    total = workers.validate_spec(spec).ga.generations
    first = spawn_worker(sqlite_store.url)
    wait_until(lambda: _job(sqlite_store, job_id).generations >= 2, timeout=120, what="two generations")
    first.send_signal(signal.SIGKILL)
    assert first.wait(timeout=30) == -signal.SIGKILL
    at_kill = _job(sqlite_store, job_id)
    assert at_kill.status is JobStatus.RUNNING, "the job ended before the kill: make CRASH longer"
    assert at_kill.generations < total and at_kill.lease_owner is not None

    second = spawn_worker(sqlite_store.url)  # claims the job once its lease has expired
    wait_until(lambda: _job(sqlite_store, job_id).status.finished, timeout=180, what="the resumed job to finish")
    assert _stop(second) == 0

    job = _job(sqlite_store, job_id)
    assert job.status is JobStatus.SUCCEEDED and job.attempts == 2, job.error
    assert (job.lost_leases, job.store_faults) == (1, 0)  # a dead worker: a lost lease, not a store fault
    history = workers.history(job_id, store=sqlite_store)
    assert without_elapsed(history) == without_elapsed(reference_crash[0])
    assert job.result == reference_crash[1]
    if job.spec.objective.kind == "pareto":
        assert workers.front(job_id, store=sqlite_store) == reference_crash[2]
    # no generation lost or written twice; the first attempt's rows were kept, the second wrote the rest
    k = at_kill.generations
    assert _attempts_by_generation(sqlite_store, job_id) == [(g, 1 if g <= k else 2) for g in range(1, total + 1)]
    assert f"resuming after generation {k}" in log_text(second)


def test_sigterm_finishes_the_generation_releases_the_job_and_exits_cleanly(sqlite_store, spawn_worker, reference_long):
    job_id = workers.submit(LONG, store=sqlite_store)
    first = spawn_worker(sqlite_store.url)
    wait_until(lambda: _job(sqlite_store, job_id).generations >= 2, timeout=120, what="two generations")
    assert _stop(first) == 0
    released = _job(sqlite_store, job_id)
    assert released.status is JobStatus.QUEUED, "the job ended before SIGTERM: make LONG longer"
    assert released.lease_owner is None and released.attempts == 1
    assert "released" in log_text(first)

    second = spawn_worker(sqlite_store.url, "--once")  # no lease to wait for: the job is queued
    assert second.wait(timeout=180) == 0
    job = _job(sqlite_store, job_id)
    assert job.status is JobStatus.SUCCEEDED and job.attempts == 2
    assert without_elapsed(workers.history(job_id, store=sqlite_store)) == without_elapsed(reference_long[0])
    k, total = released.generations, workers.validate_spec(LONG).ga.generations
    assert _attempts_by_generation(sqlite_store, job_id) == [(g, 1 if g <= k else 2) for g in range(1, total + 1)]


def _exactly_once(store: Store, processes, reference, *, workers_expected: int):
    logs = lambda: "".join(log_text(p) for p in processes)  # noqa: E731
    wait_until(lambda: logs().count(" ready: claiming jobs") >= workers_expected, timeout=120, what="the workers")
    with store.write() as session:  # all at once, so that the workers race for them
        ids = [workers.submit(TINY, session=session) for _ in range(20)]
    wait_until(lambda: all(_job(store, i).status.finished for i in ids), timeout=240, what="all twenty jobs to finish")
    assert all(_stop(p) == 0 for p in processes)

    text = logs()
    assert "database is locked" not in text and "Traceback" not in text, text[-3000:]
    claims = [(int(job), int(attempt)) for job, attempt, _ in CLAIMED.findall(text)]
    assert sorted(claims) == [(i, 1) for i in sorted(ids)]  # each job claimed once, by one worker
    owners = {owner for _, _, owner in CLAIMED.findall(text)}
    for job_id in ids:
        job = _job(store, job_id)
        assert job.status is JobStatus.SUCCEEDED and job.attempts == 1, job.error
        assert _attempts_by_generation(store, job_id) == [(1, 1), (2, 1)]
        # whichever worker ran it, the same spec gave the same history
        assert without_elapsed(workers.history(job_id, store=store)) == without_elapsed(reference[0])
        assert job.result == reference[1]
    return owners


def test_four_worker_processes_on_one_sqlite_file_run_each_job_exactly_once(sqlite_store, spawn_worker, reference_tiny):
    processes = [spawn_worker(sqlite_store.url) for _ in range(4)]
    owners = _exactly_once(sqlite_store, processes, reference_tiny, workers_expected=4)
    assert len(owners) >= 2  # the work was shared


@pytest.mark.postgres
def test_four_worker_processes_on_postgresql_run_each_job_exactly_once(pg_url, spawn_worker, reference_tiny):
    store = Store(pg_url)
    migrate.upgrade(store)
    parent = spawn_worker(pg_url, "--concurrency", "4")  # one parent, four worker processes
    owners = _exactly_once(store, [parent], reference_tiny, workers_expected=4)
    assert len(owners) >= 2
    store.dispose()


def test_once_exits_when_the_queue_is_empty(sqlite_url, spawn_worker):
    process = spawn_worker(sqlite_url, "--once", "--concurrency", "2")
    assert process.wait(timeout=120) == 0
    assert migrate.check_schema(Store(sqlite_url)) is None  # the worker applied the migrations on start
