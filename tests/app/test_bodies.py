"""Bodies found by trying bad input: JSON nested hundreds or thousands of levels deep, bodies over
the size limit, bodies that are not JSON. Each gets a 4xx with a short answer, never a 500."""

from __future__ import annotations

import json

import pytest

from tests.helpers.service import make_client

DEPTHS = [500, 800, 999, 2000, 5000]


@pytest.fixture(scope="module")
def api(tmp_path_factory):
    url = f"sqlite:///{tmp_path_factory.mktemp('bodies') / 'jobs.db'}"
    with make_client(url) as client:
        yield client


def _nested(depth: int, open_: str = "[", close: str = "]") -> str:
    return open_ * depth + "1" + close * depth


def _bodies(depth: int) -> list[tuple[str, str]]:
    deep = _nested(depth)
    return [
        ("/jobs", '{"scenario": {"trajectory_params": {"radius": ' + deep + "}}}"),
        ("/jobs", deep),
        ("/jobs", _nested(depth, '{"ga":', "}")),
        ("/evaluate", '{"controller": "pid", "gains": {"K_P": ' + deep + "}}"),
        ("/evaluate", '{"controller": "pid", "scenario": {"trajectory_params": {"radius": ' + deep + "}}}"),
    ]


def _shown(value) -> int:
    return len(value) if isinstance(value, str) else len(json.dumps(value, separators=(",", ":")))


@pytest.mark.parametrize("depth", DEPTHS)
def test_deep_bodies_are_a_short_4xx(api, depth):
    for path, body in _bodies(depth):
        response = api.post(path, content=body, headers={"Content-Type": "application/json"})
        assert response.status_code in (400, 422), (path, depth, response.text[:200])
        assert len(response.content) < 1000, (path, depth)
        if response.status_code == 400:
            assert response.json() == {"detail": "the JSON body is nested too deeply to be read"}
        else:
            for error in response.json()["detail"]:
                assert error["loc"][0] == "body" and error["msg"]
                assert _shown(error.get("input")) <= 80 and all(_shown(v) <= 80 for v in error.get("ctx", {}).values())
    assert api.get("/jobs").json()["count"] == 0  # nothing stored


def test_a_long_input_is_echoed_as_an_excerpt(api):
    radius = list(range(50_000))  # a valid kind of value (a list of numbers), but far too long
    response = api.post("/jobs", json={"ga": {"population": "x" * 100_000}, "scenario": {"seed": radius}})
    assert response.status_code == 422
    assert len(response.content) < 2000
    inputs = {tuple(error["loc"]): error["input"] for error in response.json()["detail"]}
    assert inputs[("body", "ga", "population")] == "x" * 79 + "…"
    seed = inputs[("body", "scenario", "seed")]
    assert seed.startswith("[0,1,2,3") and seed.endswith("…") and len(seed) == 80


def test_a_short_input_is_echoed_whole(api):
    response = api.post("/jobs", json={"ga": {"population": 3}})
    assert response.status_code == 422
    [error] = response.json()["detail"]
    assert error["loc"] == ["body", "ga", "population"] and error["input"] == 3


LIMIT = 2000


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The app with a body limit of LIMIT bytes."""
    url = f"sqlite:///{tmp_path_factory.mktemp('small') / 'jobs.db'}"
    with make_client(url, max_body_bytes=LIMIT) as client:
        yield client


def _padded(size: int) -> bytes:
    """A valid spec (the smallest job), padded with spaces to `size` bytes."""
    spec = json.dumps({"ga": {"population": 4, "generations": 1}}).encode()
    return spec + b" " * (size - len(spec))


def _chunks(body: bytes, size: int = 256):
    for start in range(0, len(body), size):
        yield body[start : start + size]


TOO_LARGE = f"the request body is larger than {LIMIT} bytes (HEXAROT_MAX_BODY_BYTES)"
JSON = {"Content-Type": "application/json"}


def test_a_body_up_to_the_limit_is_read(small):
    assert small.post("/jobs", content=_padded(LIMIT), headers=JSON).status_code == 201
    assert small.post("/jobs", content=_chunks(_padded(LIMIT)), headers=JSON).status_code == 201


@pytest.mark.parametrize("path", ["/jobs", "/evaluate"])
@pytest.mark.parametrize("streamed", [False, True], ids=["content-length", "chunked"])
def test_a_body_over_the_limit_is_413(small, path, streamed):
    before = small.get("/jobs").json()["count"]
    body = _padded(LIMIT + 1)
    response = small.post(path, content=_chunks(body) if streamed else body, headers=JSON)
    assert response.status_code == 413
    assert response.json() == {"detail": TOO_LARGE}
    assert response.headers["connection"] == "close"
    assert small.get("/jobs").json()["count"] == before


def test_five_megabytes_get_a_short_413(api):
    response = api.post("/jobs", content=b'{"ga": "' + b"x" * 5_000_000 + b'"}', headers=JSON)
    assert response.status_code == 413 and len(response.content) < 200
    assert "1048576 bytes" in response.json()["detail"]


@pytest.mark.parametrize("path", ["/jobs", "/evaluate"])
@pytest.mark.parametrize(
    ("request_", "shown"),
    [
        ({"content": b"{}", "headers": {"Content-Type": "text/plain"}}, "text/plain"),
        ({"data": {"ga": "1"}}, "application/x-www-form-urlencoded"),
        ({"files": {"spec": b"{}"}}, "multipart/form-data"),
        ({"content": b"{}"}, "none"),
    ],
    ids=["text", "form", "multipart", "no-type"],
)
def test_a_body_that_is_not_json_is_415(api, path, request_, shown):
    response = api.post(path, **request_)
    assert response.status_code == 415
    assert response.json() == {
        "detail": f"the request body must be JSON: send `Content-Type: application/json` (got {shown})"
    }
    assert api.get("/jobs").json()["count"] == 0


def test_no_body_is_the_default_job_whatever_its_type(api):
    for headers in ({}, {"Content-Type": "text/plain"}, JSON):
        response = api.post("/jobs", headers=headers)
        assert response.status_code == 201, headers
        assert response.json()["spec"]["ga"]["population"] == 100
    assert api.post("/jobs", content=b"{}", headers={"Content-Type": "application/merge-patch+json"}).status_code == 201
    for job in api.get("/jobs").json()["data"]:  # the module's other tests expect an empty store
        api.post(f"/jobs/{job['id']}/cancel")
        assert api.delete(f"/jobs/{job['id']}").status_code == 204


def test_413_and_415_are_in_the_document(api):
    document = api.get("/openapi.json").json()
    with_body = [
        (method, path)
        for path, item in document["paths"].items()
        for method, operation in item.items()
        if "requestBody" in operation
    ]
    assert ("post", "/jobs") in with_body and ("post", "/evaluate") in with_body
    for method, path in with_body:
        responses = document["paths"][path][method]["responses"]
        for code in ("413", "415"):
            schema = responses[code]["content"]["application/json"]["schema"]
            assert schema == {"$ref": "#/components/schemas/ErrorPublic"}, (method, path, code)
