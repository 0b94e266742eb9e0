"""The worker in this process: runs jobs to the end, cancels, fails cleanly, stops when asked."""

from __future__ import annotations

import sqlite3
import threading

import numpy as np
import pytest

import sim
import workers
from tests.helpers.jobs import FAST_QUEUE, SMALL, TINY, spec_dict, wait_until, without_elapsed
from workers.runtime import queue
from workers.runtime.worker import Outcome, Worker
from workers.settings import Settings
from workers.spec.states import JobStatus
from workers.store import migrate
from workers.store.database import Store
from workers.store.models import JobRow
from workers.tuning.tuner import Tuner


def _worker(store, **changes) -> Worker:
    return Worker(store, settings=Settings(database_url=store.url, **{**FAST_QUEUE, **changes}), name="test-worker")


@pytest.mark.slow
def test_a_job_runs_to_success_and_its_stored_figures_are_exact(sqlite_store, reference_small):
    job_id = workers.submit(SMALL, store=sqlite_store)
    assert _worker(sqlite_store).run(once=True) == 1
    job = workers.get(job_id, store=sqlite_store)
    history = workers.history(job_id, store=sqlite_store)
    assert job.status is JobStatus.SUCCEEDED and job.error is None and job.attempts == 1
    assert job.generations == 4 and [row.generation for row in history] == [1, 2, 3, 4]
    # elitism: the best cost never rises
    assert all(b.best_cost <= a.best_cost for a, b in zip(history, history[1:], strict=False))
    # the stored best cost is sim.evaluate of the stored best gains, exactly
    scenario = Tuner(job.spec).scenario
    gains = {name: np.array(values) for name, values in job.result.gains.items()}
    assert sim.evaluate(scenario, gains).cost[0] == job.result.cost == history[-1].best_cost
    # and the stored run is the in-process run, bit for bit
    assert without_elapsed(history) == without_elapsed(reference_small[0])
    assert job.result == reference_small[1]
    assert job.result.spec_hash == job.spec_hash
    assert job.provenance["robot_digest"] == sim.Robot.default().digest()
    assert {"hexarot-tune", "numpy", "pymoo", "python"} <= set(job.provenance)


def test_a_failing_job_stores_its_error_and_the_worker_goes_on(sqlite_store, monkeypatch):
    real = sim.evaluate_scenarios
    calls = {"n": 0}

    def flaky(scenarios, gains, **kwargs):
        calls["n"] += 1
        if calls["n"] == 1:
            raise RuntimeError("the plant caught fire")
        return real(scenarios, gains, **kwargs)

    monkeypatch.setattr(sim, "evaluate_scenarios", flaky)
    failing = workers.submit(TINY, store=sqlite_store)
    fine = workers.submit(TINY, store=sqlite_store)
    assert _worker(sqlite_store).run(once=True) == 2
    job = workers.get(failing, store=sqlite_store)
    assert job.status is JobStatus.FAILED and job.error == "RuntimeError: the plant caught fire"
    assert job.finished_at is not None and job.lease_owner is None
    assert workers.get(fine, store=sqlite_store).status is JobStatus.SUCCEEDED


def test_a_spec_that_no_longer_builds_fails_with_the_field(sqlite_store):
    job_id = workers.submit(TINY, store=sqlite_store)
    with sqlite_store.write() as session:  # a stored spec this code cannot run (as after a bad migration)
        row = session.get(JobRow, job_id)
        row.spec = {**row.spec, "scenario": {**row.spec["scenario"], "trajectory_params": {"radius": 0.5}}}
    _worker(sqlite_store).run(once=True)
    job = workers.get(job_id, store=sqlite_store)
    assert job.status is JobStatus.FAILED and "out of reach" in job.error


def test_cancellation_stops_a_running_job_within_one_generation(sqlite_store):
    job_id = workers.submit(spec_dict(population=4, generations=200, duration=0.1), store=sqlite_store)
    worker = _worker(sqlite_store)
    thread = threading.Thread(target=worker.run, kwargs={"once": True})
    thread.start()
    try:
        wait_until(lambda: workers.get(job_id, store=sqlite_store).generations >= 2, timeout=60, what="two generations")
        at_cancel = workers.cancel(job_id, store=sqlite_store).generations
        wait_until(lambda: workers.get(job_id, store=sqlite_store).status.finished, timeout=60, what="the cancel")
    finally:
        worker.stop.set()
        thread.join()
    job = workers.get(job_id, store=sqlite_store)
    assert job.status is JobStatus.CANCELLED and job.result is None
    assert at_cancel <= job.generations <= at_cancel + 1  # the generation running at the request finished
    assert len(workers.history(job_id, store=sqlite_store)) == job.generations


