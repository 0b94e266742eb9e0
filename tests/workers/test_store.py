"""The store and the queue, one contract suite run on SQLite and on PostgreSQL.

Leases are tested with an explicit clock (`now=`), so nothing here sleeps.
"""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import pytest
from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError

import workers
from tests.helpers.jobs import TINY, spec_dict
from workers.errors import JobNotFound, LeaseLost, SchemaOutdated, StoreError
from workers.runtime import queue
from workers.spec.records import HistoryRow, TuningResult
from workers.spec.states import JobStatus
from workers.store import migrate
from workers.store.database import Store
from workers.store.models import GenerationRow, JobRow

T0 = datetime(2026, 12, 13, 12, 0, 0, tzinfo=UTC)
LEASE = 30.0


def _claim(store, owner="w1", *, now=T0, max_attempts=3):
    with store.write() as session:
        return queue.claim_next(session, owner=owner, lease_seconds=LEASE, max_attempts=max_attempts, now=now)


def _row(generation, cost=1.0) -> HistoryRow:
    return HistoryRow(
        generation=generation,
        evaluations=4 * generation,
        best_cost=cost,
        mean_cost=None,
        median_cost=2.0,
        n_diverged=4,
        best_gains={"K_P": [0.1 + 0.2] * 6},
        elapsed_s=0.5,
        objective_value=cost + 0.25,
        validation_cost=1.0 / 3.0,
        front_size=None,
        hypervolume=None,
        best_effort=None,
    )


def _write_generation(store, claim, generation, *, now=T0, state=b"state", cost=1.0) -> bool:
    with store.write() as session:
        return queue.record_generation(
            session, claim, row=_row(generation, cost), state=state, lease_seconds=LEASE, now=now
        )


def _status(store, job_id) -> JobStatus:
    return workers.get(job_id, store=store).status


def test_submit_get_and_history(store):
    job_id = workers.submit(TINY, store=store)
    job = workers.get(job_id, store=store)
    assert job.id == job_id and job.status is JobStatus.QUEUED
    assert job.spec == workers.validate_spec(TINY)
    assert job.attempts == 0 and job.generations == 0 and job.result is None and job.provenance is None
    assert job.created_at.tzinfo is not None
    assert workers.history(job_id, store=store) == []


def test_unknown_jobs_are_not_found(store):
    for call in (workers.get, workers.history, workers.cancel):
        with pytest.raises(JobNotFound) as caught:
            call(12345, store=store)
        assert isinstance(caught.value, LookupError)


def test_claims_take_the_highest_priority_then_the_oldest(store):
    low = workers.submit(spec_dict(priority=0, **{}), store=store)
    high_old = workers.submit(spec_dict(priority=5), store=store)
    high_new = workers.submit(spec_dict(priority=5), store=store)
    order = [_claim(store, owner=f"w{i}").job_id for i in range(3)]
    assert order == [high_old, high_new, low]
    assert _claim(store) is None  # nothing left
    job = workers.get(high_old, store=store)
    assert job.status is JobStatus.RUNNING and job.attempts == 1 and job.lease_owner == "w0"
    assert job.lease_expires_at == T0 + timedelta(seconds=LEASE) and job.started_at == T0


def test_generations_and_checkpoints_are_written_together_and_exactly(store):
    job_id = workers.submit(TINY, store=store)
    claim = _claim(store)
    assert claim.attempt == 1 and claim.spec == workers.validate_spec(TINY)
    assert _write_generation(store, claim, 1, state=b"one") is False
    _write_generation(store, claim, 2, state=b"two", cost=5e-324)
    history = workers.history(job_id, store=store)
    assert [row.generation for row in history] == [1, 2]
    assert history[0] == _row(1)  # 0.1 + 0.2 = 0.30000000000000004 comes back exactly
    assert history[1].best_cost == 5e-324
    with store.read() as session:
        assert queue.load_checkpoint(session, job_id) == (2, b"two")
    assert workers.get(job_id, store=store).generations == 2


def test_a_generation_is_never_written_twice(store):
    workers.submit(TINY, store=store)
    claim = _claim(store)
    _write_generation(store, claim, 1)
    with pytest.raises(StoreError) as caught:
        _write_generation(store, claim, 1)
    assert isinstance(caught.value.__cause__, IntegrityError)


