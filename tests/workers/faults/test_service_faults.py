"""The HTTP service while its store fails for real: 503 with a clear message while the tests' own
PostgreSQL server is down (killed) or an SQLite disk is full, and back to normal once it answers."""

from __future__ import annotations

from fastapi.testclient import TestClient

import workers
from app.api.main import create_app
from app.api.settings import ApiSettings
from tests.helpers.faults import fill
from tests.helpers.jobs import TINY
from workers.store.database import Store

UNAVAILABLE = "the job store is unavailable; retry later (the service's log says why)"


def test_a_killed_postgres_is_503_everywhere_until_it_is_back(pg_server, own_pg_url):
    app = create_app(ApiSettings(database_url=own_pg_url), migrate=False)
    with TestClient(app) as client:
        assert client.get("/healthz").status_code == 200
        job_id = client.post("/jobs", json=TINY).json()["id"]  # the pool now holds live connections
        pg_server.kill()
        try:
            health = client.get("/healthz")
            assert health.status_code == 503 and health.json()["status"] == "unavailable"
            assert health.json()["detail"].startswith("the job store does not answer")
            for method, path in [("POST", "/jobs"), ("GET", f"/jobs/{job_id}"), ("GET", "/jobs"), ("GET", "/workers")]:
                response = client.request(method, path, json=TINY if method == "POST" else None)
                assert response.status_code == 503, (method, path, response.text)
                assert response.json() == {"detail": UNAVAILABLE}
                assert response.headers["retry-after"] == "5"
        finally:
            pg_server.start()
        assert client.get("/healthz").status_code == 200
        assert client.post("/jobs", json=TINY).status_code == 201
        assert client.get(f"/jobs/{job_id}").json()["status"] == "queued"
        assert client.get("/jobs").json()["count"] == 2  # the submission refused during the outage stored nothing


def test_a_full_sqlite_disk_is_503_for_submissions_and_reads_go_on(small_tmpfs):
    url = f"sqlite:///{small_tmpfs / 'jobs.db'}"
    with TestClient(create_app(ApiSettings(database_url=url))) as client:
        job_id = client.post("/jobs", json=TINY).json()["id"]
        filler = fill(small_tmpfs)
        refused = client.post("/jobs", json=TINY)
        assert refused.status_code == 503 and refused.json() == {"detail": UNAVAILABLE}
        assert client.get(f"/jobs/{job_id}").status_code == 200  # reading needs no space
        filler.unlink()
        assert client.post("/jobs", json=TINY).status_code == 201
    store = Store(url)
    assert workers.list_jobs(store=store)[1] == 2
    store.dispose()
