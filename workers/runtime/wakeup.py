"""How an idle worker hears of a new job between its claims, without hammering the store.

An idle worker claims every `poll_seconds` (which also marks it alive in the registry and finds
jobs whose lease expired). In between it waits here for a sign that a job was queued:
- on PostgreSQL, a notification: migration 0004's trigger sends `NOTIFY hexarot_jobs` whenever a
  job becomes queued (submitted, or handed back), and the worker listens on a connection of its
  own, so it claims within milliseconds and sends the store nothing while nothing happens;
- elsewhere (SQLite), or while the listening connection cannot be had, one cheap read every
  `check_seconds` (`queue.has_queued`: an indexed lookup, no write, no lock held).
A store fault here is not reported: the claim that follows meets it and the worker rides it out.
"""

from __future__ import annotations

import contextlib
import threading
import time

from sqlalchemy import Connection

from ..errors import StoreError
from ..store.database import Store
from .queue import has_queued

__all__ = ["CHANNEL", "Wakeup"]

CHANNEL = "hexarot_jobs"
"""The PostgreSQL channel migration 0004's trigger notifies when a job becomes queued."""

# [s] longest block in the driver while listening: how soon a stop request is seen
_LISTEN_SLICE = 0.25
# [s] the wait for notifications already on their way, once one came (not 0: the driver reads 0 as "forever")
_DRAIN_SECONDS = 0.001


class Wakeup:
    """Waits for a sign of a newly queued job in `store` (see the module docstring)."""

    def __init__(self, store: Store, *, check_seconds: float):
        self.store, self.check_seconds = store, check_seconds
        self._listening: Connection | None = None

    def wait(self, seconds: float, stop: threading.Event) -> bool:
        """Return True as soon as a job may have been queued, False after `seconds` or once `stop` is set."""
        deadline = time.monotonic() + seconds
        if self.store.backend == "postgresql" and self._listen():
            try:
                return self._notified(deadline, stop)
            except Exception:  # noqa: BLE001 - the connection broke (a restart): read until it is back
                self.close(broken=True)
        return self._polled(deadline, stop)

    def close(self, *, broken: bool = False) -> None:
        """Close the listening connection, if any; a `broken` one is invalidated first, so that the pool
        never hands it out again. Its driver broke inside `notifies`, beneath SQLAlchemy, which thus
        never saw the fault: returned to the pool as it is, the dead connection would wait there for
        the next checkout's ping to find it out (`workers.store.connections`)."""
        if self._listening is not None:
            with contextlib.suppress(Exception):  # a broken connection may fail to close: it is gone anyway
                if broken:
                    self._listening.invalidate()
                self._listening.close()
            self._listening = None

    def _listen(self) -> bool:
        if self._listening is None:
            connection = None
            try:
                connection = self.store.engine.connect().execution_options(isolation_level="AUTOCOMMIT")
                connection.exec_driver_sql(f"LISTEN {CHANNEL}")
            except Exception:  # noqa: BLE001 - no server now, or a pooler without LISTEN: read instead
                if connection is not None:  # connected, but LISTEN failed: do not leave it open
                    with contextlib.suppress(Exception):
                        connection.close()
                return False
            self._listening = connection
        return True

    def _notified(self, deadline: float, stop: threading.Event) -> bool:
        driver = self._listening.connection.driver_connection
        while not stop.is_set():
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return False
            # closed before the drain below: a generator of notifies() holds the connection's lock
            with contextlib.closing(driver.notifies(timeout=min(_LISTEN_SLICE, remaining), stop_after=1)) as notes:
                notified = next(notes, None) is not None
            if notified:
                # and those that came meanwhile (a worker busy with a job hears of every submission):
                # one claim answers them all
                for _queued_meanwhile in driver.notifies(timeout=_DRAIN_SECONDS):
                    pass
                return True
        return False

    def _polled(self, deadline: float, stop: threading.Event) -> bool:
        while not stop.is_set():
            try:
                with self.store.read() as session:
                    if has_queued(session):
                        return True
            except StoreError:
                return False  # the claim meets the fault and reports it
            remaining = deadline - time.monotonic()
            if remaining <= 0 or stop.wait(min(self.check_seconds, remaining)):
                return False
        return False
