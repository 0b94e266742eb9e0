"""Apply and check the job store's Alembic migrations (the `migrations` package).

`upgrade(store)` is `hexarot-tune db upgrade`; the worker calls it when it starts and the
service when it starts. `check_schema(store)` tells a user of an outdated store the command.
"""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from alembic.util import CommandError
from sqlalchemy.exc import SQLAlchemyError

from .errors import SchemaOutdated, StoreError
from .store import Store

__all__ = ["alembic_config", "upgrade", "downgrade", "current_revision", "head_revision", "check_schema"]

UPGRADE_COMMAND = "hexarot-tune db upgrade"


def alembic_config(store: Store) -> Config:
    """An Alembic config for `store`, without an ini file: the migrations ship inside the package."""
    import migrations

    config = Config()
    config.set_main_option("script_location", str(Path(migrations.__file__).parent))
    config.attributes["store"] = store
    return config


def upgrade(store: Store, revision: str = "head") -> None:
    """Migrate the store up to `revision` (safe to run from several processes at once)."""
    try:
        command.upgrade(alembic_config(store), revision)
    except CommandError as exc:  # e.g. a revision this code does not know: a newer schema
        raise StoreError(f"migrating the job store {store.display_url} failed: {exc}") from exc


def downgrade(store: Store, revision: str) -> None:
    """Migrate the store down to `revision` ("base" drops every table)."""
    command.downgrade(alembic_config(store), revision)


def _script() -> ScriptDirectory:
    import migrations

    return ScriptDirectory(str(Path(migrations.__file__).parent))


def head_revision() -> str:
    """The newest revision this code knows."""
    return _script().get_current_head()


def current_revision(store: Store) -> str | None:
    """The store's revision, or None if it has no schema yet. Raises `StoreError` if the store
    does not answer."""
    try:
        with store.engine.connect() as connection:
            return MigrationContext.configure(connection).get_current_revision()
    except SQLAlchemyError as exc:
        raise StoreError(f"reading the schema revision of the job store {store.display_url} failed: {exc}") from exc


def check_schema(store: Store) -> None:
    """Raise `SchemaOutdated` unless the store's schema is at this code's head revision."""
    current, head = current_revision(store), head_revision()
    if current == head:
        return
    if current is not None:
        try:
            _script().get_revision(current)
        except CommandError:
            raise SchemaOutdated(
                f"the job store {store.display_url} is at schema revision {current}, which this code does not "
                f"know (it needs {head}): it was migrated by a newer hexarot-tune"
            ) from None
    state = "has no schema" if current is None else f"is at schema revision {current}"
    raise SchemaOutdated(f"the job store {store.display_url} {state}, this code needs {head}: run `{UPGRADE_COMMAND}`")