def test_an_expired_lease_is_reclaimed_and_the_old_claim_is_fenced(store):
    job_id = workers.submit(TINY, store=store)
    old = _claim(store, owner="dead")
    _write_generation(store, old, 1, state=b"gen1")
    assert _claim(store, owner="other", now=T0 + timedelta(seconds=LEASE - 1)) is None  # still leased
    new = _claim(store, owner="other", now=T0 + timedelta(seconds=LEASE + 1))
    assert new.job_id == job_id and new.attempt == 2
    # every write of the old claim is refused, and nothing of it lands
    with pytest.raises(LeaseLost):
        _write_generation(store, old, 2)
    with store.write() as session, pytest.raises(LeaseLost):
        queue.renew(session, old, lease_seconds=LEASE)
    with store.write() as session, pytest.raises(LeaseLost):
        queue.finish(session, old, status=JobStatus.SUCCEEDED)
    with store.write() as session, pytest.raises(LeaseLost):
        queue.release(session, old)
    assert [row.generation for row in workers.history(job_id, store=store)] == [1]
    # the new claim resumes from the last finished generation
    with store.read() as session:
        assert queue.load_checkpoint(session, job_id) == (1, b"gen1")
    _write_generation(store, new, 2, now=T0 + timedelta(seconds=LEASE + 2))
    with store.read() as session:
        attempts = session.execute(
            select(GenerationRow.generation, GenerationRow.attempt).order_by(GenerationRow.generation)
        ).all()
    assert [tuple(a) for a in attempts] == [(1, 1), (2, 2)]


def test_renewal_and_generation_writes_extend_the_lease(store):
    job_id = workers.submit(TINY, store=store)
    claim = _claim(store)
    later = T0 + timedelta(seconds=20)
    with store.write() as session:
        assert queue.renew(session, claim, lease_seconds=LEASE, now=later) is False
    assert workers.get(job_id, store=store).lease_expires_at == later + timedelta(seconds=LEASE)
    assert _claim(store, owner="other", now=T0 + timedelta(seconds=LEASE + 1)) is None
    _write_generation(store, claim, 1, now=T0 + timedelta(seconds=45))
    assert _claim(store, owner="other", now=T0 + timedelta(seconds=LEASE + 40)) is None


def test_attempts_are_bounded(store):
    job_id = workers.submit(TINY, store=store)
    now = T0
    for attempt in (1, 2):
        claim = _claim(store, now=now, max_attempts=2)
        assert claim.attempt == attempt
        now += timedelta(seconds=LEASE + 1)
    assert _claim(store, now=now, max_attempts=2) is None
    job = workers.get(job_id, store=store)
    assert job.status is JobStatus.FAILED and job.finished_at == now
    assert "gave up after 2 attempts" in job.error and "lease expired" in job.error


def test_a_released_job_is_resumed_and_releases_do_not_count_as_attempts(store):
    job_id = workers.submit(TINY, store=store)
    now = T0
    for attempt in (1, 2, 3):
        claim = _claim(store, now=now, max_attempts=1)
        assert claim.attempt == attempt
        assert _status(store, job_id) is JobStatus.RUNNING
        with store.write() as session:
            assert queue.release(session, claim) is JobStatus.QUEUED
        job = workers.get(job_id, store=store)
        assert job.status is JobStatus.QUEUED and job.lease_owner is None and job.lease_expires_at is None
        now += timedelta(seconds=1)


def test_cancelling_a_queued_job_is_immediate(store):
    job_id = workers.submit(TINY, store=store)
    job = workers.cancel(job_id, store=store)
    assert job.status is JobStatus.CANCELLED and job.finished_at is not None
    assert _claim(store) is None


def test_cancelling_a_running_job_is_seen_by_its_worker(store):
    job_id = workers.submit(TINY, store=store)
    claim = _claim(store)
    job = workers.cancel(job_id, store=store)
    assert job.status is JobStatus.RUNNING and job.cancel_requested
    assert _write_generation(store, claim, 1) is True
    with store.write() as session:
        assert queue.renew(session, claim, lease_seconds=LEASE) is True
        queue.finish(session, claim, status=JobStatus.CANCELLED)
    assert _status(store, job_id) is JobStatus.CANCELLED
    with pytest.raises(workers.JobFinished, match="has finished"):
        workers.cancel(job_id, store=store)
    assert _status(store, job_id) is JobStatus.CANCELLED  # unchanged


