"""GET /jobs/{id}/events: one server-sent event per finished generation, then the final state,
for a finished job (replayed) and for a running one (polled), on SQLite and PostgreSQL."""

from __future__ import annotations

import json
import threading

import app.api.routes.jobs as jobs_module
import workers
from tests.helpers.service import SPEC, run_jobs


def parse_events(text: str) -> list[dict]:
    """The events of an SSE stream: [{"event", "id", "data" (parsed JSON)}], comments skipped."""
    events = []
    for block in text.replace("\r\n", "\n").split("\n\n"):
        fields: dict = {}
        for line in block.split("\n"):
            if not line or line.startswith(":"):
                continue
            name, _, value = line.partition(":")
            fields[name] = value.removeprefix(" ")
        if fields:
            events.append({"event": fields.get("event"), "id": fields.get("id"), "data": json.loads(fields["data"])})
    return events


def _stream(client, job_id, **headers) -> list[dict]:
    with client.stream("GET", f"/jobs/{job_id}/events", headers=headers) as response:
        assert response.status_code == 200
        assert response.headers["content-type"].startswith("text/event-stream")
        return parse_events(response.read().decode())


def test_a_finished_job_is_replayed_then_its_final_state(client):
    job_id = client.post("/jobs", json=SPEC).json()["id"]
    run_jobs(client)
    events = _stream(client, job_id)
    history = client.get(f"/jobs/{job_id}/history").json()["data"]
    assert [e["event"] for e in events] == ["generation"] * 3 + ["final"]
    assert [e["id"] for e in events[:3]] == ["1", "2", "3"]
    assert [e["data"] for e in events[:3]] == history
    assert events[-1]["data"] == client.get(f"/jobs/{job_id}").json()
    # a reconnecting client gets only what it has not seen
    resumed = _stream(client, job_id, **{"Last-Event-ID": "2"})
    assert [(e["event"], e["id"]) for e in resumed] == [("generation", "3"), ("final", None)]


def test_a_running_job_streams_each_generation_once_then_the_final_state(client, monkeypatch):
    job_id = client.post("/jobs", json=SPEC).json()["id"]
    first_poll = threading.Event()
    seen = []
    real = jobs_module._snapshot

    def snapshot(store, job_id):
        job, rows = real(store, job_id)
        seen.append(job.status.value)
        first_poll.set()
        return job, rows

    monkeypatch.setattr(jobs_module, "_snapshot", snapshot)

    def work():  # the job starts only once the stream has seen it unfinished
        first_poll.wait()
        run_jobs(client)

    thread = threading.Thread(target=work)
    thread.start()
    try:
        events = _stream(client, job_id)
    finally:
        first_poll.set()
        thread.join()
    assert seen[0] == "queued" and seen[-1] == "succeeded" and len(seen) >= 2
    assert [(e["event"], e["id"]) for e in events] == [("generation", str(g)) for g in (1, 2, 3)] + [("final", None)]
    assert [e["data"] for e in events[:3]] == client.get(f"/jobs/{job_id}/history").json()["data"]
    final = events[-1]["data"]
    assert final["status"] == "succeeded" and final["result"]["cost"] == events[2]["data"]["best_cost"]


def test_a_job_cancelled_while_queued_ends_its_stream(client):
    job_id = client.post("/jobs", json=SPEC).json()["id"]
    client.post(f"/jobs/{job_id}/cancel")
    events = _stream(client, job_id)
    assert [e["event"] for e in events] == ["final"] and events[0]["data"]["status"] == "cancelled"


def test_a_stream_reports_a_job_deleted_meanwhile(client, monkeypatch):
    job_id = client.post("/jobs", json=SPEC).json()["id"]
    real = jobs_module._snapshot

    def snapshot(store, job_id):  # the job is cancelled and deleted as the stream starts reading
        workers.cancel(job_id, store=store)
        workers.delete(job_id, store=store)
        return real(store, job_id)

    monkeypatch.setattr(jobs_module, "_snapshot", snapshot)
    events = _stream(client, job_id)
    assert [e["event"] for e in events] == ["error"] and "no job with id" in events[0]["data"]["detail"]
