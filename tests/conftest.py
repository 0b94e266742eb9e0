"""Fixtures every folder of the tests shares: the default robot, a seeded generator, fresh settings,
and empty stores on both backends.

Settings: no test reads the developer's store, token or settings; each gets a temporary default
store and the settings' caches cleared. PostgreSQL: the server of HEXAROT_TEST_POSTGRES_URL
(`tests.helpers.jobs.PG_URL`); each test gets a database of its own, created from that one and
dropped afterwards; the tests skip when no server answers. Helpers that are not fixtures are in
`tests/helpers/`, imported from there (never from a conftest).
"""

from __future__ import annotations

import os
import secrets
import sys

import numpy as np
import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

import sim
from tests.helpers.jobs import PG_URL
from workers.settings import get_settings as get_worker_settings

# what a developer's shell may set that would change what a test sees
_DEVELOPER_SETTINGS = ("HEXAROT_API_TOKEN", "HEXAROT_ALLOW_NO_TOKEN", "HEXAROT_HOST", "HEXAROT_PORT")


@pytest.fixture(scope="session")
def robot():
    return sim.Robot.default()


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


# ----------------------------------------------------------------------------- settings
def _clear_settings_caches() -> None:
    get_worker_settings.cache_clear()
    service = sys.modules.get("app.api.settings")  # loaded by the service's tests only; no cache before
    if service is not None:
        service.get_settings.cache_clear()


@pytest.fixture(autouse=True)
def _fresh_settings(monkeypatch, tmp_path):
    """No test reads the developer's store, token or settings: a temporary store, caches cleared."""
    monkeypatch.setenv("HEXAROT_DATABASE_URL", f"sqlite:///{tmp_path / 'default.db'}")
    for name in _DEVELOPER_SETTINGS:
        monkeypatch.delenv(name, raising=False)
    _clear_settings_caches()
    yield
    _clear_settings_caches()


# ----------------------------------------------------------------------------- stores
@pytest.fixture
def sqlite_url(tmp_path) -> str:
    return f"sqlite:///{tmp_path / 'jobs.db'}"


def _pg_admin():
    engine = create_engine(PG_URL, isolation_level="AUTOCOMMIT", connect_args={"connect_timeout": 3})
    try:
        with engine.connect() as connection:
            connection.execute(text("SELECT 1"))
    except Exception as exc:  # noqa: BLE001 - any failure to connect means "no server here"
        engine.dispose()
        pytest.skip(f"no PostgreSQL server answers at {make_url(PG_URL).render_as_string(hide_password=True)}: {exc}")
    return engine


@pytest.fixture(scope="session")
def pg_admin():
    engine = _pg_admin()
    yield engine
    engine.dispose()


@pytest.fixture
def pg_url(pg_admin) -> str:
    """The URL of a new, empty PostgreSQL database, dropped after the test."""
    name = f"hexarot_test_{os.getpid()}_{secrets.token_hex(4)}"
    with pg_admin.connect() as connection:
        connection.execute(text(f'CREATE DATABASE "{name}"'))
    yield make_url(PG_URL).set(database=name).render_as_string(hide_password=False)
    with pg_admin.connect() as connection:
        connection.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def store_url(request) -> str:
    """An empty database on each backend."""
    return request.getfixturevalue("sqlite_url" if request.param == "sqlite" else "pg_url")
