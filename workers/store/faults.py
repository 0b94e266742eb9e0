"""Store faults: which errors of the job store pass with time, and how a worker rides them out.

A store fault is the store failing, not the request: the connection refused or dropped, the
server restarting or shutting down, `database is locked` past the busy timeout, a full disk, a
read-only file system or database, an I/O error, a deadlock or serialization failure. The same
request may succeed later, so the store raises `StoreUnavailable` for it; a worker waits with a
bounded back-off and tries again, a job it was running resumes from its last checkpoint, and the
HTTP service answers 503. Any other error of the store (a constraint, a missing table, a value the
store rejects) is a plain `StoreError`: trying again cannot help.

`is_transient(exc)` is the one place that decides, from the drivers' own codes:
- SQLite: the primary result code (`sqlite_errorcode & 0xff`): BUSY, LOCKED, NOMEM, READONLY,
  INTERRUPT, IOERR, FULL, CANTOPEN, PROTOCOL;
- PostgreSQL: the SQLSTATE class: 08 (connection), 40 (transaction rollback: deadlock,
  serialization), 53 (insufficient resources: disk full, out of memory, too many connections),
  57 (operator intervention: shutdown, restart, cancel), 58 (system: I/O), and 25006 (read-only
  transaction, as on a standby after a failover), 55P03 (lock not available), 25P03 (idle session
  timeout); an error without SQLSTATE from the connection itself (refused, closed, reset);
- SQLAlchemy: a connection it found invalidated, a pool timeout.
"""

from __future__ import annotations

import logging
import random
import threading
import time

from sqlalchemy import exc as sa_exc

from ..errors import StoreError, StoreUnavailable

__all__ = ["is_transient", "store_error", "fault_text", "StoreHealth"]

log = logging.getLogger(__name__)

_SQLITE_TRANSIENT = frozenset(
    {
        5,  # SQLITE_BUSY: locked past the busy timeout
        6,  # SQLITE_LOCKED
        7,  # SQLITE_NOMEM
        8,  # SQLITE_READONLY: a read-only file or file system
        9,  # SQLITE_INTERRUPT
        10,  # SQLITE_IOERR
        13,  # SQLITE_FULL: disk full
        14,  # SQLITE_CANTOPEN: the file or its directory is gone or unreachable
        15,  # SQLITE_PROTOCOL: WAL locking races
    }
)
_PG_TRANSIENT_CLASSES = frozenset({"08", "40", "53", "57", "58"})
_PG_TRANSIENT_STATES = frozenset({"25006", "55P03", "25P03"})


def _driver_error(exc: BaseException) -> BaseException:
    return exc.orig if isinstance(exc, sa_exc.DBAPIError) and exc.orig is not None else exc


def is_transient(exc: BaseException) -> bool:
    """Whether `exc`, raised by the store's engine, may pass with time (see the module docstring)."""
    if isinstance(exc, StoreError):
        return isinstance(exc, StoreUnavailable)
    if isinstance(exc, (sa_exc.TimeoutError, sa_exc.DisconnectionError)):
        return True
    if isinstance(exc, sa_exc.DBAPIError) and exc.connection_invalidated:
        return True
    driver = _driver_error(exc)
    code = getattr(driver, "sqlite_errorcode", None)
    if code is not None:
        return code & 0xFF in _SQLITE_TRANSIENT
    if hasattr(driver, "sqlstate"):  # psycopg
        state = driver.sqlstate
        if state is None:  # no answer from the server: the connection failed
            return isinstance(exc, (sa_exc.OperationalError, sa_exc.InterfaceError))
        return state[:2] in _PG_TRANSIENT_CLASSES or state in _PG_TRANSIENT_STATES
    return isinstance(exc, (sa_exc.OperationalError, sa_exc.InterfaceError))


def fault_text(exc: BaseException) -> str:
    """The fault in one line, its driver's class and the first line of its message (the rest is
    hints and context): `OperationalError: database or disk is full`."""
    driver = _driver_error(exc.__cause__ if isinstance(exc, StoreError) and exc.__cause__ else exc)
    lines = [line.strip() for line in str(driver).splitlines() if line.strip()]
    return f"{type(driver).__name__}: {lines[0]}" if lines else type(driver).__name__


def store_error(exc: BaseException, *, doing: str) -> StoreError:
    """The `StoreError` (a `StoreUnavailable` when transient) for a driver error while `doing`.

    `doing` says what failed, e.g. "writing to the job store sqlite:///jobs.db"; raise it `from exc`.
    """
    kind = StoreUnavailable if is_transient(exc) else StoreError
    return kind(f"{doing} failed: {fault_text(exc)}")


class StoreHealth:
    """Whether a worker's store answers, shared by the worker's threads (its loop, heartbeat, writer).

    `failed(exc)` logs one warning when the store stops answering; `answered()` one line when it
    answers again. `pause(stop)` waits before the next try: half the outage so far, at least
    `first` and at most `retry_max` seconds, jittered by ±20 % so that workers do not retry in step.
    """

    def __init__(self, *, retry_max: float, first: float = 0.1):
        self.retry_max, self.first = retry_max, min(first, retry_max)
        self._lock = threading.Lock()
        self._down_since: float | None = None
        self._answered_at = float("-inf")  # when it last answered after an outage (monotonic)

    @property
    def down(self) -> bool:
        return self._down_since is not None

    def failed(self, exc: BaseException) -> None:
        with self._lock:
            if self._down_since is not None:
                return
            self._down_since = time.monotonic()
        log.warning(
            "the job store is unavailable (%s); retrying, at most %g s apart, until it answers",
            fault_text(exc),
            self.retry_max,
        )

    def answered(self) -> None:
        if self._down_since is None:  # the common case, without the lock
            return
        with self._lock:
            if self._down_since is None:
                return
            now = time.monotonic()
            outage, self._down_since, self._answered_at = now - self._down_since, None, now
        log.warning("the job store answers again, after %.1f s", outage)

    def calm_for(self, seconds: float) -> bool:
        """The store has answered for at least `seconds` since its last outage (or never failed)."""
        return self._down_since is None and time.monotonic() - self._answered_at >= seconds

    def delay(self) -> float:
        """[s] the next wait between tries (see the class docstring)."""
        since = self._down_since
        outage = 0.0 if since is None else time.monotonic() - since
        return min(self.retry_max, max(self.first, outage / 2)) * random.uniform(0.8, 1.2)

    def pause(self, stop: threading.Event) -> bool:
        """Wait `delay()` seconds; False if `stop` was set meanwhile."""
        return not stop.wait(self.delay())
