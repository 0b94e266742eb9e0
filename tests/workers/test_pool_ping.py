"""A pooled PostgreSQL connection left in the middle of a command is replaced, not reported as an error.

SQLAlchemy's pre-ping on psycopg sets `autocommit` before its `SELECT 1` and restores it after.
On a connection whose last exchange broke beneath the pool (a partition: the driver gave up while
libpq still counted a command in progress), that fails with "can't change 'autocommit' now:
connection in transaction status ACTIVE", a `ProgrammingError` that masks the dead connection:
no retry cures it, so the job whose write met it failed (the dropped-packets fault test's
intermittent failure). `workers.store.connections` counts any failed ping as a dead connection.
"""

import pytest
from psycopg.pq import TransactionStatus
from sqlalchemy import text

from workers.store.database import Store

pytestmark = pytest.mark.postgres


def _pooled_driver_connection(store: Store):
    raw = store.engine.raw_connection()
    driver = raw.driver_connection
    raw.close()  # back in the pool, idle and sound
    return driver


@pytest.mark.parametrize("worker_lease_seconds", [None, 10.0])
def test_a_pooled_connection_left_mid_command_is_replaced_at_checkout(pg_url, worker_lease_seconds):
    store = Store(pg_url, worker_lease_seconds=worker_lease_seconds)
    driver = _pooled_driver_connection(store)
    driver.pgconn.send_query(b"SELECT 1")  # a command the driver never saw through: libpq is ACTIVE
    assert driver.info.transaction_status is TransactionStatus.ACTIVE
    with store.write() as session:  # the write gets a new connection, and succeeds
        assert session.execute(text("SELECT 2")).scalar_one() == 2
        assert session.connection().connection.driver_connection is not driver
    assert driver.closed  # the broken one was closed, not kept
    store.dispose()


def test_a_pooled_connection_that_is_sound_is_kept(pg_url):
    store = Store(pg_url)
    driver = _pooled_driver_connection(store)
    with store.read() as session:
        assert session.connection().connection.driver_connection is driver
    store.dispose()
