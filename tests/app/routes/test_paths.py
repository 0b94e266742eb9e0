"""POST /paths/check and waypoints in POST /jobs through the real app: a path file checked as a
submission checks it, each bad file or bad row a 422 naming its line or waypoint, nothing stored."""

from __future__ import annotations

import pytest

from tests.helpers.plant import WAYPOINTS
from tests.helpers.service import make_client

HEADER = "t,x,y,z,roll,pitch,yaw"
GOOD = HEADER + "\n" + "\n".join(",".join(repr(v) for v in row) for row in WAYPOINTS) + "\n"
JOB = {"ga": {"population": 4, "generations": 1, "seed": 1}}


@pytest.fixture
def client(store_url):
    with make_client(store_url) as client:
        yield client


def _waypoints_job(rows, **scenario) -> dict:
    return {**JOB, "scenario": {"trajectory": "waypoints", "trajectory_params": {"waypoints": rows}, **scenario}}


def test_a_good_file_is_reported(client):
    response = client.post("/paths/check", json={"csv": GOOD})
    assert response.status_code == 200, response.text
    report = response.json()
    assert report["ok"] and report["errors"] == [] and report["warnings"] == []
    assert report["waypoints"] == WAYPOINTS and report["duration"] == 2.0 and report["samples"] == 2000
    assert report["peak_torque"] == pytest.approx(300.9, abs=0.05) and report["peak_torque_joint"] == 5
    assert report["tau_max"] == 2000.0
    preview = report["preview"]
    assert len(preview["t"]) == len(preview["X"]) <= 1001 and preview["t"][-1] == pytest.approx(1.999)
    assert client.get("/jobs").json()["count"] == 0


def test_the_file_is_read_in_its_units_and_checked_on_the_scenarios_plant(client):
    mm = HEADER + "\n0,0,0,850,0,0,0\n1,50,0,850,0,0,5\n"
    body = {"csv": mm, "units": "mm,deg", "scenario": {"robot": {"tau_max": 200.0}, "duration": 0.5}}
    report = client.post("/paths/check", json=body).json()
    assert report["waypoints"][1] == pytest.approx([1.0, 0.05, 0.0, 0.85, 0.0, 0.0, 0.08726646259971647])
    assert report["duration"] == 0.5 and report["tau_max"] == 200.0
    (warning,) = report["warnings"]
    assert warning["code"] == "torque_above_max" and "above tau_max = 200 N·m" in warning["message"]


def test_a_waypoint_out_of_reach_is_an_error_of_the_report_with_a_preview(client):
    rows = [list(row) for row in WAYPOINTS]
    rows[2][3] = 1.5
    text = HEADER + "\n" + "\n".join(",".join(map(repr, row)) for row in rows) + "\n"
    report = client.post("/paths/check", json={"csv": text}).json()
    assert not report["ok"] and report["peak_torque"] is None and report["preview"] is not None
    (error,) = report["errors"]
    assert error["field"] == "scenario.trajectory_params.waypoints"
    assert error["message"].startswith("waypoint 3 out of reach at t = 0.8 s: leg")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (HEADER.replace(",yaw", "") + "\n0,0,0,0.85,0,0\n", "line 1: the header must be t,x,y,z,roll,pitch,yaw"),
        (GOOD.replace("0.82,0.0", "0.82,abc", 1), "line 3: roll 'abc' is not a number"),
        (GOOD.replace("\n0.8,", "\n0.3,", 1), "line 4: t = 0.3 s does not come after line 3's t = 0.4 s"),
        (GOOD.replace("\n2.0,", "\n2.0004,", 1), "line 7: the last time 2.0004 s"),
        (GOOD + "2.5,0,0,0.85,0,0\n", "line 8: 6 values"),
    ],
)
def test_a_bad_file_is_a_422_naming_its_line(client, text, message):
    response = client.post("/paths/check", json={"csv": text})
    assert response.status_code == 422
    (detail,) = response.json()["detail"]
    assert detail["loc"] == ["body", "csv"] and detail["msg"].startswith(message), detail


def test_unknown_units_are_a_422_naming_them(client):
    (detail,) = client.post("/paths/check", json={"csv": GOOD, "units": "in,deg"}).json()["detail"]
    assert detail["loc"] == ["body", "units"] and "m|mm" in detail["msg"]


def test_a_scenario_path_is_checked_without_a_file(client):
    report = client.post("/paths/check", json={"scenario": {"trajectory": "sine"}}).json()
    assert report["ok"] and report["waypoints"] is None and report["samples"] == 2000


def test_a_job_on_waypoints_is_stored_with_its_rows(client):
    response = client.post("/jobs", json=_waypoints_job(WAYPOINTS))
    assert response.status_code == 201, response.text
    job = response.json()
    assert job["spec"]["scenario"]["trajectory_params"] == {"waypoints": WAYPOINTS}
    assert job["warnings"] == []


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        (WAYPOINTS[:1], "must have 2 to 5,000 rows, got 1"),
        ([*WAYPOINTS[:2], WAYPOINTS[2][:6], *WAYPOINTS[3:]], "waypoint 3: must be 7 numbers"),
        ([*WAYPOINTS[:3], WAYPOINTS[2], *WAYPOINTS[4:]], "waypoint 4: times must increase strictly"),
        ([[0.1, *WAYPOINTS[0][1:]], *WAYPOINTS[1:]], "waypoint 1: the path starts at t = 0 s"),
        ([*WAYPOINTS[:-1], [2.0005, *WAYPOINTS[-1][1:]]], "the last waypoint's time (the path's length)"),
        ([[k * 1e-3, 0, 0, 0.85, 0, 0, 0] for k in range(5001)], "got 5,001"),
    ],
)
def test_bad_rows_in_a_job_are_a_422_naming_the_waypoint_and_nothing_is_stored(client, rows, message):
    response = client.post("/jobs", json=_waypoints_job(rows))
    assert response.status_code == 422, response.text
    (detail,) = response.json()["detail"]
    assert detail["loc"][:4] == ["body", "scenario", "trajectory_params", "waypoints"]
    assert message in detail["msg"], detail
    assert client.get("/jobs").json()["count"] == 0


def test_a_job_over_the_body_limit_is_a_413_and_nothing_is_stored(store_url):
    rows = [[k * 1e-3, 0.01 * k / 4000, 0, 0.85, 0, 0, 0] for k in range(4001)]
    with make_client(store_url, max_body_bytes=65_536) as client:
        response = client.post("/jobs", json=_waypoints_job(rows))
        assert response.status_code == 413
        assert "HEXAROT_MAX_BODY_BYTES" in response.json()["detail"]
        assert client.get("/jobs").json()["count"] == 0


def test_evaluate_runs_a_waypoints_scenario(client):
    gains = {"K_P": [1e5] * 6, "K_D": [1e3] * 6, "L_P": [3e5] * 6, "L_D": [1e3] * 6}
    body = {"scenario": {"trajectory": "waypoints", "trajectory_params": {"waypoints": WAYPOINTS}, "duration": 0.5}}
    response = client.post("/evaluate", json={**body, "gains": gains})
    assert response.status_code == 200, response.text
    assert not response.json()["diverged"]


def test_the_rest_of_the_scenario_is_checked_as_a_submission_checks_it(client):
    body = {"csv": GOOD, "scenario": {"robot": {"tau_max": 200.0, "wheels": 4}}}
    (detail,) = client.post("/paths/check", json=body).json()["detail"]
    assert detail["loc"][:3] == ["body", "scenario", "robot"] and "wheels" in str(detail)
