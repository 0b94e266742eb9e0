"""The client's pieces: server-sent events (through httpx-sse), error details, the tracking errors of a series."""

from __future__ import annotations

import httpx
import numpy as np
import pytest

from app.cli.client import Client, ServiceError, Unreachable, describe_detail
from app.cli.plots import tracking_errors


def _stream(lines: list[str], *, content_type: str = "text/event-stream"):
    """A client whose GET /jobs/1/events answers `lines`; `sent` holds the requests."""
    sent = []

    def handler(request):
        sent.append(request)
        return httpx.Response(200, text="\n".join(lines) + "\n", headers={"Content-Type": content_type})

    return _client(handler), sent


def test_events_comments_ids_and_multiline_data():
    lines = [": hello", "event: generation", "id: 1", 'data: {"generation": 1,', 'data:  "best_cost": 2.5}', ""]
    lines += ["data: plain text", "", "retry: 1000", "", "event: end", 'data: {"status": "succeeded"}', ""]
    lines += ["event: cut", 'data: {"status": "running"}']  # a stream cut before the event's blank line
    client, sent = _stream(lines)
    events = list(client.events(1))
    assert [(e.event, e.data, e.id) for e in events] == [
        ("generation", {"generation": 1, "best_cost": 2.5}, "1"),
        ("message", "plain text", "1"),
        ("end", {"status": "succeeded"}, "1"),
        # the unterminated last event is not dispatched, as the event-stream standard says
    ]
    assert sent[0].headers["Accept"] == "text/event-stream" and "Last-Event-ID" not in sent[0].headers


def test_events_resume_after_the_last_event_id():
    client, sent = _stream(["event: generation", "id: 4", 'data: {"generation": 4}', ""])
    assert [e.id for e in client.events(1, last_event_id=3)] == ["4"]
    assert sent[0].headers["Last-Event-ID"] == "3"


def test_an_answer_that_is_not_an_event_stream_is_unreachable():
    client, _ = _stream(['{"id": 1}'], content_type="application/json")
    with pytest.raises(Unreachable):
        list(client.events(1))


def test_describe_detail_of_each_shape():
    assert describe_detail("no job with id 3") == "no job with id 3"
    errors = [
        {"loc": ["body", "ga", "population"], "msg": "too large"},
        {"loc": ["query", "limit"], "msg": "must be positive"},
        {"loc": [], "msg": "bad body"},
    ]
    assert describe_detail(errors) == "ga.population: too large; limit: must be positive; bad body"
    assert describe_detail({"message": "conflict\n  here"}) == "conflict here"
    assert len(describe_detail("x" * 1000)) == 300


def _client(handler) -> Client:
    return Client(url="http://fake", http=httpx.Client(transport=httpx.MockTransport(handler), base_url="http://fake"))


def test_error_answers_become_service_errors():
    def handler(request):
        if request.url.path == "/text":
            return httpx.Response(502, text="<html>Bad gateway</html>")
        return httpx.Response(409, json={"detail": "job 1 is running"})

    client = _client(handler)
    with pytest.raises(ServiceError) as caught:
        client.request("DELETE", "/jobs/1")
    assert (str(caught.value), caught.value.status_code) == ("job 1 is running (HTTP 409)", 409)
    with pytest.raises(ServiceError, match=r"^the service failed: <html>Bad gateway</html> \(HTTP 502\)$"):
        client.request("GET", "/text")


def test_a_transport_failure_is_unreachable():
    def handler(request):
        raise httpx.ReadTimeout("timed out", request=request)

    with pytest.raises(Unreachable, match="did not answer in time"):
        _client(handler).job(1)


def test_tracking_errors_of_one_individual():
    T = 5
    t = np.linspace(0.0, 0.004, T)
    X_ref = np.zeros((T, 6))
    X = X_ref.copy()
    X[:, 1] = 0.003  # 3 mm off in y
    psi_ref = np.zeros((T, 6))
    psi = np.full((T, 6), -np.radians(0.5))
    flat = tracking_errors({"t": t, "X": X, "X_ref": X_ref, "psi": psi, "psi_ref": psi_ref})
    batch = tracking_errors({"t": t, "X": X[:, None], "X_ref": X_ref[:, None], "psi": psi[:, None], "psi_ref": psi_ref})
    for tracking in (flat, batch):
        np.testing.assert_allclose(tracking.position_mm, 3.0)
        np.testing.assert_allclose(tracking.joint_deg, 0.5)
    with pytest.raises(ValueError, match="shape"):
        tracking_errors({"t": t, "X": X[:, :3], "X_ref": X_ref, "psi": psi, "psi_ref": psi_ref})
