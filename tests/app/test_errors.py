"""The error answers: every method of a path in `Allow`, a JSON 404 for an unknown path."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize(
    ("method", "path", "allow"),
    [
        ("PUT", "/jobs", "GET, POST"),
        ("PATCH", "/jobs/1", "DELETE, GET"),
        ("GET", "/jobs/1/cancel", "POST"),
        ("POST", "/healthz", "GET"),
    ],
)
def test_a_405_names_every_method_of_the_path(sqlite_client, method, path, allow):
    response = sqlite_client.request(method, path)
    assert response.status_code == 405
    assert response.headers["allow"] == allow and response.json() == {"detail": "Method Not Allowed"}


def test_an_unknown_path_is_a_json_404(sqlite_client):
    response = sqlite_client.get("/nothing/here")
    assert response.status_code == 404 and response.json() == {"detail": "Not Found"}
