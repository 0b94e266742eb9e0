"""The states of a job and the moves between them. A module of its own, importing nothing, so that
a client that only needs to know whether a job has finished (the `hexarot-tune` CLI) loads no
pydantic, SQL or numpy."""

from __future__ import annotations

import enum

__all__ = ["JobStatus"]


class JobStatus(enum.StrEnum):
    """The states of a job; queued → running → succeeded | failed | cancelled.

    `successors` are the states a job may move to from this one, `transitions()` every allowed
    (from, to) pair: the one list that the store's and the queue's writers are built from.
    """

    QUEUED = "queued"  # waiting for a worker (new, released at shutdown, or cancelled before it ran)
    RUNNING = "running"  # claimed by a worker holding its lease (or a worker that died, until the lease expires)
    SUCCEEDED = "succeeded"  # all generations ran; the result is stored
    FAILED = "failed"  # an exception in the job, or too many lost leases; the error says which
    CANCELLED = "cancelled"  # cancelled by request, at a generation boundary if it was running

    @property
    def successors(self) -> frozenset[JobStatus]:
        """The states a job in this state may move to (none: it has finished)."""
        return _SUCCESSORS[self]

    @property
    def finished(self) -> bool:
        return not self.successors

    @classmethod
    def transitions(cls) -> frozenset[tuple[JobStatus, JobStatus]]:
        """Every allowed move, as (from, to) pairs."""
        return frozenset((source, target) for source in cls for target in source.successors)

    def check_move(self, target: JobStatus) -> None:
        """Raise `ValueError` unless a job in this state may move to `target`."""
        if target not in self.successors:
            allowed = ", ".join(sorted(self.successors)) or "nothing: it has finished"
            raise ValueError(f"a {self} job cannot become {target}; it may become {allowed}")


_SUCCESSORS: dict[JobStatus, frozenset[JobStatus]] = {
    JobStatus.QUEUED: frozenset(
        {
            JobStatus.RUNNING,  # claimed by a worker
            JobStatus.CANCELLED,  # cancelled before any worker claimed it
        }
    ),
    JobStatus.RUNNING: frozenset(
        {
            JobStatus.RUNNING,  # claimed again by another worker after its lease expired
            JobStatus.QUEUED,  # released by its worker at a clean shutdown
            JobStatus.SUCCEEDED,  # its last generation ran
            JobStatus.FAILED,  # an exception in the job, or its lease expired once too often
            JobStatus.CANCELLED,  # a cancel request, seen by its worker or after its lease expired
        }
    ),
    JobStatus.SUCCEEDED: frozenset(),
    JobStatus.FAILED: frozenset(),
    JobStatus.CANCELLED: frozenset(),
}
