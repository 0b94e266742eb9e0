"""End to end: the service is SIGKILLed while a `watch` and a `submit --wait` follow a job, and
restarted on the same port a few seconds later, as a crash and its supervisor would. The worker
does not need the service, so the job goes on; both followers must ride out the gap and print the
final result with every generation exactly once (plain lines: their output is a file here, not a
terminal). With the service kept down past HEXAROT_CLIENT_RETRY_SECONDS, both end with one line.
"""

from __future__ import annotations

import json
import re
import subprocess
import time
from collections import Counter
from pathlib import Path

import pytest

from tests.helpers.processes import start_cli, stop_all
from tests.helpers.stack import Service, start_stack

# slow: the service killed and restarted under real processes
pytestmark = [pytest.mark.processes, pytest.mark.slow]

GENERATIONS = 150
# 20 individuals on 1 s of the spiral: about 0.1 s a generation here, so the job outlasts the gap
JOB = ["--population", "20", "--generations", str(GENERATIONS), "--duration", "1.0", "--seed", "17"]
RESTART_AFTER = 3.0  # [s] the service's absence before its restart, as in the issue
WAIT = 180.0  # [s] the longest this test waits for anything before it fails rather than hangs


@pytest.fixture
def stack(tmp_path):
    """A service and a worker of this test's own, on a fresh SQLite file: this test kills the service."""
    running = start_stack(tmp_path)
    yield running
    stop_all(running.processes)


def _text(path: Path) -> str:
    return path.read_text(errors="replace") if path.exists() else ""


def _wait_for(what: str, found):
    """Wait until `found()` is truthy (returned) or WAIT has passed (the test fails)."""
    deadline = time.monotonic() + WAIT
    while time.monotonic() < deadline:
        value = found()
        if value:
            return value
        time.sleep(0.05)
    pytest.fail(f"waited {WAIT:.0f} s for {what}")


def _generations(text: str, job_id: int) -> list[int]:
    return [int(g) for g in re.findall(rf"^job {job_id}: generation (\d+)/{GENERATIONS},", text, re.MULTILINE)]


def _follow(stack: Service, retry_seconds: float | None = None):
    """Start `submit --wait` and a `watch` of its job; (job id, {name: (process, log path)})."""
    env = dict(stack.env, HEXAROT_URL=stack.url)
    if retry_seconds is not None:
        env["HEXAROT_CLIENT_RETRY_SECONDS"] = str(retry_seconds)
    followers = {"submit": start_cli(stack.workdir, env, "submit", ["submit", *JOB, "--wait"])}
    stack.processes.append(followers["submit"])
    submitted = stack.workdir / "submit.log"
    queued = _wait_for("the submitted job", lambda: re.search(r"^job (\d+) queued", _text(submitted), re.MULTILINE))
    job_id = int(queued[1])
    followers["watch"] = start_cli(stack.workdir, env, "watch", ["watch", str(job_id)])
    stack.processes.append(followers["watch"])
    return job_id, {name: (process, stack.workdir / f"{name}.log") for name, (process, _) in followers.items()}


def _kill_service_at(stack: Service, job_id: int, followers: dict, generation: int) -> None:
    """SIGKILL the service once both followers have shown `generation`."""

    def both_there():
        return all(max(_generations(_text(log), job_id), default=0) >= generation for _, log in followers.values())

    _wait_for(f"both followers at generation {generation}", both_there)
    stack.kill_service()
    _wait_for(
        "both followers to notice",
        lambda: all("is unreachable" in _text(log) for _, log in followers.values()),
    )


def _exit_status(process: subprocess.Popen) -> int:
    try:
        return process.wait(timeout=WAIT)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{process.args} did not end within {WAIT:.0f} s")


def test_watch_and_submit_wait_ride_out_a_killed_and_restarted_service(stack):
    job_id, followers = _follow(stack)
    _kill_service_at(stack, job_id, followers, generation=5)
    time.sleep(RESTART_AFTER)
    stack.restart_service()
    for name, (process, log) in followers.items():
        assert _exit_status(process) == 0, f"{name}:\n{_text(log)}"
    job = json.loads(stack.cli("status", str(job_id), "--json").stdout)
    assert job["status"] == "succeeded" and job["progress"]["generation"] == GENERATIONS
    for name, (_, log) in followers.items():
        text = _text(log)
        assert "Traceback" not in text and "error:" not in text, f"{name}:\n{text}"
        shown = _generations(text, job_id)
        first = 1 if name == "submit" else shown[0]  # `watch` joined a running job
        assert shown == list(range(first, GENERATIONS + 1)), f"{name} showed {Counter(shown).most_common(3)}"
        assert text.count("is unreachable") == 1 and text.count("answers again") == 1, f"{name}:\n{text}"
        assert f"job {job_id} goes on in the workers; retrying for up to 60 s" in text
        last = text.strip().splitlines()[-1]
        assert last.startswith(f"job {job_id} succeeded: best J {job['result']['cost']:.10g},"), f"{name}: {last}"


def test_a_service_kept_down_past_the_limit_ends_both_followers_with_one_line(stack):
    job_id, followers = _follow(stack, retry_seconds=5)
    _kill_service_at(stack, job_id, followers, generation=3)
    shown = {}
    for name, (process, log) in followers.items():
        assert _exit_status(process) == 1, f"{name}:\n{_text(log)}"
        text = _text(log)
        lines = text.strip().splitlines()
        assert "Traceback" not in text and [line for line in lines if line.startswith("error")] == [lines[-1]], text
        assert re.fullmatch(
            rf"error: the service at {re.escape(stack.url)} has been unreachable for \d+\.\d s \(.+\), past the 5 s "
            rf"of HEXAROT_CLIENT_RETRY_SECONDS; job {job_id} goes on in the workers: `hexarot-tune watch {job_id}` "
            r"follows it again once the service is back",
            lines[-1],
        ), lines[-1]
        assert text.count("retrying for up to 5 s") == 1
        shown[name] = max(_generations(text, job_id))
    # and the job did go on in the workers: a service started again finds it further on
    stack.restart_service()
    assert stack.cli("health", "--wait", "60", timeout=90).returncode == 0
    job = json.loads(stack.cli("status", str(job_id), "--json").stdout)
    assert job["progress"]["generation"] > max(shown.values())
