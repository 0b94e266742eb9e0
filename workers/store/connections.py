"""How the job store connects: its SQLAlchemy engine on SQLite and on PostgreSQL.

SQLite (the embedded default) gets WAL mode, a busy timeout and foreign keys on every connection.
Its write transactions start with `BEGIN IMMEDIATE` (the execution option `IMMEDIATE`, which
`Store.write()` sets): a deferred transaction that upgrades to a write fails at once with
"database is locked" instead of waiting out the busy timeout, so every write takes the write lock
up front. Its write-ahead log is checkpointed every `_WAL_CHECKPOINT_PAGES` pages and truncated
to that size, so that the log never outgrows a small disk; a write that finds the disk full first
tries to give the log's space back (`give_back_wal_space`).

PostgreSQL (`postgresql+psycopg://…`) gets a connect timeout and TCP keepalives unless the URL
sets them (`?connect_timeout=…`), so that an unreachable server or a silently dropped connection
is an error within seconds, not a hang, and pre-pings pooled connections (a server restart
leaves the pool's connections dead).
"""

from __future__ import annotations

import contextlib
import functools
import json
import sqlite3
from pathlib import Path

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url

from ..errors import StoreError

__all__ = ["IMMEDIATE", "POOL_SIZE", "make_engine", "is_full_disk", "give_back_wal_space"]

IMMEDIATE = "hexarot_begin_immediate"
"""Execution option: on SQLite, begin the transaction with `BEGIN IMMEDIATE`."""

# SQLite's write-ahead log: checkpointed (its pages copied into the database) once it holds this
# many pages, and truncated to as many bytes after a checkpoint. SQLite's default, 1000 pages
# (4 MiB), alone fills a 1 MiB disk before the first checkpoint; a checkpoint of 100 pages costs
# a few milliseconds every ten generations or so of a running job.
_WAL_CHECKPOINT_PAGES = 100
_WAL_SIZE_LIMIT = _WAL_CHECKPOINT_PAGES * 4096
_SQLITE_FULL = 13

# PostgreSQL connection defaults (libpq parameters) where the URL does not set them: give up a
# connection attempt after 10 s; probe an idle connection after 10 s, every 5 s, 3 times
_PG_CONNECT = {
    "connect_timeout": 10,
    "keepalives": 1,
    "keepalives_idle": 10,
    "keepalives_interval": 5,
    "keepalives_count": 3,
}


def is_full_disk(exc: BaseException) -> bool:
    """`exc` (a SQLAlchemy error) is SQLite's "database or disk is full"."""
    return (getattr(getattr(exc, "orig", None), "sqlite_errorcode", 0) or 0) & 0xFF == _SQLITE_FULL


def _configure_sqlite(engine: Engine, busy_timeout_seconds: float) -> None:
    busy_ms = int(busy_timeout_seconds * 1000)

    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection, _record):
        # SQLAlchemy emits BEGIN itself (below), so the driver must not open transactions of its own
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute(f"PRAGMA busy_timeout = {busy_ms}")
        cursor.execute("PRAGMA foreign_keys = ON")
        # WAL persists in the file; switching needs a lock, so only the first connection asks for it
        if cursor.execute("PRAGMA journal_mode").fetchone()[0].lower() != "wal":
            cursor.execute("PRAGMA journal_mode = WAL")
        # In WAL mode, NORMAL syncs at checkpoints, not at every commit: a commit survives a killed
        # process, and a power cut can lose only whole recent transactions. Each generation and its
        # checkpoint commit together, so a lost commit is a generation to recompute, never a torn state.
        cursor.execute("PRAGMA synchronous = NORMAL")
        cursor.execute(f"PRAGMA wal_autocheckpoint = {_WAL_CHECKPOINT_PAGES}")
        cursor.execute(f"PRAGMA journal_size_limit = {_WAL_SIZE_LIMIT}")
        cursor.close()

    @event.listens_for(engine, "begin")
    def _on_begin(connection):
        immediate = connection.get_execution_options().get(IMMEDIATE, False)
        connection.exec_driver_sql("BEGIN IMMEDIATE" if immediate else "BEGIN")


POOL_SIZE = 40
"""Connections an engine keeps open once it has opened them: as many as the threads of the
service's threadpool (anyio's default, 40), so that a burst of requests reuses connections rather
than opening and closing one per request past the pool (SQLAlchemy's default keeps 5). A worker
opens only the few it uses. Up to `POOL_SIZE` more are opened for a moment under a larger burst."""


def make_engine(url: str, *, busy_timeout_seconds: float = 30.0) -> Engine:
    """An engine for `url` with the store's connection settings (see the module docstring)."""
    parsed = make_url(url)
    serializer = functools.partial(json.dumps, allow_nan=False)  # NaN is not JSON: fail loudly
    if parsed.get_backend_name() == "sqlite":
        database = parsed.database
        if not database or database == ":memory:" or database.startswith("file:"):
            raise StoreError(f"the job store needs an SQLite file shared by its processes, got {url!r}")
        Path(database).expanduser().parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(
            parsed,
            json_serializer=serializer,
            connect_args={"timeout": busy_timeout_seconds},
            pool_size=POOL_SIZE,
            max_overflow=POOL_SIZE,
        )
        _configure_sqlite(engine, busy_timeout_seconds)
        return engine
    connect = {name: value for name, value in _PG_CONNECT.items() if name not in parsed.query}
    connect_args = connect if parsed.get_backend_name() == "postgresql" else {}
    return create_engine(
        parsed,
        json_serializer=serializer,
        pool_pre_ping=True,
        connect_args=connect_args,
        pool_size=POOL_SIZE,
        max_overflow=POOL_SIZE,
    )


def give_back_wal_space(engine: Engine) -> None:
    """Checkpoint an SQLite store's write-ahead log and truncate it: on a full disk, the log's own
    pages may be all the space there is. Best effort: a store that cannot do it stays full."""
    try:
        with contextlib.closing(sqlite3.connect(engine.url.database, timeout=0.5)) as connection:
            connection.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    except sqlite3.Error:
        pass
