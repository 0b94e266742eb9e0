"""What keeps a burst of submissions fast: one transaction per submission (`submit_and_get`), the
process's SQLite writers queued on a lock of their own, pooled connections kept, shared robots,
workers that yield the CPU to a service on the same host, and worker processes that share the
host's cores rather than each running a thread per core."""

from __future__ import annotations

import os
import threading

import numba
import pytest

import workers
from tests.helpers.jobs import TINY, spec_dict
from workers.errors import IdempotencyConflict, StoreUnavailable
from workers.runtime import process, worker_process
from workers.runtime.threads import host_cores, kernel_threads
from workers.settings import Settings
from workers.spec.jobspec import JobSpec
from workers.store.connections import POOL_SIZE
from workers.store.database import Store
from workers.tuning import scenarios


def test_submit_and_get_is_submit_then_get(store):
    job, created = workers.submit_and_get(TINY, store=store)
    assert created and job == workers.get(job.id, store=store)
    assert job.status.value == "queued" and job.generations == 0 and job.latest is None


def test_submit_and_get_with_a_key_is_submit_once(store):
    first, created = workers.submit_and_get(TINY, key="k1", store=store)
    again, repeated = workers.submit_and_get(TINY, key="k1", store=store)
    assert created and not repeated and again == first == workers.get(first.id, store=store)
    assert workers.submit_once(TINY, key="k1", store=store) == (first.id, False)
    with pytest.raises(IdempotencyConflict):
        workers.submit_and_get(spec_dict(seed=12), key="k1", store=store)
    assert workers.list_jobs(store=store)[1] == 1


@pytest.mark.exactly_once
def test_a_burst_of_threads_all_write(sqlite_store):
    """Twenty-four threads submit at once, each its own spec under its own key: each is stored once."""
    errors, ids = [], {}

    def submit(n):
        try:
            ids[n] = workers.submit_and_get(spec_dict(seed=n + 1), key=f"k{n}", store=sqlite_store)[0].id
        except Exception as exc:  # noqa: BLE001 - the test reports any
            errors.append(exc)

    threads = [threading.Thread(target=submit, args=(n,)) for n in range(24)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == [] and sorted(ids.values()) == list(range(1, 25))
    # each submission its own job, none mixed up with another's, and its key bound to it
    assert all(workers.get(job_id, store=sqlite_store).spec.ga.seed == n + 1 for n, job_id in ids.items())
    assert all(
        workers.submit_once(spec_dict(seed=n + 1), key=f"k{n}", store=sqlite_store) == (job_id, False)
        for n, job_id in ids.items()
    )
    assert workers.list_jobs(store=sqlite_store)[1] == 24


def test_a_writer_waits_for_this_process_writers_no_longer_than_the_busy_timeout(sqlite_url):
    holder = Store(sqlite_url, busy_timeout_seconds=0.2)
    held, done = threading.Event(), threading.Event()

    def hold():
        with holder.write():
            held.set()
            done.wait(timeout=10)

    thread = threading.Thread(target=hold)
    thread.start()
    try:
        assert held.wait(timeout=10)
        with pytest.raises(StoreUnavailable, match="busy timeout"):
            with holder.write():
                pass
    finally:
        done.set()
        thread.join()
    with holder.write():  # free again
        pass
    holder.dispose()


def test_engines_keep_a_connection_per_service_thread(store):
    assert store.engine.pool.size() == POOL_SIZE == 40


def test_robots_of_equal_overrides_are_one_robot():
    spec = JobSpec.model_validate(spec_dict(scenario={"robot": {"tau_max": 1500.0}, "engine": "numpy"}))
    assert scenarios.build_scenario(spec).robot is scenarios.build_scenario(spec).robot
    assert scenarios.build_scenario(spec).robot.tau_max == 1500.0
    assert scenarios.build_scenario(JobSpec()).robot is not scenarios.build_scenario(spec).robot


@pytest.mark.parametrize(("nice", "calls"), [(10, [10, 0]), (0, [])])
def test_the_worker_pool_lowers_its_priority(monkeypatch, nice, calls):
    seen = []
    monkeypatch.setattr(process.os, "nice", lambda n: seen.append(n) or 10)
    process._lower_priority(nice)
    assert seen == calls
    assert Settings().worker_nice == 10


@pytest.mark.parametrize(
    ("setting", "concurrency", "cores", "threads"),
    [(0, 4, 2, 1), (0, 2, 2, 1), (0, 1, 2, 2), (0, 3, 2, 1), (0, 2, 8, 4), (0, 3, 8, 2), (3, 4, 2, 3), (1, 1, 8, 1)],
)
def test_each_worker_process_simulates_on_its_share_of_the_cores(setting, concurrency, cores, threads):
    assert kernel_threads(setting, concurrency, cores) == threads


def test_the_share_is_of_the_cores_this_process_may_use(monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 3, 5}, raising=False)
    assert host_cores() == 3 and kernel_threads(0, 2) == 1 and kernel_threads(0, 1) == 3
    assert Settings().worker_threads == 0  # the share, unless the environment sets a count


@pytest.fixture
def restore_threads():
    threads = numba.get_num_threads()
    yield
    numba.set_num_threads(threads)


def test_a_worker_process_takes_its_threads_before_it_simulates_at_most_numbas(restore_threads):
    assert worker_process.use_threads(1) == 1 and numba.get_num_threads() == 1
    most = numba.config.NUMBA_NUM_THREADS
    assert worker_process.use_threads(most + 5) == most and numba.get_num_threads() == most
