"""The service in this process: a TestClient of a new app on a store, and a worker that runs its jobs."""

from __future__ import annotations

from fastapi.testclient import TestClient

from app.api.main import create_app
from app.api.settings import ApiSettings
from tests.helpers.jobs import FAST_QUEUE, spec_dict
from workers.runtime.worker import Worker
from workers.settings import Settings

SPEC = spec_dict(population=8, generations=3, duration=0.5)
"""A small job: population 8, 3 generations, 0.5 s of the spiral, on the test engine."""


"""A small job: population 8, 3 generations, 0.5 s of the spiral, on the test engine."""


UNREACHABLE_URL = "postgresql+psycopg://nobody:hunter2@127.0.0.1:1/none?connect_timeout=1"
"""A store that never answers (nothing listens on port 1)."""


"""A store that never answers (nothing listens on port 1)."""


TEST_SETTINGS = {"events_poll_seconds": 0.05, **FAST_QUEUE}


def make_client(url: str, **settings) -> TestClient:
    """A TestClient of a new app on `url` (use it as a context manager: that runs the lifespan)."""
    return TestClient(create_app(ApiSettings(database_url=url, **{**TEST_SETTINGS, **settings})))


def worker_for(client: TestClient, name: str = "test-worker") -> Worker:
    """A worker on the client's store, with fast queue settings."""
    store = client.app.state.store
    return Worker(store, settings=Settings(database_url=store.url, **FAST_QUEUE), name=name)


def run_jobs(client: TestClient) -> int:
    """Run every queued job to its end in this process; returns how many ran."""
    return worker_for(client).run(once=True)
