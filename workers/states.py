"""The states of a job. A module of its own, importing nothing, so that a client that only needs
to know whether a job has finished (the `hexarot-tune` CLI) loads no pydantic, SQL or numpy."""

from __future__ import annotations

import enum

__all__ = ["JobStatus"]


class JobStatus(enum.StrEnum):
    """The states of a job; queued → running → succeeded | failed | cancelled."""

    QUEUED = "queued"  # waiting for a worker (new, released at shutdown, or cancelled before it ran)
    RUNNING = "running"  # claimed by a worker holding its lease (or a worker that died, until the lease expires)
    SUCCEEDED = "succeeded"  # all generations ran; the result is stored
    FAILED = "failed"  # an exception in the job, or too many lost leases; the error says which
    CANCELLED = "cancelled"  # cancelled by request, at a generation boundary if it was running

    @property
    def finished(self) -> bool:
        return self in (JobStatus.SUCCEEDED, JobStatus.FAILED, JobStatus.CANCELLED)