def test_an_expired_job_asked_to_cancel_is_cancelled_not_rerun(store):
    job_id = workers.submit(TINY, store=store)
    _claim(store, owner="dead")
    workers.cancel(job_id, store=store)
    assert _claim(store, now=T0 + timedelta(seconds=LEASE + 1)) is None
    assert _status(store, job_id) is JobStatus.CANCELLED


def test_finishing_stores_the_result_and_clears_the_lease(store):
    job_id = workers.submit(TINY, store=store)
    claim = _claim(store)
    result = TuningResult(
        cost=0.1 + 0.2,
        e_ms=None,
        diverged=True,
        gains={"K_P": [1e5] * 6},
        torque_peak=[2000.0] * 6,
        torque_rms=[1.0 / 3.0] * 6,
        at_bound=["K_P"],
        engine="numpy",
        spec_hash="x" * 64,
        effort=0.7,
        saturation=1.0,
        objective_value=0.5,
        feasible=False,
        constraint_violation={"torque_rms_max": 12.5, "saturation_max": None},
        scenario_costs=[0.25, 0.1 + 0.2],
        validation={"noise_seeds": [4, 5], "costs": [0.5, 0.75], "mean": 0.625, "gap": 0.625 - 0.3},
    )
    with store.write() as session:
        queue.record_provenance(session, claim, provenance={"numpy": "1"})
        queue.record_provenance(session, claim, provenance={"numpy": "2"})  # the first one stays
        queue.finish(session, claim, status=JobStatus.SUCCEEDED, result=result, now=T0 + timedelta(seconds=3))
    job = workers.get(job_id, store=store)
    assert job.status is JobStatus.SUCCEEDED and job.result == result
    assert job.finished_at == T0 + timedelta(seconds=3) and job.lease_owner is None
    assert job.provenance == {"numpy": "1"}
    with store.write() as session, pytest.raises(ValueError, match="final state"):
        queue.finish(session, claim, status=JobStatus.RUNNING)


def test_failures_store_the_error(store):
    job_id = workers.submit(TINY, store=store)
    claim = _claim(store)
    with store.write() as session:
        queue.finish(session, claim, status=JobStatus.FAILED, error="ValueError: boom")
    job = workers.get(job_id, store=store)
    assert job.status is JobStatus.FAILED and job.error == "ValueError: boom" and job.result is None


def test_a_callers_session_is_used_as_given(store):
    with store.write() as session:
        job_id = workers.submit(TINY, session=session)
        assert workers.get(job_id, session=session).status is JobStatus.QUEUED
        session.rollback()  # the caller owns the transaction
    with store.read() as session:
        assert session.scalar(select(func.count()).select_from(JobRow)) == 0


def test_an_unmigrated_store_names_the_upgrade_command(store_url):
    store = Store(store_url)
    with pytest.raises(SchemaOutdated) as caught:
        workers.submit(TINY, store=store)
    assert "hexarot-tune db upgrade" in str(caught.value) and "has no schema" in str(caught.value)
    migrate.upgrade(store)
    assert workers.get(workers.submit(TINY, store=store), store=store).status is JobStatus.QUEUED
    store.dispose()


def test_the_url_password_is_hidden():
    store = Store("postgresql+psycopg://user:secret@127.0.0.1:1/db")
    assert "secret" not in store.display_url and "secret" not in repr(store)


def test_an_unreachable_store_is_a_store_error():
    store = Store("postgresql+psycopg://nobody@127.0.0.1:1/none?connect_timeout=1")
    with pytest.raises(StoreError, match="127.0.0.1"):
        migrate.check_schema(store)


def test_an_in_memory_sqlite_store_is_refused():
    with pytest.raises(StoreError, match="SQLite file"):
        Store("sqlite://")


def test_releasing_a_job_asked_to_cancel_cancels_it(store):
    job_id = workers.submit(TINY, store=store)
    claim = _claim(store)
    workers.cancel(job_id, store=store)
    with store.write() as session:
        assert queue.release(session, claim) is JobStatus.CANCELLED
    assert _status(store, job_id) is JobStatus.CANCELLED
    assert _claim(store) is None
