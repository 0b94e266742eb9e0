"""Alembic environment of the job store.

Run through `workers.store.migrate` (which passes its `Store` in `config.attributes["store"]`), or by
the alembic command line with `HEXAROT_DATABASE_URL` set. The whole upgrade runs in one
transaction that first takes a lock, so several workers starting at once on an empty database
apply it once: PostgreSQL takes a transaction-scoped advisory lock; on SQLite the store's write
connection begins with BEGIN IMMEDIATE, which holds the database's write lock. Both backends
have transactional DDL, so a failed upgrade leaves the schema as it was.
"""

from __future__ import annotations

from alembic import context
from sqlalchemy import text

from workers.store.database import Store
from workers.store.models import Base

# an arbitrary constant: the advisory lock key of hexarot-tune's migrations
_PG_LOCK_KEY = 0x6865786172


def _store() -> Store:
    store = context.config.attributes.get("store")
    if store is None:
        url = context.config.get_main_option("sqlalchemy.url")
        store = Store(url) if url else Store.from_settings()
    return store


def run_migrations_offline() -> None:
    url = context.config.get_main_option("sqlalchemy.url") or _store().url
    context.configure(
        url=url, target_metadata=Base.metadata, literal_binds=True, render_as_batch=url.startswith("sqlite")
    )
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_online() -> None:
    store = _store()
    with store.write_engine.connect() as connection, connection.begin():
        if connection.dialect.name == "postgresql":
            connection.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": _PG_LOCK_KEY})
        context.configure(
            connection=connection,
            target_metadata=Base.metadata,
            render_as_batch=connection.dialect.name == "sqlite",
            transactional_ddl=True,
        )
        context.run_migrations()


if context.is_offline_mode():
    run_migrations_offline()
else:
    run_migrations_online()
