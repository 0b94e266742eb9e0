"""The generation writer: a job's rows and checkpoints written while its next generation simulates.

The compiled engine releases the GIL, so a thread of the worker's can write generation g (its
history row and the checkpoint after it, in one fenced transaction: `queue.record_generation`)
while the main thread simulates generation g + 1. At most one generation is in flight: `put()`
hands a generation over only once the one before is written, so a job's stored state is never
more than one generation behind its simulation, and what a fault loses is that one generation.

A write that fails ends the writer: the error (a `StoreError`, `LeaseLost`, or anything else)
is raised to the main thread by its next `put()` or `drain()`, and nothing more is written, so
the job resumes from the last checkpoint that was written, bit for bit. A cancel request seen
by a write makes the next `put()` refuse its generation (returns False).

A job's last generation is written with the job's end, in one transaction of the calling thread
(`finish_job`: nothing simulates meanwhile): a job never shows its last generation without its
result, and a kill between the two cannot happen.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Sequence

from ..spec.records import FrontPoint, HistoryRow, JobWarning, TuningResult
from ..spec.states import JobStatus
from ..store.database import Store
from ..store.faults import StoreHealth
from .queue import Claim, finish, record_generation

__all__ = ["GenerationWriter"]

log = logging.getLogger(__name__)


class GenerationWriter:
    """Writes the generations of one claim, one at a time, in a thread of its own (a context manager).

    `written` is the last generation whose write committed (0 before the first); `generations`,
    the job's total, only for the log.
    """

    def __init__(self, store: Store, claim: Claim, *, lease_seconds: float, health: StoreHealth, generations: int):
        self.store, self.claim = store, claim
        self.lease_seconds, self.health, self.generations = lease_seconds, health, generations
        self.written = 0
        self.cancel_requested = False
        self._error: BaseException | None = None
        # the generation handed over and not yet taken: its row, the checkpoint after it, a pareto
        # job's front, the provenance to record with it
        self._pending: tuple[HistoryRow, bytes, list[FrontPoint] | None, dict | None] | None = None
        self._busy = False  # a write is running
        self._closing = False
        self._ready = threading.Condition()
        self._thread = threading.Thread(target=self._work, name=f"writer-job-{claim.job_id}", daemon=True)

    def __enter__(self) -> GenerationWriter:
        # the thread starts with the first generation handed over (`put`): a job of one
        # generation writes it with its end on the calling thread, and never needs one
        return self

    def __exit__(self, *exc_info) -> None:
        if self._thread.ident is None:  # never started
            return
        # a generation handed over is still written (its write is fenced): then the thread ends
        with self._ready:
            self._closing = True
            self._ready.notify_all()
        self._thread.join()

    def _idle(self) -> None:
        """Wait (holding `_ready`) until no generation is pending or being written."""
        self._ready.wait_for(lambda: self._pending is None and not self._busy)

    def put(
        self, row: HistoryRow, state: bytes, front: list[FrontPoint] | None = None, *, provenance: dict | None = None
    ) -> bool:
        """Hand over generation `row` with the checkpoint after it (and a pareto job's front so
        far, and the job's `provenance` if it has none yet), once the one before is written.

        Returns False, handing nothing over, if a write saw a cancel request. Raises the error of
        the write before, if it failed.
        """
        with self._ready:
            self._idle()
            if self._error is not None:
                raise self._error
            if self.cancel_requested:
                return False
            self._pending = (row, state, front, provenance)
            self._ready.notify_all()
        if self._thread.ident is None:
            self._thread.start()
        return True

    def finish_job(
        self,
        row: HistoryRow,
        state: bytes,
        front: list[FrontPoint] | None,
        *,
        provenance: dict | None,
        result: TuningResult,
        warnings: Sequence[JobWarning],
    ) -> JobStatus:
        """Write the job's last generation as `put` would, and in the same transaction its end:
        succeeded with `result` and `warnings`, or cancelled if this write sees a cancel request.
        Call it after `drain()`, which says whether a write before saw one. Returns the job's final
        state. Raises the errors of `Store.write()` and `queue.finish` (then nothing of it is written)."""
        with self.store.write() as session:
            cancel = record_generation(
                session,
                self.claim,
                row=row,
                state=state,
                lease_seconds=self.lease_seconds,
                front=front,
                provenance=provenance,
            )
            status = JobStatus.CANCELLED if cancel else JobStatus.SUCCEEDED
            done = {"result": result, "warnings": warnings} if status is JobStatus.SUCCEEDED else {}
            finish(session, self.claim, status=status, **done)
        self.health.answered()
        self._written(row)
        with self._ready:
            self.written = row.generation
        return status

    def _written(self, row: HistoryRow) -> None:
        job, total = self.claim.job_id, self.generations
        log.info("job %d: generation %d/%d, best cost %.6g", job, row.generation, total, row.best_cost)

    def drain(self) -> None:
        """Wait until every generation handed over is written; raises the error of a failed write."""
        with self._ready:
            self._idle()
            if self._error is not None:
                raise self._error

    def _work(self) -> None:
        while True:
            with self._ready:
                self._ready.wait_for(lambda: self._pending is not None or self._closing)
                if self._pending is None:
                    return
                row, state, front, provenance = self._pending
                self._pending, self._busy = None, True
            try:
                with self.store.write() as session:
                    cancel = record_generation(
                        session,
                        self.claim,
                        row=row,
                        state=state,
                        lease_seconds=self.lease_seconds,
                        front=front,
                        provenance=provenance,
                    )
            except BaseException as exc:  # noqa: BLE001 - handed to the main thread, which decides
                with self._ready:
                    self._error, self._busy = exc, False
                    self._ready.notify_all()
                return
            self.health.answered()
            self._written(row)
            with self._ready:
                self.written, self._busy = row.generation, False
                self.cancel_requested = self.cancel_requested or cancel
                self._ready.notify_all()
