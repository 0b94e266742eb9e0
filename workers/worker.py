"""The worker: claim a job, run its GA generation by generation, write each one back, repeat.

While a job runs, a heartbeat thread renews its lease every `HEXAROT_HEARTBEAT_SECONDS`; every
write is fenced by the claim's attempt (`workers.queue`), so a worker that lost its lease stops
without writing. At each generation boundary the worker checks, in this order: a lost lease, a cancel
request, a stop request (SIGTERM: release the job to the queue and return). An exception
inside a job marks it failed with the message and the worker goes on with the next job.

The worker's row in the registry (`workers.registry`) is touched in the claim's and the lease
renewals' transactions, and removed when `run` returns.
"""

from __future__ import annotations

import enum
import logging
import os
import secrets
import socket
import threading

from .errors import LeaseLost, StoreError
from .queue import (
    Claim,
    claim_next,
    discard_progress,
    finish,
    load_checkpoint,
    record_generation,
    record_provenance,
    release,
    renew,
)
from .registry import remove_worker, touch_worker
from .settings import Settings, get_settings
from .states import JobStatus
from .store import Store
from .tuning import Tuner, provenance

__all__ = ["Outcome", "Heartbeat", "Worker", "worker_name"]

log = logging.getLogger(__name__)


class Outcome(enum.StrEnum):
    """How a worker's hold on a job ended."""

    SUCCEEDED = "succeeded"  # the job finished and its result is stored
    FAILED = "failed"  # an exception; the job is failed with its message
    CANCELLED = "cancelled"  # a cancel request, seen at a generation boundary
    RELEASED = "released"  # the worker was asked to stop: the job went back to the queue
    LOST = "lost"  # the lease was lost (or the store failed): nothing more was written


def worker_name() -> str:
    """host:pid:random, unique per worker, shown as the job's lease owner."""
    return f"{socket.gethostname()}:{os.getpid()}:{secrets.token_hex(3)}"


class Heartbeat:
    """Renews a claim's lease every `period` seconds in a daemon thread until `stop()`.

    `lost` is set when the claim no longer holds the job; `cancel_requested` when a cancel was asked.
    A renewal that fails on a store error is retried at the next beat.
    """

    def __init__(self, store: Store, claim: Claim, *, lease_seconds: float, period: float):
        self.store, self.claim = store, claim
        self.lease_seconds, self.period = lease_seconds, period
        self.lost = threading.Event()
        self.cancel_requested = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, name=f"heartbeat-job-{claim.job_id}", daemon=True)

    def __enter__(self) -> Heartbeat:
        self._thread.start()
        return self

    def __exit__(self, *exc_info) -> None:
        self._stop.set()
        self._thread.join()

    def _beat(self) -> None:
        while not self._stop.wait(self.period):
            try:
                with self.store.write() as session:
                    if renew(session, self.claim, lease_seconds=self.lease_seconds):
                        self.cancel_requested.set()
                    touch_worker(session, name=self.claim.owner, job_id=self.claim.job_id)
            except LeaseLost:
                self.lost.set()
                return
            except StoreError as exc:
                log.warning("job %d: renewing the lease failed, retrying: %s", self.claim.job_id, exc)