def test_a_stop_request_releases_the_job_at_a_generation_boundary(sqlite_store, reference_small, monkeypatch):
    job_id = workers.submit(SMALL, store=sqlite_store)
    first = _worker(sqlite_store)
    real_step = Tuner.step

    def step_then_stop(tuner):  # as if SIGTERM came while generation 2 simulated
        row = real_step(tuner)
        if row.generation == 2:
            first.stop.set()
        return row

    monkeypatch.setattr(Tuner, "step", step_then_stop)
    assert first.run_claim(first.claim()) is Outcome.RELEASED
    job = workers.get(job_id, store=sqlite_store)
    assert job.status is JobStatus.QUEUED and job.generations == 2 and job.lease_owner is None
    # another worker resumes from generation 2 and ends where an uninterrupted run ends
    assert _worker(sqlite_store).run(once=True) == 1
    job = workers.get(job_id, store=sqlite_store)
    assert job.status is JobStatus.SUCCEEDED and job.attempts == 2
    assert without_elapsed(workers.history(job_id, store=sqlite_store)) == without_elapsed(reference_small[0])


def test_a_worker_that_lost_its_lease_writes_nothing_more(sqlite_store):
    job_id = workers.submit(spec_dict(population=4, generations=3, duration=0.1), store=sqlite_store)
    slow = _worker(sqlite_store)
    claim = slow.claim()
    # another worker takes the job over (as after an expired lease) before the first writes anything
    with sqlite_store.write() as session:
        session.get(JobRow, job_id).attempts += 1
    assert slow.run_claim(claim) is Outcome.LOST
    assert workers.history(job_id, store=sqlite_store) == []
    assert workers.get(job_id, store=sqlite_store).status is JobStatus.RUNNING


@pytest.mark.slow
def test_the_heartbeat_keeps_a_long_generation_leased(sqlite_store, monkeypatch):
    real = sim.evaluate_scenarios
    stall = threading.Event()

    def slow(scenarios, gains, **kwargs):
        stall.wait(1.2)  # a generation three times longer than the lease
        return real(scenarios, gains, **kwargs)

    monkeypatch.setattr(sim, "evaluate_scenarios", slow)
    job_id = workers.submit(spec_dict(population=4, generations=1, duration=0.05), store=sqlite_store)
    worker = _worker(sqlite_store, lease_seconds=0.4, heartbeat_seconds=0.1)
    assert worker.run(once=True) == 1
    job = workers.get(job_id, store=sqlite_store)
    assert job.status is JobStatus.SUCCEEDED and job.attempts == 1


@pytest.mark.slow
def test_the_ga_runs_at_most_one_generation_ahead_of_its_writes(sqlite_url, monkeypatch):
    """While the store holds the writer up (another program has the write lock; the busy timeout
    is long, so the write waits rather than fails), the GA finishes the generation it is running
    and waits: one generation being written, one handed over next, never more."""
    store = Store(sqlite_url, busy_timeout_seconds=60.0)
    migrate.upgrade(store)
    # the most generations a spec allows: long enough to be running still when the lock is taken (30 had ended)
    job_id = workers.submit(spec_dict(population=4, generations=200, duration=0.1), store=store)
    simulated = []
    real_step = Tuner.step

    def counted(tuner):
        row = real_step(tuner)
        simulated.append(row.generation)
        return row

    monkeypatch.setattr(Tuner, "step", counted)
    worker = _worker(store)
    thread = threading.Thread(target=worker.run, kwargs={"once": True})
    thread.start()
    try:
        wait_until(lambda: workers.get(job_id, store=store).generations >= 3, timeout=60, what="three generations")
        locker = sqlite3.connect(sqlite_url.removeprefix("sqlite:///"), isolation_level=None)
        locker.execute("BEGIN IMMEDIATE")
        try:
            written = workers.get(job_id, store=store).generations
            wait_until(lambda: len(simulated) == written + 2, timeout=60, what="the GA to wait for its writer")
            threading.Event().wait(0.5)  # and it stays there
            assert len(simulated) == written + 2 and workers.get(job_id, store=store).generations == written
        finally:
            locker.execute("ROLLBACK")
            locker.close()
    finally:
        thread.join()
    job = workers.get(job_id, store=store)
    assert job.status is JobStatus.SUCCEEDED and job.store_faults == 0 and job.generations == 200
    store.dispose()


@pytest.mark.slow
def test_a_job_interrupted_between_its_last_generation_and_its_result_ends_the_same(sqlite_store, reference_small):
    """Every generation and the checkpoint after the last are stored, the result is not (the store
    failed at that write, and the worker handed the job back): the next claim only records the result."""
    job_id = workers.submit(SMALL, store=sqlite_store)
    worker = _worker(sqlite_store)
    claim = worker.claim()
    tuner = Tuner(claim.spec)
    while not tuner.done:
        row = tuner.step()
        with sqlite_store.write() as session:
            queue.record_generation(session, claim, row=row, state=tuner.checkpoint(), lease_seconds=60.0)
    with sqlite_store.write() as session:
        queue.release(session, claim, store_fault=True)
    assert workers.get(job_id, store=sqlite_store).result is None
    assert worker.run(once=True) == 1
    job = workers.get(job_id, store=sqlite_store)
    assert job.status is JobStatus.SUCCEEDED and job.result == reference_small[1]
    assert (job.attempts, job.store_faults, job.lost_leases) == (2, 1, 0)
    assert without_elapsed(workers.history(job_id, store=sqlite_store)) == without_elapsed(reference_small[0])
