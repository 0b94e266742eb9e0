"""Job states: the allowed moves are written once, on `JobStatus`, and every writer of a job's state
makes only those moves, while every allowed move has a writer that makes it."""

from __future__ import annotations

import contextlib
from collections import defaultdict
from datetime import UTC, datetime, timedelta

import pytest
from sqlalchemy import select

import workers
from tests.helpers.jobs import TINY
from workers.runtime import queue
from workers.spec.states import JobStatus
from workers.store.database import request_cancel
from workers.store.models import JobRow, Transition

QUEUED, RUNNING, SUCCEEDED, FAILED, CANCELLED = (
    JobStatus.QUEUED,
    JobStatus.RUNNING,
    JobStatus.SUCCEEDED,
    JobStatus.FAILED,
    JobStatus.CANCELLED,
)
T0 = datetime(2026, 12, 13, 12, 0, 0, tzinfo=UTC)
LEASE = 30.0


def test_the_finished_states_are_those_without_successors():
    assert {status for status in JobStatus if status.finished} == {SUCCEEDED, FAILED, CANCELLED}
    assert all(status.successors for status in JobStatus if not status.finished)
    assert JobStatus.transitions() == {
        (source, target) for source in JobStatus for target in JobStatus if target in source.successors
    }


def test_a_move_that_the_table_does_not_allow_is_refused():
    for source, target in [(SUCCEEDED, QUEUED), (CANCELLED, RUNNING), (QUEUED, SUCCEEDED), (QUEUED, QUEUED)]:
        assert (source, target) not in JobStatus.transitions()
        with pytest.raises(ValueError, match=f"cannot become {target}"):
            source.check_move(target)
        with pytest.raises(ValueError):
            Transition(source, target)
    QUEUED.check_move(RUNNING)


def test_every_writer_moves_a_job_only_as_allowed_and_every_allowed_move_has_a_writer(store):
    """Each writer of jobs.status runs in every case where it changes a state; the moves it made are
    read back from the store, over all jobs (a claim counts as a move into running even from running:
    a re-claim after an expired lease)."""
    moves: dict[str, set[tuple[JobStatus, JobStatus]]] = defaultdict(set)

    def states() -> dict[int, tuple[JobStatus, int]]:
        with store.read() as session:
            rows = session.execute(select(JobRow.id, JobRow.status, JobRow.attempts)).all()
        return {row.id: (JobStatus(row.status), row.attempts) for row in rows}

    @contextlib.contextmanager
    def writer(name: str):
        before = states()
        with store.write() as session:
            yield session
        for job_id, (status, attempts) in states().items():
            was, claims = before[job_id]
            if (status, attempts) != (was, claims):
                moves[name].add((was, status))

    def submit() -> int:
        job_id = workers.submit(TINY, store=store)
        assert states()[job_id] == (QUEUED, 0)  # every job starts queued
        return job_id

    def claim(now, *, max_attempts=3):
        with writer("claim_next") as session:
            return queue.claim_next(session, owner="w", lease_seconds=LEASE, max_attempts=max_attempts, now=now)

    def cancel(job_id):
        with writer("request_cancel") as session:
            return request_cancel(session, job_id)

    def finish(held, status):
        with writer("finish") as session:
            queue.finish(session, held, status=status)

    def release(held):
        with writer("release") as session:
            return queue.release(session, held)

    now = T0
    cancel(submit())  # queued -> cancelled
    for status in (SUCCEEDED, FAILED, CANCELLED):  # queued -> running -> each final state
        submit()
        finish(claim(now), status)
    submit()
    assert release(claim(now)) is QUEUED  # running -> queued
    held = claim(now)
    cancel(held.job_id)  # running: the request is only noted
    assert release(held) is CANCELLED  # running -> cancelled
    # a running job whose lease expired: claimed again, or finished by the reaper
    job_id = submit()
    claim(now)
    now += timedelta(seconds=LEASE + 1)
    again = claim(now)  # running -> running
    assert again.job_id == job_id and again.attempt == 2
    cancel(job_id)
    now += timedelta(seconds=LEASE + 1)
    assert claim(now) is None  # running -> cancelled: asked to cancel, its lease expired
    submit()
    claim(now, max_attempts=1)
    now += timedelta(seconds=LEASE + 1)
    assert claim(now, max_attempts=1) is None  # running -> failed: out of attempts
    with pytest.raises(workers.JobFinished):
        cancel(job_id)  # a finished job is left as it is

    assert dict(moves) == {
        "request_cancel": {(QUEUED, CANCELLED)},
        "claim_next": {(QUEUED, RUNNING), (RUNNING, RUNNING), (RUNNING, CANCELLED), (RUNNING, FAILED)},
        "finish": {(RUNNING, SUCCEEDED), (RUNNING, FAILED), (RUNNING, CANCELLED)},
        "release": {(RUNNING, QUEUED), (RUNNING, CANCELLED)},
    }
    made = set().union(*moves.values())
    assert made == JobStatus.transitions()
