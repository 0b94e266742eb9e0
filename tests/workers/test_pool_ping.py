"""A pooled PostgreSQL connection left in the middle of a command is replaced, not reported as an error.

SQLAlchemy's pre-ping on psycopg sets `autocommit` before its `SELECT 1` and restores it after.
On a connection libpq still counts in the middle of a command (its last exchange broke beneath
the pool, or the ping's own `SELECT 1` did), either step fails with "can't change 'autocommit'
now: connection in transaction status ACTIVE", a `ProgrammingError` that hides the dead
connection: a permanent error to the job whose write met it (the dropped-packets fault test's
intermittent failure, word for word). `workers.store.connections` counts any failed ping as a
dead connection, which the pool replaces.
"""

import psycopg
import pytest
from psycopg.pq import TransactionStatus
from sqlalchemy import text

from workers.store.database import Store

pytestmark = pytest.mark.postgres


def _left_mid_command(driver: psycopg.Connection) -> None:
    """A command libpq sent and whose answer nobody reads: the connection stays ACTIVE."""
    driver.pgconn.send_query(b"SELECT 1")
    assert driver.info.transaction_status is TransactionStatus.ACTIVE


def _ping_breaks_mid_command(driver: psycopg.Connection) -> None:
    class BreakingCursor:
        def execute(self, *args, **keywords):
            _left_mid_command(driver)
            raise psycopg.OperationalError("consuming input failed: Connection timed out")

        def close(self):
            pass

    driver.cursor = BreakingCursor


@pytest.mark.parametrize("break_it", [_left_mid_command, _ping_breaks_mid_command])
@pytest.mark.parametrize("worker_lease_seconds", [None, 10.0])
def test_a_connection_left_mid_command_is_replaced_at_checkout(pg_url, worker_lease_seconds, break_it):
    store = Store(pg_url, worker_lease_seconds=worker_lease_seconds)
    raw = store.engine.raw_connection()
    driver = raw.driver_connection
    raw.close()  # back in the pool, idle and sound
    break_it(driver)
    with store.write() as session:  # the write gets a new connection, and succeeds
        assert session.execute(text("SELECT 2")).scalar_one() == 2
        assert session.connection().connection.driver_connection is not driver
    assert driver.closed  # the broken one was closed, not kept
    store.dispose()


def test_a_sound_pooled_connection_is_kept(pg_url):
    store = Store(pg_url)
    raw = store.engine.raw_connection()
    driver = raw.driver_connection
    raw.close()
    with store.read() as session:
        assert session.connection().connection.driver_connection is driver
    store.dispose()
