"""End to end on your own path: the shipped CSV checked and submitted with the CLI, tuned by a real
worker that is killed half way and replaced, the history equal bit for bit to an uninterrupted run
in this process, and `verify` reproducing the result's figures to 1e-9, by the service and locally.
"""

from __future__ import annotations

import json
import shutil
import time

import pytest

import workers
from tests.helpers.jobs import REPO
from tests.helpers.processes import kill, start_cli, stop_all
from tests.helpers.stack import start_stack

# slow: the service and workers as real processes
pytestmark = [pytest.mark.processes, pytest.mark.slow]

EXAMPLE = REPO / "examples" / "waypoints-loop.csv"
# long enough to be killed in its middle on the compiled engine: 30 generations of the 2 s path
JOB = ["--population", "20", "--generations", "30", "--seed", "7", "--noise-seed-count", "2"]


def _ok(done):
    assert done.returncode == 0, f"exit {done.returncode}\nstdout: {done.stdout}\nstderr: {done.stderr}"
    return done


def _job(stack, job_id: str) -> dict:
    return json.loads(_ok(stack.cli("status", job_id, "--json")).stdout)


def _wait(stack, job_id: str, done, *, what: str, timeout: float = 240.0) -> dict:
    """Poll the job until `done(job)`; a guard against a hang, not a timing assertion."""
    deadline = time.monotonic() + timeout
    while True:
        job = _job(stack, job_id)
        if done(job):
            return job
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout:g} s waiting for {what}: {job['status']}\n{stack.logs()}")
        time.sleep(0.2)


@pytest.fixture
def stack(tmp_path):
    running = start_stack(tmp_path)
    yield running
    stop_all(running.processes)


def test_a_waypoints_job_from_a_csv_survives_a_killed_worker_and_verifies(stack, tmp_path):
    path = tmp_path / EXAMPLE.name
    shutil.copy(EXAMPLE, path)
    checked = _ok(stack.cli("path", "check", str(path)))
    assert "in reach" in checked.stdout

    job_id = _ok(stack.cli("submit", "--path", str(path), *JOB, "-q")).stdout.strip()
    worker, _ = stack.processes[1]
    at_kill = _wait(stack, job_id, lambda job: job["progress"]["generation"] >= 3, what="three generations")
    kill(worker)
    assert at_kill["status"] == "running" and at_kill["progress"]["generation"] < 30
    stack.processes.append(start_cli(stack.workdir, stack.env, "worker-2", ["worker"]))  # resumes after the lease
    job = _wait(stack, job_id, lambda job: job["status"] not in ("queued", "running"), what="the resumed job")
    assert job["status"] == "succeeded", job.get("error")
    assert job["attempts"] == 2 and job["lost_leases"] == 1

    spec = job["spec"]
    assert spec["scenario"]["trajectory"] == "waypoints"
    assert spec["scenario"]["trajectory_params"]["waypoints"][2] == [0.8, 0.06, 0.06, 0.8, 0.03, 0.0, 0.1]
    # bit for bit the run of the stored spec without interruption, here on the same machine
    history, result = workers.run(workers.validate_spec(spec))
    rows = json.loads(_ok(stack.cli("history", job_id, "--json")).stdout)
    assert [{k: v for k, v in row.items() if k != "elapsed_s"} for row in rows] == [
        {k: v for k, v in row.model_dump(mode="json").items() if k != "elapsed_s"} for row in history
    ]
    assert job["result"] == result.model_dump(mode="json")
    assert len(job["result"]["scenario_costs"]) == 2

    for where in ([], ["--local"]):  # verify compares each figure to 1e-9
        verified = _ok(stack.cli("verify", job_id, *where)).stdout
        assert repr(job["result"]["cost"]) in verified and "figures reproduced" in verified
