"""GET /workers: the workers seen, their last heartbeat and current job, and whether they live."""

from __future__ import annotations

from datetime import timedelta

from tests.helpers.service import SPEC, worker_for
from workers.store import registry
from workers.store.database import utcnow


def test_a_worker_is_listed_with_its_job_while_it_runs(client):
    job_id = client.post("/jobs", json=SPEC).json()["id"]
    worker = worker_for(client, name="listed-worker")
    claim = worker.claim()
    listed = client.get("/workers").json()
    assert listed["count"] == 1
    [entry] = listed["data"]
    assert set(entry) == {"name", "started_at", "last_heartbeat_at", "job_id", "alive"}
    assert entry["name"] == "listed-worker" and entry["job_id"] == job_id and entry["alive"] is True
    worker.run_claim(claim)
    worker.run(once=True)  # nothing left to claim: it stops and leaves the registry
    assert client.get("/workers").json() == {"data": [], "count": 0}


def test_a_silent_worker_is_not_alive(sqlite_client):
    settings = sqlite_client.app.state.settings
    silent_for = timedelta(seconds=settings.lease_seconds + settings.poll_seconds + 1)
    with sqlite_client.app.state.store.write() as session:
        registry.touch_worker(session, name="killed", job_id=None, now=utcnow() - silent_for)
        registry.touch_worker(session, name="idle", job_id=None)
    listed = {w["name"]: w["alive"] for w in sqlite_client.get("/workers").json()["data"]}
    assert listed == {"killed": False, "idle": True}
