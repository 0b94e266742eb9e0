"""`submit --wait` with its output on pipes, as in a CI log or `2>&1 | tee`: a process of its own
(a pipe buffers where CliRunner does not) talking to the fake service. Progress goes to stderr,
the outcome to stdout; on one pipe they come in the order they were made."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

SCRIPT = """
import json, sys
import httpx
from app.cli import options
from app.cli.client import Client
from tests.helpers.fake_service import FakeService, job_resource

spec, rows, result = json.load(open(sys.argv[1]))
fake = FakeService()
stream = fake._events

def events(job_id):  # the job runs while the client follows it
    fake.add(job_resource(job_id, spec, history=rows, result=result), rows)
    return stream(job_id)

fake._events = events
options.connect = lambda url, token: Client(
    url="http://fake", token=token, http=httpx.Client(transport=httpx.MockTransport(fake.handle), base_url="http://fake")
)
sys.argv = ["hexarot-tune", "submit", "--wait", *sys.argv[2:]]
import app.cli
app.cli.main()
"""


@pytest.fixture
def run_piped(tiny_run, tmp_path):
    data = tmp_path / "run.json"
    rows = [dict(tiny_run[1][-1], generation=g, elapsed_s=0.1 * g) for g in range(1, 21)]
    spec = dict(tiny_run[0], ga=dict(tiny_run[0]["ga"], generations=20))
    data.write_text(json.dumps([spec, rows, tiny_run[2]]))
    env = dict(os.environ, PYTHONPATH=str(REPO), COLUMNS="100")
    env.pop("HEXAROT_URL", None)

    def run(*args: str, stderr=subprocess.STDOUT) -> subprocess.CompletedProcess:
        command = [sys.executable, "-c", SCRIPT, str(data), *args]
        return subprocess.run(command, stdout=subprocess.PIPE, stderr=stderr, text=True, env=env, timeout=60)

    return run


def test_one_pipe_keeps_the_order_submitted_progress_outcome(run_piped):
    done = run_piped("--population", "4")
    assert done.returncode == 0, done.stdout
    lines = done.stdout.splitlines()
    assert lines[0].startswith("job 1 queued: model_based on the spiral")
    assert lines[1] == "job 1: running"
    assert [line.split(",")[0] for line in lines[2:22]] == [f"job 1: generation {g}/20" for g in range(1, 21)]
    assert lines[22].startswith("job 1 succeeded: best J ") and len(lines) == 23


def test_two_pipes_hold_the_progress_and_the_outcome_apart(run_piped):
    done = run_piped("--json", stderr=subprocess.PIPE)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["status"] == "succeeded"  # stdout is the JSON alone
    progress = done.stderr.splitlines()
    assert progress[0] == "job 1: running" and len(progress) == 21
    assert all(line.startswith("job 1: generation ") for line in progress[1:])
