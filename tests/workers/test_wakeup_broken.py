"""A listening connection that breaks inside the driver's `notifies` is invalidated, never pooled again."""

import threading

import psycopg
import pytest

from workers.runtime.wakeup import Wakeup
from workers.store import migrate
from workers.store.database import Store

pytestmark = pytest.mark.postgres


def test_a_listening_connection_broken_beneath_sqlalchemy_is_not_handed_out_again(pg_url):
    store = Store(pg_url)
    migrate.upgrade(store)
    wakeup = Wakeup(store, check_seconds=0.05)
    stop = threading.Event()
    assert wakeup.wait(0.05, stop) is False  # listening now, on a connection of its own
    driver = wakeup._listening.connection.driver_connection

    def broken(*args, **keywords):
        raise psycopg.OperationalError("consuming input failed: server closed the connection unexpectedly")

    driver.notifies = broken
    assert wakeup.wait(0.05, stop) is False  # the fault: it reads the queue instead
    assert wakeup._listening is None and driver.closed  # the driver connection is gone, not pooled
    with store.read() as session:  # and the store's next connection is a sound one
        assert session.connection().connection.driver_connection is not driver
    wakeup.close()
    store.dispose()
