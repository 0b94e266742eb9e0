"""`submit --path FILE.csv` and `path check FILE.csv` against the real service in this process: a good
file becomes the job's waypoints (in SI, from mm and deg too, or from a spec file), every bad file
answers one line naming its line and nothing is stored, and `path check` reports and draws."""

from __future__ import annotations

import json
import math

import pytest
from fastapi.testclient import TestClient

from app.api.main import create_app
from app.api.settings import ApiSettings
from app.cli import options
from app.cli.client import Client
from tests.helpers.plant import WAYPOINTS

# the TestClient warns that it ignores per-request timeouts; the client sets them for a real network
pytestmark = pytest.mark.filterwarnings("ignore:You should not use the .timeout. argument")

HEADER = "t,x,y,z,roll,pitch,yaw"
GOOD = HEADER + "\n" + "\n".join(",".join(repr(v) for v in row) for row in WAYPOINTS) + "\n"
SMALL_JOB = ("--population", "4", "--generations", "1", "--seed", "1")


def _csv(*lines: str) -> str:
    return "\n".join(lines) + "\n"


ROW = "0.4,0.06,0.0,0.82,0.0,0.0,0.05"
BAD_FILES = {
    "a missing column": (
        _csv("t,x,y,z,roll,pitch", "0,0,0,0.85,0,0"),
        "line 1: the header must be",
        "missing column yaw",
    ),
    "an extra column": (_csv(HEADER + ",w", "0,0,0,0.85,0,0,0,1"), "line 1:", "extra column 'w'"),
    "no header": (_csv("0,0,0,0.85,0,0,0", ROW), "line 1:", "no header"),
    "a short line": (_csv(HEADER, "0,0,0,0.85,0,0,0", "0.4,0.06,0.0,0.82,0.0,0.0"), "line 3:", "6 values"),
    "a long line": (_csv(HEADER, "0,0,0,0.85,0,0,0", ROW + ",1"), "line 3:", "8 values"),
    "a non-number": (
        _csv(HEADER, "0,0,0,0.85,0,0,0", "0.4,0.06,zero,0.82,0,0,0.05", "2,0,0,0.85,0,0,0"),
        "line 3:",
        "y 'zero' is not a number",
    ),
    "a non-finite number": (_csv(HEADER, "0,0,0,0.85,0,0,0", "0.4,0.06,0,nan,0,0,0"), "line 3:", "not a finite number"),
    "times not increasing": (
        _csv(HEADER, "0,0,0,0.85,0,0,0", ROW, "0.4,0,0,0.85,0,0,0"),
        "line 4:",
        "does not come after line 3",
    ),
    "a first time not 0": (_csv(HEADER, "0.1,0,0,0.85,0,0,0", "1,0,0,0.85,0,0,0"), "line 2:", "must be 0 s"),
    "a last time off the grid": (
        _csv(HEADER, "0,0,0,0.85,0,0,0", "1.0005,0,0,0.85,0,0,0"),
        "line 3:",
        "whole number of samples",
    ),
    "too many rows": (
        HEADER + "\n" + "".join(f"{k * 1e-3!r},0,0,0.85,0,0,0\n" for k in range(5001)),
        "line 5002:",
        "more than 5,000 waypoints",
    ),
    "one row": (_csv(HEADER, "0,0,0,0.85,0,0,0"), "1 waypoint", "at least 2"),
    "an empty file": ("", "the file is empty", HEADER),
}


@pytest.fixture
def service(monkeypatch, tmp_path):
    """The app on a fresh SQLite store (a body limit of 64 kB); the CLI talks to it. Yields its client."""
    url = f"sqlite:///{tmp_path / 'jobs.db'}"
    with TestClient(create_app(ApiSettings(database_url=url, max_body_bytes=65_536))) as http:
        monkeypatch.setattr(
            options, "connect", lambda _url, token: Client(url=str(http.base_url), token=token, http=http)
        )
        monkeypatch.setattr(Client, "close", lambda self: None)  # the fixture closes the TestClient
        yield http


def _jobs(http) -> int:
    return http.get("/jobs").json()["count"]


def test_a_path_file_becomes_the_jobs_waypoints(service, run_cli, tmp_path):
    path = tmp_path / "loop.csv"
    path.write_text(GOOD)
    done = run_cli("submit", "--path", str(path), *SMALL_JOB, "--json")
    assert done.exit_code == 0, done.output
    job = json.loads(done.stdout)
    assert job["spec"]["scenario"]["trajectory"] == "waypoints"
    assert job["spec"]["scenario"]["trajectory_params"] == {"waypoints": WAYPOINTS}
    assert job["warnings"] == [] and _jobs(service) == 1


def test_millimetres_and_degrees_are_converted_and_a_duration_takes_the_head(service, run_cli, tmp_path):
    path = tmp_path / "loop-mm.csv"
    rows = [
        [t, 1e3 * x, 1e3 * y, 1e3 * z, math.degrees(r), math.degrees(p), math.degrees(w)]
        for t, x, y, z, r, p, w in WAYPOINTS
    ]
    path.write_text(HEADER + "\n" + "\n".join(",".join(repr(v) for v in row) for row in rows) + "\n")
    done = run_cli(
        "submit", "--path", str(path), "--path-units", "mm,deg", "--param", "duration=1.5", *SMALL_JOB, "--json"
    )
    assert done.exit_code == 0, done.output
    params = json.loads(done.stdout)["spec"]["scenario"]["trajectory_params"]
    assert params["duration"] == 1.5
    for got, want in zip(params["waypoints"], WAYPOINTS, strict=True):
        assert got == pytest.approx(want, rel=1e-15, abs=1e-18)


