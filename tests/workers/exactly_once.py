"""What the queue promises of a job however its workers are scheduled: each generation written once.

A worker starved of CPU for longer than its lease (a busy machine, a niced process) loses its job to
another worker, which resumes it from its last checkpoint. That is allowed: the queue is built to
survive it. What must hold then is what `assert_exactly_once` checks, and it counts rather than
forbids the extra claims: every claim beyond the one that finished the job is explained by a
counter (a release, a store fault or a lost lease; `claims_not_ended`).
"""

from __future__ import annotations

import re

from sqlalchemy import select

import workers
from tests.helpers.jobs import without_elapsed
from workers.spec.records import Job
from workers.spec.states import JobStatus
from workers.store.database import Store
from workers.store.models import CheckpointRow, FrontRow, GenerationRow, JobRow

# the worker's log lines (workers.runtime.worker, workers.runtime.writer) this module reads
CLAIMED = re.compile(r"job (\d+): claimed \(attempt (\d+)\) by (\S+)")
WRITTEN = re.compile(r"job (\d+): generation (\d+)/\d+, best cost")
LEASE_LOST = "stopping without writing"  # the line of a worker that found its lease lost
JOB = re.compile(r"\bjob (\d+)\b")
ATTEMPT = re.compile(r"\battempt (\d+)\b")

COUNTERS = ("attempts", "releases", "store_faults", "lost_leases")


def claim_counts(store: Store, job_id: int) -> dict[str, int]:
    """The job's claim counters as stored: `attempts` (claims so far) and how claims ended (`releases`
    at a clean shutdown, `store_faults`, `lost_leases`)."""
    with store.read() as session:
        row = session.get(JobRow, job_id)
        return {name: getattr(row, name) for name in COUNTERS}


def claims_not_ended(counts: dict[str, int]) -> int:
    """The claims of `counts` (`claim_counts`) that no counter says ended: 1 while a claim runs and
    after the claim that finished the job (succeeded, failed or cancelled by its worker), 0 while the
    job waits in the queue, after a reap (its last claim's lease expired: a lost lease) or after a
    cancel seen as a store fault handed the job back."""
    return counts["attempts"] - counts["releases"] - counts["store_faults"] - counts["lost_leases"]


def generations_written(store: Store, job_id: int) -> list[tuple[int, int]]:
    """(generation, attempt of the claim that wrote it) of each of the job's generation rows, in order."""
    with store.read() as session:
        rows = session.execute(
            select(GenerationRow.generation, GenerationRow.attempt)
            .where(GenerationRow.job_id == job_id)
            .order_by(GenerationRow.generation)
        ).all()
    return [(row.generation, row.attempt) for row in rows]


def _last_written(store: Store, job_id: int, table) -> tuple[int, int] | None:
    """(generation, attempt) of the job's one row of `table` (its checkpoint, its front), or None."""
    with store.read() as session:
        row = session.get(table, job_id)
        return None if row is None else (row.generation, row.attempt)


def lost_lease_lines(logs: str, job_id: int) -> list[str]:
    """The log lines of workers that found the job's lease lost."""
    return [line for line in logs.splitlines() if LEASE_LOST in line and str(job_id) in JOB.findall(line)]


def assert_exactly_once(store: Store, job_id: int, reference: tuple, *, logs: str | None = None) -> Job:
    """Assert that the job ran exactly once, however often its lease expired; returns the job.

    `reference`: (history, result) or (history, result, front) of the job's spec run uninterrupted in
    this process. `logs`: the logs of every worker process that claimed the job, each since stopped
    cleanly; None leaves the logs unchecked (a killed worker logs nothing of its end).

    The job succeeded. Its generations 1..n have one row each, and the claims wrote them in turn: the
    rows' attempts never decrease, so no claim wrote a generation before one an earlier claim wrote,
    and the checkpoint and front are the last generation's, by the claim that wrote it. Its history
    (all but `elapsed_s`), result and front are the uninterrupted run's. Every claim but the one that
    finished the job is counted as a release, a store fault or a lost lease. In the logs: each claim
    is logged once, each generation's write once, and each lost lease once, by the worker that lost
    it, naming the job once.
    """
    job = workers.get(job_id, store=store)
    assert job.status is JobStatus.SUCCEEDED, (job.status, job.error)
    counts = claim_counts(store, job_id)
    assert claims_not_ended(counts) == 1, f"job {job_id}: claims not explained by a counter: {counts}"

    total = job.spec.ga.generations
    written = generations_written(store, job_id)
    assert [generation for generation, _ in written] == list(range(1, total + 1)), written
    writers = [attempt for _, attempt in written]
    assert writers == sorted(writers) and 1 <= writers[0] and writers[-1] <= counts["attempts"], written
    assert _last_written(store, job_id, CheckpointRow) == written[-1]

    history, result, *front = reference
    assert without_elapsed(workers.history(job_id, store=store)) == without_elapsed(history)
    assert job.result == result
    if job.spec.objective.kind == "pareto":
        assert _last_written(store, job_id, FrontRow) == written[-1]
        assert workers.front(job_id, store=store) == front[0]
    if logs is not None:
        _assert_logged_once(logs, job_id, counts, total)
    return job


def _assert_logged_once(logs: str, job_id: int, counts: dict[str, int], total: int) -> None:
    claimed = sorted(int(attempt) for job, attempt, _ in CLAIMED.findall(logs) if int(job) == job_id)
    logged_writes = sorted(int(generation) for job, generation in WRITTEN.findall(logs) if int(job) == job_id)
    lines = lost_lease_lines(logs, job_id)
    for line in lines:  # the message of `LeaseLost` names the job; the worker adds nothing that names it again
        assert len(JOB.findall(line)) == 1, line
    lost = sorted(int(ATTEMPT.search(line).group(1)) for line in lines)
    for logged in (claimed, logged_writes, lost):
        assert len(set(logged)) == len(logged), (job_id, logged)  # nothing logged twice
    if counts["store_faults"] == 0:
        assert claimed == list(range(1, counts["attempts"] + 1)), (job_id, claimed, counts)
        assert logged_writes == list(range(1, total + 1)), (job_id, logged_writes)
        # the claim that finished the job lost nothing; each that lost its lease said so once
        assert len(lost) == counts["lost_leases"] and counts["attempts"] not in lost, (job_id, lost, counts)
    else:
        # a store fault may hide a claim or a write from its worker (the commit went through, its
        # answer was lost), and a claim cut off and taken over is counted as a store fault, not a
        # lost lease
        assert set(claimed) <= set(range(1, counts["attempts"] + 1)), (job_id, claimed, counts)
        assert set(logged_writes) <= set(range(1, total + 1)), (job_id, logged_writes)
        assert len(lost) <= counts["lost_leases"] + counts["store_faults"], (job_id, lost, counts)
