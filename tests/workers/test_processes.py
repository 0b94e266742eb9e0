"""Real worker processes: killed with SIGKILL, stopped with SIGTERM, frozen past their lease, four at
once on one queue. Each job must run exactly once (`exactly_once.assert_exactly_once`); a lease that
expires because a worker was starved of CPU is allowed, and counted.

Timeouts here guard against a hang; they assert nothing about speed. The tests marked `exactly_once`
run a second time in CI beside two busy loops, to hold on a loaded machine too.
"""

from __future__ import annotations

import os
import signal
import sqlite3

import numba
import pytest
from sqlalchemy.engine import make_url

import workers
from tests.helpers.jobs import ENGINE, SMALL, TINY, log_text, spec_dict, wait_until
from workers.runtime.threads import kernel_threads
from workers.spec.states import JobStatus
from workers.store import migrate
from workers.store.database import Store
from workers.tuning.tuner import Tuner

from .exactly_once import CLAIMED, assert_exactly_once, claim_counts, generations_written, lost_lease_lines

# slow: real worker processes, killed and resumed
pytestmark = [pytest.mark.processes, pytest.mark.slow]

# A job long enough to be killed in its middle: SMALL on the numpy engine; on the
# much faster compiled engine, more generations of the whole 2 s spiral.
CRASH = SMALL if ENGINE == "numpy" else spec_dict(population=20, generations=40, duration=2.0)
# SIGTERM lets the running generation finish and be written first: a job of many short
# generations (200, the most a spec allows), so that it is still running however late the signal arrives
LONG = SMALL if ENGINE == "numpy" else spec_dict(population=20, generations=200, duration=0.5)
# The four-worker tests' bound on lost leases: a job whose lease expired under CPU starvation, even
# several times, still runs to its end (the bound itself is tested in test_queue_counters)
STARVED_ATTEMPTS = 20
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


@pytest.fixture(scope="module")
def reference_crash():
    return workers.run(workers.validate_spec(CRASH))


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


def _stop(*processes, timeout=120.0) -> list[int]:
    """SIGTERM all of `processes` at once (an idle worker starved of CPU takes seconds to exit), then
    their exit statuses."""
    for process in processes:
        process.send_signal(signal.SIGTERM)
    return [process.wait(timeout=timeout) for process in processes]


def test_a_killed_worker_job_is_resumed_by_another_bit_for_bit(sqlite_store, spawn_worker, crash_job):
    spec, reference = crash_job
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
    assert _stop(second) == [0]

    assert_exactly_once(sqlite_store, job_id, reference)  # the killed worker's log tells nothing of its end
    # a dead worker: a lost lease, not a store fault
    assert claim_counts(sqlite_store, job_id) == {"attempts": 2, "releases": 0, "store_faults": 0, "lost_leases": 1}
    # the first attempt's rows were kept, the second wrote the rest
    k = at_kill.generations
    assert generations_written(sqlite_store, job_id) == [(g, 1 if g <= k else 2) for g in range(1, total + 1)]
    assert f"resuming after generation {k}" in log_text(second)


def test_sigterm_finishes_the_generation_releases_the_job_and_exits_cleanly(sqlite_store, spawn_worker, reference_long):
    job_id = workers.submit(LONG, store=sqlite_store)
    first = spawn_worker(sqlite_store.url)
    wait_until(lambda: _job(sqlite_store, job_id).generations >= 2, timeout=120, what="two generations")
    assert _stop(first) == [0]
    released = _job(sqlite_store, job_id)
    assert released.status is JobStatus.QUEUED, "the job ended before SIGTERM: make LONG longer"
    assert released.lease_owner is None and released.attempts == 1
    assert "released" in log_text(first)

    second = spawn_worker(sqlite_store.url, "--once")  # no lease to wait for: the job is queued
    assert second.wait(timeout=180) == 0
    assert_exactly_once(sqlite_store, job_id, reference_long, logs=log_text(first) + log_text(second))
    assert claim_counts(sqlite_store, job_id) == {"attempts": 2, "releases": 1, "store_faults": 0, "lost_leases": 0}
    k, total = released.generations, workers.validate_spec(LONG).ga.generations
    assert generations_written(sqlite_store, job_id) == [(g, 1 if g <= k else 2) for g in range(1, total + 1)]


def _stopped(process) -> None:
    """Wait until `process`, a child sent SIGSTOP, has stopped (the signal takes effect asynchronously)."""
    _, status = os.waitpid(process.pid, os.WUNTRACED)  # reports the stop; the child is not reaped
    assert os.WIFSTOPPED(status), status


def _freeze_outside_a_write(process, database: str) -> bool:
    """SIGSTOP `process`; True if it holds no write lock of the SQLite file `database`, else SIGCONT
    it and False. Frozen inside a write it would hold the lock and so stop every worker, not just
    lose its lease."""
    process.send_signal(signal.SIGSTOP)
    _stopped(process)
    probe = sqlite3.connect(database, timeout=0, isolation_level=None)
    try:
        probe.execute("BEGIN IMMEDIATE")
        probe.execute("ROLLBACK")
        return True
    except sqlite3.OperationalError:  # frozen during its write: let it finish, try again
        process.send_signal(signal.SIGCONT)
        return False
    finally:
        probe.close()


