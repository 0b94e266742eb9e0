"""/healthz: 200 when the store answers at this code's schema; 503 saying why otherwise. The
other routes answer 503, never 500, when the store fails."""

from __future__ import annotations

from fastapi.testclient import TestClient
from sqlalchemy import text

from app.api.main import create_app
from app.api.settings import ApiSettings
from tests.helpers.service import UNREACHABLE_URL, make_client
from workers.store import migrate


def test_a_current_store_is_healthy(client):
    response = client.get("/healthz")
    head = migrate.head_revision()
    assert response.status_code == 200
    assert response.json() == {
        "status": "ok",
        "backend": client.app.state.store.backend,
        "revision": head,
        "head": head,
        "detail": None,
    }


def test_an_outdated_store_is_503_with_the_upgrade_command(sqlite_url):
    with make_client(sqlite_url) as client:
        migrate.downgrade(client.app.state.store, "0001")
        response = client.get("/healthz")
        assert response.status_code == 503
        body = response.json()
        assert body["status"] == "unavailable" and body["revision"] == "0001"
        assert "hexarot-tune db upgrade" in body["detail"]


def test_a_store_of_newer_code_is_503(sqlite_url):
    with make_client(sqlite_url) as client:
        with client.app.state.store.write() as session:
            session.execute(text("UPDATE alembic_version SET version_num = '9999'"))
        assert client.get("/healthz").json()["revision"] == "9999"
        assert client.get("/healthz").status_code == 503


def test_an_unreachable_store_is_503_everywhere_and_its_address_is_not_told():
    app = create_app(ApiSettings(database_url=UNREACHABLE_URL), migrate=False)
    with TestClient(app) as client:
        health = client.get("/healthz")
        assert health.status_code == 503 and health.json()["status"] == "unavailable"
        for method, path in [("GET", "/jobs"), ("POST", "/jobs"), ("GET", "/jobs/1"), ("GET", "/workers")]:
            response = client.request(method, path)
            assert response.status_code == 503, (method, path)
            assert response.json()["detail"] == "the job store is unavailable; retry later (the service's log says why)"
        everything = health.text + response.text
        assert "127.0.0.1" not in everything and "hunter2" not in everything


def test_an_unmigrated_store_is_503_naming_the_command(sqlite_url):
    with TestClient(create_app(ApiSettings(database_url=sqlite_url), migrate=False)) as client:
        response = client.get("/jobs")
        assert response.status_code == 503 and "hexarot-tune db upgrade" in response.json()["detail"]


def test_the_service_migrates_its_store_when_it_starts(sqlite_url):
    with make_client(sqlite_url) as client:
        assert migrate.current_revision(client.app.state.store) == migrate.head_revision()