class Worker:
    """Runs jobs from `store` until `stop` is set. Settings: lease, heartbeat, attempts, polling."""

    def __init__(
        self,
        store: Store,
        *,
        settings: Settings | None = None,
        name: str | None = None,
        stop: threading.Event | None = None,
    ):
        self.store = store
        self.settings = settings or get_settings()
        self.name = name or worker_name()
        self.stop = stop or threading.Event()

    def run(self, *, once: bool = False) -> int:
        """Claim and run jobs until `stop` is set, or with `once` until no job is ready to claim.

        Returns the number of jobs this worker held (whatever their outcome).
        """
        log.info("worker %s ready: claiming jobs from %s", self.name, self.store.display_url)
        try:
            return self._loop(once=once)
        finally:
            try:
                with self.store.write() as session:
                    remove_worker(session, name=self.name)
            except StoreError as exc:  # the row then ages like a killed worker's
                log.warning("could not remove worker %s from the registry: %s", self.name, exc)

    def _loop(self, *, once: bool) -> int:
        held = 0
        while not self.stop.is_set():
            try:
                claim = self.claim()
            except StoreError as exc:
                log.warning("claiming a job failed, retrying: %s", exc)
                self.stop.wait(self.settings.poll_seconds)
                continue
            if claim is None:
                if once:
                    break
                self.stop.wait(self.settings.poll_seconds)
                continue
            held += 1
            self.run_claim(claim)
        return held

    def claim(self) -> Claim | None:
        """Claim the next ready job, or None; either way the registry sees this worker alive."""
        with self.store.write() as session:
            claim = claim_next(
                session,
                owner=self.name,
                lease_seconds=self.settings.lease_seconds,
                max_attempts=self.settings.max_attempts,
            )
            touch_worker(session, name=self.name, job_id=None if claim is None else claim.job_id)
            return claim

    def run_claim(self, claim: Claim) -> Outcome:
        """Run a claimed job until it ends, is cancelled, the worker stops, or the lease is lost."""
        log.info("job %d: claimed (attempt %d) by %s", claim.job_id, claim.attempt, self.name)
        heartbeat = Heartbeat(
            self.store, claim, lease_seconds=self.settings.lease_seconds, period=self.settings.heartbeat_seconds
        )
        try:
            with heartbeat:
                outcome = self._run(claim, heartbeat)
        except LeaseLost as exc:
            log.warning("job %d: %s; stopping without writing", claim.job_id, exc)
            return Outcome.LOST
        except Exception as exc:  # noqa: BLE001 - any failure of a job is the job's, not the worker's
            log.exception("job %d: failed", claim.job_id)
            return self._fail(claim, f"{type(exc).__name__}: {exc}")
        log.info("job %d: %s", claim.job_id, outcome)
        return outcome

    def _fail(self, claim: Claim, error: str) -> Outcome:
        try:
            with self.store.write() as session:
                finish(session, claim, status=JobStatus.FAILED, error=error)
        except LeaseLost:
            return Outcome.LOST
        except StoreError as exc:  # the store itself is failing: leave the job to its lease
            log.error("job %d: could not record the failure (%s); its lease will expire", claim.job_id, exc)
            return Outcome.LOST
        return Outcome.FAILED

    def _end(self, claim: Claim, status: JobStatus, **values) -> None:
        with self.store.write() as session:
            finish(session, claim, status=status, **values)

    def _run(self, claim: Claim, heartbeat: Heartbeat) -> Outcome:
        with self.store.read() as session:
            checkpoint = load_checkpoint(session, claim.job_id)
        tuner, resumed = Tuner.resume(claim.spec, None if checkpoint is None else checkpoint[1])
        if resumed:
            log.info("job %d: resuming after generation %d", claim.job_id, checkpoint[0])
        elif checkpoint is not None:  # written by another version: its numbers would differ, start again
            log.info("job %d: its checkpoint cannot be resumed here; starting from generation 1", claim.job_id)
            with self.store.write() as session:
                discard_progress(session, claim)
        with self.store.write() as session:
            record_provenance(session, claim, provenance=provenance(claim.spec))
        while not tuner.done:
            if heartbeat.lost.is_set():
                raise LeaseLost(f"job {claim.job_id}: the heartbeat lost the lease")
            if heartbeat.cancel_requested.is_set():
                self._end(claim, JobStatus.CANCELLED)
                return Outcome.CANCELLED
            if self.stop.is_set():
                with self.store.write() as session:
                    state = release(session, claim)
                return Outcome.RELEASED if state is JobStatus.QUEUED else Outcome.CANCELLED
            row = tuner.step()
            with self.store.write() as session:
                cancel = record_generation(
                    session,
                    claim,
                    row=row,
                    state=tuner.checkpoint(),
                    lease_seconds=self.settings.lease_seconds,
                    front=tuner.front(),
                )
            log.info(
                "job %d: generation %d/%d, best cost %.6g",
                claim.job_id,
                row.generation,
                tuner.spec.ga.generations,
                row.best_cost,
            )
            if cancel:
                self._end(claim, JobStatus.CANCELLED)
                return Outcome.CANCELLED
        self._end(claim, JobStatus.SUCCEEDED, result=tuner.result())
        return Outcome.SUCCEEDED