def test_a_worker_frozen_past_its_lease_loses_the_job_says_so_once_and_writes_nothing(
    sqlite_store, spawn_worker, reference_crash
):
    """CPU starvation made certain: the worker is stopped (SIGSTOP) for longer than its lease while
    another worker takes its job over, then continued."""
    job_id = workers.submit(CRASH, store=sqlite_store)
    total = workers.validate_spec(CRASH).ga.generations
    first = spawn_worker(sqlite_store.url)
    wait_until(lambda: _job(sqlite_store, job_id).generations >= 2, timeout=120, what="two generations")
    database = make_url(sqlite_store.url).database
    wait_until(lambda: _freeze_outside_a_write(first, database), timeout=60, what="a freeze outside a write")
    try:
        at_freeze = _job(sqlite_store, job_id)
        assert at_freeze.status is JobStatus.RUNNING, "the job ended before the freeze: make CRASH longer"
        second = spawn_worker(sqlite_store.url)  # claims the job once the frozen worker's lease expired
        wait_until(lambda: f"job {job_id}: claimed (attempt 2)" in log_text(second), timeout=120, what="the takeover")
    finally:
        first.send_signal(signal.SIGCONT)
    wait_until(lambda: lost_lease_lines(log_text(first), job_id), timeout=120, what="the frozen worker to notice")
    wait_until(lambda: _job(sqlite_store, job_id).status.finished, timeout=180, what="the job to finish")
    assert _stop(first, second) == [0, 0]

    assert_exactly_once(sqlite_store, job_id, reference_crash, logs=log_text(first) + log_text(second))
    assert claim_counts(sqlite_store, job_id) == {"attempts": 2, "releases": 0, "store_faults": 0, "lost_leases": 1}
    k = at_freeze.generations
    assert generations_written(sqlite_store, job_id) == [(g, 1 if g <= k else 2) for g in range(1, total + 1)]
    [line] = lost_lease_lines(log_text(first), job_id)
    assert f"job {job_id}: attempt 1 no longer holds the lease" in line and line.count(f"job {job_id}") == 1
    assert f"resuming after generation {k}" in log_text(second)


def _exactly_once(store: Store, processes, reference, *, workers_expected: int, store_faults_expected: bool):
    """Twenty jobs submitted at once to the workers of `processes`: each runs exactly once (a lease lost
    to CPU starvation allowed and counted); returns the owners of the claims."""
    logs = lambda: "\n".join(log_text(p) for p in processes)  # noqa: E731
    wait_until(lambda: logs().count(" ready: claiming jobs") >= workers_expected, timeout=300, what="the workers")
    with store.write() as session:  # all at once, so that the workers race for them
        ids = [workers.submit(TINY, session=session) for _ in range(20)]
    wait_until(lambda: all(_job(store, i).status.finished for i in ids), timeout=600, what="all twenty jobs to finish")
    assert _stop(*processes) == [0] * len(processes)

    text = logs()
    assert "Traceback" not in text, text[-3000:]
    for job_id in ids:  # whichever workers ran it, and however often, the same spec gave the same history
        assert_exactly_once(store, job_id, reference, logs=text)
    counts = [claim_counts(store, job_id) for job_id in ids]
    assert all(count["releases"] == 0 for count in counts)  # no worker stopped while a job ran
    if not store_faults_expected:
        assert "database is locked" not in text and all(count["store_faults"] == 0 for count in counts), counts
    claims = CLAIMED.findall(text)
    assert {int(job) for job, _, _ in claims} == set(ids)  # and no other job
    return {owner for _, _, owner in claims}


@pytest.mark.exactly_once
def test_four_worker_processes_on_one_sqlite_file_run_each_job_exactly_once(sqlite_store, spawn_worker, reference_tiny):
    processes = [spawn_worker(sqlite_store.url, max_attempts=STARVED_ATTEMPTS) for _ in range(4)]
    # a worker starved inside its write holds the lock; the others wait for it within the busy
    # timeout (30 s): no store fault
    owners = _exactly_once(sqlite_store, processes, reference_tiny, workers_expected=4, store_faults_expected=False)
    assert len(owners) >= 2  # the work was shared


@pytest.mark.postgres
@pytest.mark.exactly_once
def test_four_worker_processes_on_postgresql_run_each_job_exactly_once(pg_url, spawn_worker, reference_tiny):
    store = Store(pg_url)
    migrate.upgrade(store)
    parent = spawn_worker(pg_url, "--concurrency", "4", max_attempts=STARVED_ATTEMPTS)  # one parent, four workers
    # a worker starved inside a transaction for a third of its lease has its session ended by the
    # server (`connections.worker_session_options`): a store fault, by design, and counted
    owners = _exactly_once(store, [parent], reference_tiny, workers_expected=4, store_faults_expected=True)
    assert len(owners) >= 2
    # each on its share of the cores (one thread on a host of four cores or fewer), and the histories
    # the same bits as this process's, which simulated on all of numba's threads
    threads = min(kernel_threads(0, 4), numba.config.NUMBA_NUM_THREADS)
    assert log_text(parent).count(f"simulating on {threads} thread(s)") == 4
    store.dispose()


def test_once_exits_when_the_queue_is_empty(sqlite_url, spawn_worker):
    process = spawn_worker(sqlite_url, "--once", "--concurrency", "2")
    assert process.wait(timeout=120) == 0
    assert migrate.check_schema(Store(sqlite_url)) is None  # the worker applied the migrations on start
