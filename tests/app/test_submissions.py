"""A burst of submissions: all are answered, at most SUBMIT_THREADS validated and stored at once."""

from __future__ import annotations

import asyncio
import threading

import httpx

import app.api.routes.jobs as jobs_routes
import workers
from tests.helpers.service import SPEC, make_client


def test_a_burst_is_served_a_few_at_a_time(sqlite_url, monkeypatch):
    lock, running, most = threading.Lock(), [0], [0]
    real = workers.submit_and_get

    def counted(*args, **kwargs):
        with lock:
            running[0] += 1
            most[0] = max(most[0], running[0])
        try:
            return real(*args, **kwargs)
        finally:
            with lock:
                running[0] -= 1

    monkeypatch.setattr(workers, "submit_and_get", counted)

    async def burst(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://service") as http:
            specs = [{**SPEC, "ga": {**SPEC["ga"], "seed": n + 1}} for n in range(16)]
            answers = await asyncio.gather(
                *(
                    http.post("/jobs", json=spec, headers={"Idempotency-Key": f"burst-{n}"})
                    for n, spec in enumerate(specs)
                )
            )
            return [answer.status_code for answer in answers]

    with make_client(sqlite_url) as client:  # migrates the store (the lifespan)
        statuses = asyncio.run(burst(client.app))
        assert statuses == [201] * 16
        assert client.get("/jobs").json()["count"] == 16
    assert 1 <= most[0] <= jobs_routes.SUBMIT_THREADS
