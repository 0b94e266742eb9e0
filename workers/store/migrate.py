"""Apply and check the job store's Alembic migrations (the `migrations` package).

`upgrade(store)` is `hexarot-tune db upgrade`; the worker calls it when it starts and the
service when it starts. `check_schema(store)` tells a user of an outdated store the command; the
library API (`workers.library`) calls it before it opens a session of its own.

The dependency runs one way: `migrations/env.py` and the revisions import the store and the models;
this module does not import `migrations`, it hands Alembic the scripts' folder, which it finds
without running the package (Alembic then loads `env.py` when a command runs).
"""

from __future__ import annotations

import importlib.util
import weakref

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from alembic.util import CommandError
from sqlalchemy.exc import DBAPIError, SQLAlchemyError

from ..errors import SchemaOutdated, StoreError
from .database import Store
from .faults import store_error

__all__ = ["alembic_config", "upgrade", "downgrade", "current_revision", "head_revision", "check_schema"]

UPGRADE_COMMAND = "hexarot-tune db upgrade"


def _script_location() -> str:
    """The folder of the `migrations` scripts: found, not imported, so that the store's modules and the
    revisions that import them do not import each other."""
    found = importlib.util.find_spec("migrations")
    if found is None or not found.submodule_search_locations:
        raise StoreError("the job store's migrations are not installed beside workers (the `migrations` package)")
    return found.submodule_search_locations[0]


_SCRIPT_LOCATION = _script_location()

# The stores found at head in this process: a running store's schema does not go back, so the
# library API checks each store once, not at every call. `upgrade` forgets the store it migrates.
_AT_HEAD: weakref.WeakSet[Store] = weakref.WeakSet()


def alembic_config(store: Store) -> Config:
    """An Alembic config for `store`, without an ini file: the migrations ship inside the package."""
    config = Config()
    config.set_main_option("script_location", _SCRIPT_LOCATION)
    config.attributes["store"] = store
    return config


def upgrade(store: Store, revision: str = "head") -> None:
    """Migrate the store up to `revision` (safe to run from several processes at once).

    Raises `StoreError` if the store fails or holds a revision this code does not know.
    """
    _AT_HEAD.discard(store)
    try:
        command.upgrade(alembic_config(store), revision)
    except CommandError as exc:  # e.g. a revision this code does not know: a newer schema
        raise StoreError(f"migrating the job store {store.display_url} failed: {exc}") from exc
    except DBAPIError as exc:
        raise store_error(exc, doing=f"migrating the job store {store.display_url}") from exc


def downgrade(store: Store, revision: str) -> None:
    """Migrate the store down to `revision` ("base" drops every table)."""
    _AT_HEAD.discard(store)
    command.downgrade(alembic_config(store), revision)


def _script() -> ScriptDirectory:
    return ScriptDirectory(_SCRIPT_LOCATION)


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
        raise store_error(exc, doing=f"reading the schema revision of the job store {store.display_url}") from exc


def check_schema(store: Store) -> None:
    """Raise `SchemaOutdated` unless the store's schema is at this code's head revision, naming the
    upgrade command (or saying a newer hexarot-tune migrated it); `StoreError` if the store does
    not answer. Once a store is found at head it is not asked again in this process."""
    if store in _AT_HEAD:
        return
    current, head = current_revision(store), head_revision()
    if current == head:
        _AT_HEAD.add(store)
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
