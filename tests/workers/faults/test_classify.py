"""Which store errors pass with time (`StoreUnavailable`) and which do not (`StoreError`), on real
errors of real stores: `workers.store.faults.is_transient` is the one place that decides."""

from __future__ import annotations

import sqlite3

import pytest
from sqlalchemy import text

import workers
from workers.errors import StoreError, StoreUnavailable
from workers.store import migrate
from workers.store.database import Store
from workers.store.faults import fault_text, is_transient

from ..conftest import TINY
from .conftest import fill


def _write(store: Store, statement: str) -> None:
    with store.write() as session:
        session.execute(text(statement))


def _fault(call) -> StoreError:
    with pytest.raises(StoreError) as caught:
        call()
    return caught.value


def test_sqlite_locked_past_the_busy_timeout_is_transient(sqlite_url):
    store = Store(sqlite_url, busy_timeout_seconds=0.05)
    migrate.upgrade(store)
    holder = sqlite3.connect(sqlite_url.removeprefix("sqlite:///"), isolation_level=None)
    holder.execute("BEGIN IMMEDIATE")
    try:
        fault = _fault(lambda: workers.submit(TINY, store=store))
    finally:
        holder.execute("ROLLBACK")
        holder.close()
    assert isinstance(fault, StoreUnavailable) and fault_text(fault) == "OperationalError: database is locked"
    store.dispose()


def test_sqlite_disk_full_is_transient(small_tmpfs):
    store = Store(f"sqlite:///{small_tmpfs / 'jobs.db'}")
    migrate.upgrade(store)
    filler = fill(small_tmpfs)
    fault = _fault(lambda: [workers.submit(TINY, store=store) for _ in range(50)])
    assert isinstance(fault, StoreUnavailable) and "database or disk is full" in str(fault)
    filler.unlink()
    workers.submit(TINY, store=store)  # and the same store takes writes again
    store.dispose()


def test_a_read_only_sqlite_database_is_transient(tmp_path):
    path = tmp_path / "ro.db"
    sqlite3.connect(path).execute("CREATE TABLE t (x)").connection.close()
    read_only = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    with pytest.raises(sqlite3.OperationalError) as caught:
        read_only.execute("INSERT INTO t VALUES (1)")
    read_only.close()
    assert caught.value.sqlite_errorname == "SQLITE_READONLY" and is_transient(caught.value)


def test_sqlite_errors_of_the_request_are_not_transient(sqlite_url):
    store = Store(sqlite_url)
    missing = _fault(lambda: _write(store, "UPDATE jobs SET priority = 1"))  # no schema yet
    assert not isinstance(missing, StoreUnavailable) and "no such table" in str(missing)
    migrate.upgrade(store)
    workers.submit(TINY, store=store)
    duplicate = _fault(lambda: _write(store, "INSERT INTO jobs SELECT * FROM jobs"))
    assert not isinstance(duplicate, StoreUnavailable) and "IntegrityError" in str(duplicate)
    store.dispose()


def test_postgres_refusing_connections_is_transient():
    store = Store("postgresql+psycopg://nobody@127.0.0.1:1/none?connect_timeout=1")
    fault = _fault(lambda: _write(store, "SELECT 1"))
    assert isinstance(fault, StoreUnavailable) and "Connection refused" in fault_text(fault)
    store.dispose()


def test_postgres_faults_of_the_server_are_transient_and_errors_of_the_request_are_not(pg_server, own_pg_url):
    store = Store(own_pg_url)
    workers.submit(TINY, store=store)
    duplicate = _fault(lambda: _write(store, "INSERT INTO jobs SELECT * FROM jobs"))
    assert not isinstance(duplicate, StoreUnavailable) and "UniqueViolation" in str(duplicate)
    missing = _fault(lambda: _write(store, "UPDATE no_such_table SET x = 1"))
    assert not isinstance(missing, StoreUnavailable) and "UndefinedTable" in str(missing)

    database = own_pg_url.rsplit("/", 1)[1]
    admin = pg_server.admin()
    with admin.connect() as connection:
        connection.execute(text(f'ALTER DATABASE "{database}" SET default_transaction_read_only = on'))
    store.dispose()  # new connections, which read the database's setting
    read_only = _fault(lambda: workers.submit(TINY, store=store))
    assert isinstance(read_only, StoreUnavailable) and "ReadOnlySqlTransaction" in str(read_only)
    with admin.connect() as connection:
        connection.execute(text(f'ALTER DATABASE "{database}" RESET default_transaction_read_only'))
    store.dispose()

    workers.submit(TINY, store=store)  # a pooled connection, then the server goes
    pg_server.kill()
    try:
        gone = _fault(lambda: workers.submit(TINY, store=store))
    finally:
        pg_server.start()
    assert isinstance(gone, StoreUnavailable), gone
    assert workers.list_jobs(store=store)[1] == 2  # back, and nothing of the refused submissions stored
    admin.dispose()
    store.dispose()
