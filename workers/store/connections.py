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
leaves the pool's connections dead). A ping that fails in any way counts as a dead connection
(`_count_failed_pings_as_dead`), which the pool replaces.

A worker's PostgreSQL sessions are bounded on both ends by its lease (`make_engine(…,
worker_lease_seconds=L)`, the rule in `worker_session_options`): the server ends a worker's
transaction that waits on its client for a third of the lease, and both ends give a silent peer
up within the lease. A worker cut off from the server (a network partition) or frozen inside a
transaction then cannot hold its job's row lock past its lease: the claims' `FOR UPDATE SKIP
LOCKED` would skip the job until the server's own keepalives gave up, hours later. The settings
travel as session options (libpq `options`), so a pooler that drops them (PgBouncer in transaction
mode) must not stand between the workers and the server. The service's and the migrations'
sessions keep the server's defaults: they take no lease.
"""

from __future__ import annotations

import contextlib
import functools
import json
import sqlite3
from pathlib import Path

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import URL, make_url

from ..errors import StoreError

__all__ = [
    "IMMEDIATE",
    "POOL_SIZE",
    "make_engine",
    "worker_session_options",
    "is_full_disk",
    "give_back_wal_space",
]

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

# [s] the shortest bound `worker_session_options` gives: PostgreSQL's keepalive settings are whole
# seconds, and a second is far above a worker's gaps between the statements of one transaction
_SESSION_FLOOR_SECONDS = 1
_KEEPALIVE_PROBES = 3


def worker_session_options(lease_seconds: float) -> dict[str, int]:
    """The server settings of a worker's PostgreSQL session, from its lease L = `lease_seconds` [s].

    - `idle_in_transaction_session_timeout` [ms] = max(1 s, L/3). A worker's transaction sends its
      statements one after the other, milliseconds apart; one silent for L/3 is a worker cut off or
      frozen, and the server ends its session (SQLSTATE 25P03, a store fault to the worker), which
      rolls it back and frees the job's row lock well before the lease expires and another worker
      may take the job over.
    - `tcp_keepalives_idle` [s] = max(1, ⌊L/2⌋); `tcp_keepalives_count` = 3, fewer (down to 1) when
      L < 5 s; `tcp_keepalives_interval` [s] = max(1, ⌊(L − idle)/count⌋): idle + interval·count ≤ L,
      so the server's kernel declares a silent peer dead within the lease.
    - `tcp_user_timeout` [ms] = max(1 s, L): data the server sent that stays unacknowledged that
      long ends the connection (a peer gone while the server was talking).
    Floor: 1 s each, so a lease shorter than 2 s gets a dead peer noticed after 2 s.
    """
    floor = _SESSION_FLOOR_SECONDS
    idle = max(floor, int(lease_seconds // 2))
    count = min(_KEEPALIVE_PROBES, max(1, int(lease_seconds) - idle))
    interval = max(floor, int((lease_seconds - idle) // count))
    return {
        "idle_in_transaction_session_timeout": max(floor * 1000, round(lease_seconds * 1000 / 3)),
        "tcp_keepalives_idle": idle,
        "tcp_keepalives_interval": interval,
        "tcp_keepalives_count": count,
        "tcp_user_timeout": max(floor * 1000, round(lease_seconds * 1000)),
    }


def _postgres_connect_args(parsed: URL, worker_lease_seconds: float | None) -> dict:
    """libpq parameters for `parsed` (see the module docstring); the URL's own win."""
    defaults = dict(_PG_CONNECT)
    if worker_lease_seconds is None:
        return {name: value for name, value in defaults.items() if name not in parsed.query}
    session = worker_session_options(worker_lease_seconds)
    # the client's end by the same rule: a worker blocked on a dead server gives up within its lease
    # too. (A proxy on loopback acknowledges every byte and answers every probe itself, so the
    # partition tests cannot exercise these; only packets dropped between hosts or namespaces can.)
    defaults.update(
        keepalives_idle=session["tcp_keepalives_idle"],
        keepalives_interval=session["tcp_keepalives_interval"],
        keepalives_count=session["tcp_keepalives_count"],
        tcp_user_timeout=session["tcp_user_timeout"],
    )
    connect = {name: value for name, value in defaults.items() if name not in parsed.query}
    server = " ".join(f"-c {name}={value}" for name, value in session.items())
    # after ours, the URL's own options: the server takes the last -c of a name, so an explicit one wins
    own = parsed.query.get("options")
    connect["options"] = server if not own else f"{server} {own if isinstance(own, str) else ' '.join(own)}"
    return connect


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


def _count_failed_pings_as_dead(engine: Engine) -> None:
    """A pre-ping that fails for any reason marks its connection dead, so the pool replaces it.

    SQLAlchemy's ping on psycopg turns `autocommit` on before its `SELECT 1` and back off after.
    On a connection whose last exchange broke beneath the pool (a partition: the driver gave up
    while libpq still counts a command in progress), either step raises "can't change 'autocommit'
    now: connection in transaction status ACTIVE", a `ProgrammingError` that SQLAlchemy does not
    count as a disconnect: the checkout failed with it, a permanent error to the job that met it.
    The ping runs nothing of the caller's, so no failure of it can be the caller's fault.
    """

    @event.listens_for(engine, "handle_error")
    def _on_error(context):
        if context.is_pre_ping:
            context.is_disconnect = True


POOL_SIZE = 40
"""Connections an engine keeps open once it has opened them: as many as the threads of the
service's threadpool (anyio's default, 40), so that a burst of requests reuses connections rather
than opening and closing one per request past the pool (SQLAlchemy's default keeps 5). A worker
opens only the few it uses. Up to `POOL_SIZE` more are opened for a moment under a larger burst."""


def make_engine(url: str, *, busy_timeout_seconds: float = 30.0, worker_lease_seconds: float | None = None) -> Engine:
    """An engine for `url` with the store's connection settings (see the module docstring).

    `busy_timeout_seconds` [s]: SQLite's busy timeout. `worker_lease_seconds` [s]: a worker's lease,
    which bounds its PostgreSQL sessions (`worker_session_options`); None (the service, the
    migrations) leaves the server's defaults. SQLite ignores it.
    """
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
    postgres = parsed.get_backend_name() == "postgresql"
    connect_args = _postgres_connect_args(parsed, worker_lease_seconds) if postgres else {}
    engine = create_engine(
        parsed,
        json_serializer=serializer,
        pool_pre_ping=True,
        connect_args=connect_args,
        pool_size=POOL_SIZE,
        max_overflow=POOL_SIZE,
    )
    _count_failed_pings_as_dead(engine)
    return engine


def give_back_wal_space(engine: Engine) -> None:
    """Checkpoint an SQLite store's write-ahead log and truncate it: on a full disk, the log's own
    pages may be all the space there is. Best effort: a store that cannot do it stays full."""
    try:
        with contextlib.closing(sqlite3.connect(engine.url.database, timeout=0.5)) as connection:
            connection.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    except sqlite3.Error:
        pass
