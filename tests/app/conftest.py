"""Fixtures of the service tests: an app on a fresh store per test, an in-process worker.

Every test gets its own SQLite file (tmp_path); the core API tests run on PostgreSQL too (a
database of their own, created and dropped by the workers' fixtures; skipped when no server
answers). The app runs through FastAPI's TestClient, lifespan included (so the store is migrated
as `serve` would), and jobs run on a `workers.Worker` in this process.
"""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from app.api.main import create_app
from app.api.settings import ApiSettings, get_settings
from workers.runtime.worker import Worker
from workers.settings import Settings
from workers.settings import get_settings as get_worker_settings

# the workers' PostgreSQL fixtures: pg_admin (skips without a server) and pg_url (a fresh database)
from ..workers.conftest import ENGINE, FAST_QUEUE, pg_admin, pg_url, spec_dict  # noqa: F401

SPEC = spec_dict(population=8, generations=3, duration=0.5)
"""A small job: population 8, 3 generations, 0.5 s of the spiral, on the test engine."""

UNREACHABLE_URL = "postgresql+psycopg://nobody:hunter2@127.0.0.1:1/none?connect_timeout=1"
"""A store that never answers (nothing listens on port 1)."""

TEST_SETTINGS = {"events_poll_seconds": 0.05, **FAST_QUEUE}


@pytest.fixture(autouse=True)
def _fresh_settings(monkeypatch, tmp_path):
    """No test reads the developer's store, token or settings: a temporary store, caches cleared."""
    monkeypatch.setenv("HEXAROT_DATABASE_URL", f"sqlite:///{tmp_path / 'default.db'}")
    for name in ("HEXAROT_API_TOKEN", "HEXAROT_ALLOW_NO_TOKEN", "HEXAROT_HOST", "HEXAROT_PORT"):
        monkeypatch.delenv(name, raising=False)
    get_settings.cache_clear()
    get_worker_settings.cache_clear()
    yield
    get_settings.cache_clear()
    get_worker_settings.cache_clear()


def make_client(url: str, **settings) -> TestClient:
    """A TestClient of a new app on `url` (use it as a context manager: that runs the lifespan)."""
    return TestClient(create_app(ApiSettings(database_url=url, **{**TEST_SETTINGS, **settings})))


@pytest.fixture
def sqlite_url(tmp_path) -> str:
    return f"sqlite:///{tmp_path / 'jobs.db'}"


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def store_url(request) -> str:
    """An empty database on each backend."""
    return request.getfixturevalue("sqlite_url" if request.param == "sqlite" else "pg_url")


@pytest.fixture
def client(store_url):
    """The app on a fresh store of each backend."""
    with make_client(store_url) as client:
        yield client


@pytest.fixture
def sqlite_client(sqlite_url):
    """The app on a fresh SQLite store, for tests whose subject is not the store."""
    with make_client(sqlite_url) as client:
        yield client


def worker_for(client: TestClient, name: str = "test-worker") -> Worker:
    """A worker on the client's store, with fast queue settings."""
    store = client.app.state.store
    return Worker(store, settings=Settings(database_url=store.url, **FAST_QUEUE), name=name)


def run_jobs(client: TestClient) -> int:
    """Run every queued job to its end in this process; returns how many ran."""
    return worker_for(client).run(once=True)
