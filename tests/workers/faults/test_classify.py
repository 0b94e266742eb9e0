"""Which store errors pass with time (`StoreUnavailable`) and which do not (`StoreError`), on real
errors of real stores: `workers.store.faults.is_transient` is the one place that decides."""

from __future__ import annotations

import sqlite3

import pytest
from sqlalchemy import text

import workers
from tests.helpers.faults import fill
from tests.helpers.jobs import TINY, wait_until
from workers.errors import StoreError, StoreUnavailable
from workers.settings import Settings
from workers.store import migrate
from workers.store.database import Store
from workers.store.faults import fault_text, is_transient
from workers.store.models import JobRow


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


def test_a_worker_transaction_the_server_ends_for_its_silence_is_transient(pg_server, own_pg_url):
    """A worker's transaction left waiting on its client past its bound (as a worker cut off or
    frozen leaves it) is ended by the server: the worker's next statement meets a store fault, and
    nothing of the transaction is written."""
    store = Store.for_worker(Settings(database_url=own_pg_url, lease_seconds=3.0, heartbeat_seconds=1.0))
    job_id = workers.submit(TINY, store=store)
    admin = pg_server.admin(own_pg_url.rsplit("/", 1)[1])

    def backend_alive(pid: int) -> bool:
        with admin.connect() as connection:
            return connection.execute(
                text("SELECT count(*) FROM pg_stat_activity WHERE pid = :pid"), {"pid": pid}
            ).scalar()

    def silent_write() -> None:
        with store.write() as session:
            session.execute(text("UPDATE jobs SET priority = 5"))
            pid = session.execute(text("SELECT pg_backend_pid()")).scalar_one()
            wait_until(lambda: not backend_alive(pid), timeout=30, what="the server to end the silent transaction")
            session.execute(text("SELECT 1"))

    fault = _fault(silent_write)
    assert isinstance(fault, StoreUnavailable), fault
    # SQLSTATE 25P03, which the server sent before it closed the connection
    assert fault_text(fault).startswith("IdleInTransactionSessionTimeout: "), fault_text(fault)
    with store.read() as session:  # the UPDATE was rolled back
        assert session.get(JobRow, job_id).priority == 0
    workers.submit(TINY, store=store)  # and the store's next session works
    admin.dispose()
    store.dispose()