def test_a_spec_file_may_hold_the_rows(service, run_cli, tmp_path):
    rows = ",\n".join(f"  [{', '.join(repr(v) for v in row)}]" for row in WAYPOINTS)
    spec = tmp_path / "job.toml"
    spec.write_text(f'[scenario]\ntrajectory = "waypoints"\n[scenario.trajectory_params]\nwaypoints = [\n{rows}\n]\n')
    done = run_cli("submit", "--spec", str(spec), *SMALL_JOB, "--json")
    assert done.exit_code == 0, done.output
    assert json.loads(done.stdout)["spec"]["scenario"]["trajectory_params"]["waypoints"] == WAYPOINTS


def test_the_torque_warning_is_printed_and_stored(service, run_cli, tmp_path):
    path = tmp_path / "loop.csv"
    path.write_text(GOOD)
    robot = tmp_path / "weak.toml"
    robot.write_text("tau_max = 200.0\n")  # the loop needs about 300 N·m
    done = run_cli("submit", "--path", str(path), "--robot", str(robot), *SMALL_JOB, "--json")
    assert done.exit_code == 0, done.output
    (warning,) = json.loads(done.stdout)["warnings"]
    assert warning["code"] == "torque_above_max" and "above tau_max = 200 N·m" in warning["message"]


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_a_bad_path_file_names_its_line_and_nothing_is_stored(service, run_cli, tmp_path, case):
    text, where, what = BAD_FILES[case]
    path = tmp_path / "bad.csv"
    path.write_text(text)
    done = run_cli("submit", "--path", str(path), *SMALL_JOB)
    assert done.exit_code == 1
    (line,) = done.stderr.strip().splitlines()  # one line, no traceback
    assert line.startswith(f"error: the path file {path}: ") and where in line and what in line, line
    assert _jobs(service) == 0
    checked = run_cli("path", "check", str(path))
    assert checked.exit_code == 1 and where in checked.stderr and what in checked.stderr


def test_a_waypoint_out_of_reach_is_the_services_422_naming_it(service, run_cli, tmp_path):
    rows = [list(row) for row in WAYPOINTS]
    rows[2][3] = 1.5  # waypoint 3, t = 0.8 s, 65 cm above home
    path = tmp_path / "far.csv"
    path.write_text(HEADER + "\n" + "\n".join(",".join(repr(v) for v in row) for row in rows) + "\n")
    done = run_cli("submit", "--path", str(path), *SMALL_JOB)
    assert done.exit_code == 1
    assert "scenario.trajectory_params.waypoints: waypoint 3 out of reach at t = 0.8 s: leg" in done.stderr
    assert _jobs(service) == 0


def test_a_file_over_the_body_limit_is_named_and_nothing_is_stored(service, run_cli, tmp_path):
    # 2,000 waypoints of full-precision floats: about 250 kB of JSON, over the service's 64 kB
    lines = [
        f"{k * 1e-3!r},{0.01 * math.sin(k / 300)!r},{0.01 * math.cos(k / 300) - 0.01!r},0.85,0,0,0" for k in range(2001)
    ]
    path = tmp_path / "long.csv"
    path.write_text(_csv(HEADER, *lines))
    done = run_cli("submit", "--path", str(path), *SMALL_JOB)
    assert done.exit_code == 1
    (line,) = done.stderr.strip().splitlines()
    assert f"the path file {path} (2,001 waypoints) makes the spec too large" in line
    assert "HEXAROT_MAX_BODY_BYTES" in line and "65536" in line
    assert _jobs(service) == 0


def test_path_check_reports_and_draws(run_cli, tmp_path):
    path = tmp_path / "loop.csv"
    path.write_text(GOOD)
    plot = tmp_path / "loop.png"
    done = run_cli("path", "check", str(path), "--plot", str(plot))
    assert done.exit_code == 0, done.output
    lines = done.stdout.splitlines()
    assert lines[0] == f"{path}: 6 waypoints, 2 s (2,000 samples of 1 ms)"
    assert lines[1].startswith("peak speed 0.266 m/s")
    assert "peak torque 300.9 N·m at joint 5" in lines[2] and "tau_max 2000 N·m" in lines[2]
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = json.loads(run_cli("path", "check", str(path), "--json").stdout)
    assert report["ok"] and report["samples"] == 2000 and len(report["preview"]["t"]) <= 1001


def test_path_check_refuses_what_a_submission_would(run_cli, tmp_path):
    rows = [list(row) for row in WAYPOINTS]
    rows[2][3] = 1.5
    path = tmp_path / "far.csv"
    path.write_text(HEADER + "\n" + "\n".join(",".join(repr(v) for v in row) for row in rows) + "\n")
    plot = tmp_path / "far.png"
    done = run_cli("path", "check", str(path), "--plot", str(plot))
    assert done.exit_code == 1
    assert "refused: scenario.trajectory_params.waypoints: waypoint 3 out of reach at t = 0.8 s" in done.stdout
    assert plot.exists()  # drawn anyway: the picture shows where the path leaves the workspace
    weak = tmp_path / "weak.toml"
    weak.write_text("tau_max = 200.0\n")
    path.write_text(GOOD)
    warned = run_cli("path", "check", str(path), "--robot", str(weak))
    assert warned.exit_code == 0 and "warning (torque_above_max): the waypoints path needs 300.9 N·m" in warned.stdout
