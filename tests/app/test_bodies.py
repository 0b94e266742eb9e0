"""Bodies found by trying bad input: JSON nested hundreds or thousands of levels deep, bodies over
the size limit, bodies that are not JSON. Each gets a 4xx with a short answer, never a 500."""

from __future__ import annotations

import json

import pytest

from .conftest import make_client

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
