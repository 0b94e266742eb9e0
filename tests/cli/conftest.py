"""Fixtures of the CLI's unit tests: a fake service behind `httpx.MockTransport`.

The fake answers the REST API's routes from a dict of job resources, with the status codes and
the `detail` shapes of the real service (404 for an unknown id, 409 for a finished job's cancel,
422 with FastAPI's list of errors). The CLI is run with typer's `CliRunner`, its
`app.cli.options.connect` patched to talk to the fake; the real service is exercised end to end in `tests/e2e`.
"""

from __future__ import annotations

import httpx
import pytest
from typer.testing import CliRunner

import app.cli as cli
import workers
from app.cli import options
from app.cli.client import Client
from tests.helpers.fake_service import TINY_SPEC, FakeService


@pytest.fixture(scope="session")
def tiny_run():
    """(spec, history rows, result) of a tiny job run in this process, as JSON dicts."""
    spec = workers.validate_spec(TINY_SPEC)
    history, result = workers.run(spec)
    return (
        spec.model_dump(mode="json"),
        [row.model_dump(mode="json") for row in history],
        result.model_dump(mode="json"),
    )


@pytest.fixture(autouse=True)
def _no_client_environment(monkeypatch):
    """The developer's HEXAROT_URL and HEXAROT_API_TOKEN must not leak into these tests."""
    monkeypatch.delenv("HEXAROT_URL", raising=False)
    monkeypatch.delenv("HEXAROT_API_TOKEN", raising=False)


@pytest.fixture
def fake(monkeypatch) -> FakeService:
    """A fake service the CLI's commands talk to."""
    service = FakeService()

    def client(url: str, token: str | None) -> Client:
        http = httpx.Client(transport=httpx.MockTransport(service.handle), base_url="http://fake")
        return Client(url="http://fake", token=token, http=http)

    monkeypatch.setattr(options, "connect", client)
    return service


@pytest.fixture
def run_cli():
    """run_cli(*args) -> click Result of `hexarot-tune *args`, stdout and stderr apart."""
    runner = CliRunner()

    def run(*args: str, env: dict | None = None):
        return runner.invoke(cli.app, list(args), env=env, catch_exceptions=False)

    return run
