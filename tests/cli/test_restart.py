"""`watch` and `submit --wait` ride out a restart of the service (fake here; real processes in
tests/e2e/test_restart_e2e.py): one line when it stops answering, one when it answers again,
every generation shown once, the job followed to its end; past HEXAROT_CLIENT_RETRY_SECONDS one
error line and exit 1. Only a failure to reach the service is retried, never a 4xx."""

from __future__ import annotations

import io
import json
import re

import httpx
import pytest
from rich.console import Console

from app.cli.client import Client, ClientError, Unreachable
from app.cli.outage import FIRST_DELAY, MAX_DELAY, Outage, retryable
from app.cli.watch import watch
from tests.helpers.fake_service import job_resource

GENERATIONS = 10


def _sse(rows: list[dict], final: dict | None = None) -> bytes:
    lines = []
    for row in rows:
        lines += ["event: generation", f"id: {row['generation']}", f"data: {json.dumps(row)}", ""]
    if final is not None:
        lines += ["event: final", f"data: {json.dumps(final)}", ""]
    return ("\n".join(lines) + "\n").encode()


class _CutStream(httpx.SyncByteStream):
    """An event stream whose connection drops after `sent`, as when the service is killed."""

    def __init__(self, sent: bytes):
        self.sent = sent

    def __iter__(self):
        yield self.sent
        raise httpx.RemoteProtocolError("peer closed connection without sending complete message body")


class Restarting:
    """Job 1 of `fake`, run by workers that go on while the service is killed and restarted.

    The first event stream sends generations up to `before` and drops (the service killed); the
    next `down` requests are refused (None: every one after), while the job runs on to
    generation `during`; then the service answers again, and its next stream sends what follows
    the client's Last-Event-ID, up to the job's end, and the final state. `streams` holds the
    Last-Event-ID of each stream opened, `refused` the number of requests refused.
    """

    def __init__(self, fake, spec, rows, result, *, before: int, during: int, down: int | None, deleted=False):
        self.fake, self.spec, self.rows, self.result = fake, spec, rows, result
        self.before, self.during, self.down, self.deleted = before, during, down, deleted
        self.serve = fake.handle
        fake.handle = self.handle  # the command's client is built later, on this method
        self.dead = False
        self.streams: list[int] = []
        self.refused = 0

    def publish(self, generation: int, status: str = "running") -> None:
        rows = self.rows[:generation]
        result = self.result if status == "succeeded" else None
        self.fake.add(job_resource(1, self.spec, status=status, history=rows, result=result), rows)

    def handle(self, request: httpx.Request) -> httpx.Response:
        if self.dead:
            if self.down is None or self.refused < self.down:
                self.refused += 1
                raise httpx.ConnectError("[Errno 111] Connection refused", request=request)
            self.dead = False
            if self.deleted:
                self.fake.jobs.pop(1)
        if request.url.path != "/jobs/1/events" or 1 not in self.fake.jobs:
            return self.serve(request)
        last = int(request.headers.get("Last-Event-ID", 0))
        self.streams.append(last)
        headers = {"Content-Type": "text/event-stream"}
        if len(self.streams) == 1:  # killed after `before`; the workers go on to `during`
            self.dead = True
            self.publish(self.during)
            return httpx.Response(200, stream=_CutStream(_sse(self.rows[last : self.before])), headers=headers)
        self.publish(len(self.rows), "succeeded")
        return httpx.Response(200, content=_sse(self.rows[last:], self.fake.jobs[1]), headers=headers)


@pytest.fixture
def job(tiny_run):
    """(spec, rows, result) of a job of GENERATIONS generations (the tiny run's last row repeated)."""
    spec, history, result = tiny_run
    spec = dict(spec, ga=dict(spec["ga"], generations=GENERATIONS))
    rows = [dict(history[-1], generation=g, elapsed_s=0.1 * g) for g in range(1, GENERATIONS + 1)]
    return spec, rows, result


def _generations(stderr: str) -> list[int]:
    return [int(line.split("generation ")[1].split("/")[0]) for line in stderr.splitlines() if ": generation " in line]


def _running(fake, job) -> Restarting:
    spec, rows, result = job
    restart = Restarting(fake, spec, rows, result, before=4, during=7, down=3)
    restart.publish(0)
    return restart


def test_watch_rides_out_a_restart_and_shows_every_generation_once(fake, run_cli, job):
    restart = _running(fake, job)
    watched = run_cli("watch", "1")
    assert watched.exit_code == 0, watched.output
    assert watched.stdout.startswith("job 1 succeeded: best J")
    assert _generations(watched.stderr) == list(range(1, GENERATIONS + 1))
    assert restart.refused == 3 and restart.streams == [0, 7]  # the stream resumed after what was shown
    lines = watched.stderr.splitlines()
    down = [line for line in lines if "unreachable" in line]
    assert down == [
        "the service at http://fake is unreachable ([Errno 111] Connection refused); job 1 goes on in the workers; "
        "retrying for up to 60 s"
    ]
    back = [line for line in lines if "answers again" in line]
    assert len(back) == 1 and back[0].endswith(": job 1 running, at generation 7 of 10")
    # in the order they happened: generation 4, the outage, the catch-up from the history
    assert lines[lines.index(down[0]) - 1].startswith("job 1: generation 4/10,")
    assert lines[lines.index(back[0]) + 1].startswith("job 1: generation 5/10,")


def test_submit_wait_rides_out_a_restart(fake, run_cli, job):
    spec, rows, result = job
    restart = Restarting(fake, spec, rows, result, before=3, during=9, down=2)
    done = run_cli("submit", "--generations", str(GENERATIONS), "--wait")
    assert done.exit_code == 0, done.output
    out = done.stdout.splitlines()
    assert out[0].startswith("job 1 queued:") and out[-1].startswith("job 1 succeeded: best J")
    assert _generations(done.stderr) == list(range(1, GENERATIONS + 1))
    assert restart.streams == [0, 9]
    assert sum("unreachable" in line for line in done.stderr.splitlines()) == 1
    assert sum("answers again" in line for line in done.stderr.splitlines()) == 1


@pytest.mark.parametrize("command", [["watch", "1"], ["submit", "--generations", str(GENERATIONS), "--wait"]])
def test_a_service_that_stays_away_ends_the_follower_with_one_line(fake, run_cli, job, command):
    spec, rows, result = job
    restart = Restarting(fake, spec, rows, result, before=4, during=6, down=None)
    if command[0] == "watch":
        restart.publish(0)
    done = run_cli(*command, env={"HEXAROT_CLIENT_RETRY_SECONDS": "0.8"})
    assert done.exit_code == 1
    assert "Traceback" not in done.output and restart.refused >= 2
    lines = done.stderr.strip().splitlines()
    assert [line for line in lines if line.startswith("error: ")] == [lines[-1]]
    assert re.match(r"error: the service at http://fake has been unreachable for 0\.\d s \(", lines[-1]), lines[-1]
    assert lines[-1].endswith(
        "past the 0.8 s of HEXAROT_CLIENT_RETRY_SECONDS; job 1 goes on in the workers: "
        "`hexarot-tune watch 1` follows it again once the service is back"
    )
    assert sum("retrying for up to 0.8 s" in line for line in lines) == 1
    assert _generations(done.stderr) == [1, 2, 3, 4]
    assert "succeeded" not in done.stdout


def test_retrying_off_ends_at_the_first_failure_with_its_own_message(fake, run_cli, job):
    restart = _running(fake, job)
    done = run_cli("watch", "1", "--retry-seconds", "0")
    assert done.exit_code == 1 and restart.refused == 1
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("error: cannot reach the hexarot-tune service at http://fake")
    assert "retrying" not in done.stderr


def test_a_job_deleted_while_the_service_was_away_is_not_retried(fake, run_cli, job):
    spec, rows, result = job
    restart = Restarting(fake, spec, rows, result, before=4, during=6, down=1, deleted=True)
    restart.publish(0)
    done = run_cli("watch", "1")
    assert done.exit_code == 1 and restart.refused == 1
    assert done.stderr.strip().splitlines()[-1] == "error: no job with id 1 (HTTP 404)"
    assert sum("unreachable" in line for line in done.stderr.splitlines()) == 1


def test_a_503_is_retried_a_4xx_is_not():
    def error(code):
        return _client_error(httpx.Response(code, json={"detail": "x"}))

    assert [retryable(error(code)) for code in (502, 503, 504)] == [True, True, True]
    assert [retryable(error(code)) for code in (400, 401, 404, 409, 422, 500)] == [False] * 6
    assert retryable(Unreachable("gone"))


def _client_error(response: httpx.Response) -> ClientError:
    transport = httpx.MockTransport(lambda request: response)
    client = Client(url="http://fake", http=httpx.Client(transport=transport, base_url="http://fake"))
    with pytest.raises(ClientError) as caught:
        client.job(1)
    return caught.value


def test_the_back_off_grows_to_its_bound_and_gives_up_at_the_limit():
    now = [0.0]
    waits, said = [], []

    def sleep(seconds):
        waits.append(seconds)
        now[0] += seconds

    outage = Outage(url="http://x", job_id=3, retry_seconds=30, say=said.append, clock=lambda: now[0], sleep=sleep)
    outage.jitter = lambda: 1.0  # the longest wait each time: 1.5 × the delay
    with pytest.raises(Unreachable) as caught:
        for _ in range(1000):
            outage.failed(Unreachable("refused", reason="connection refused"))
    assert waits[0] == pytest.approx(1.5 * FIRST_DELAY)
    assert all(b >= a for a, b in zip(waits, waits[1:-1], strict=False)) and max(waits) <= 1.5 * MAX_DELAY
    assert sum(waits) == pytest.approx(30.0)  # the last wait is cut at the limit
    assert len(said) == 1 and str(caught.value).startswith("the service at http://x has been unreachable for 30 s")
    outage.since = None  # a new spell: the back-off starts again, and so does its one line
    outage.jitter = lambda: 0.0
    waits.clear()
    outage.failed(Unreachable("refused"))
    assert waits == [pytest.approx(0.5 * FIRST_DELAY)] and len(said) == 2
    outage.answered("running, at generation 5 of 9")
    assert said[-1] == "the service at http://x answers again after 0.1 s: job 3 running, at generation 5 of 9"
    assert not outage.ongoing


def test_the_progress_bar_rides_out_a_restart_too(fake, job):
    restart = _running(fake, job)
    buffer = io.StringIO()
    console = Console(file=buffer, force_terminal=True, width=200, highlight=False, markup=False)
    assert console.is_terminal
    http = httpx.Client(transport=httpx.MockTransport(fake.handle), base_url="http://fake")
    with Client(url="http://fake", http=http) as client:
        final = watch(client, 1, console=console, poll_seconds=0.05, retry_seconds=10)
    assert final["status"] == "succeeded" and restart.streams == [0, 7]
    shown = buffer.getvalue()
    assert shown.count("goes on in the workers; retrying for up to 10 s") == 1
    assert shown.count("answers again after") == 1
    assert f"{GENERATIONS}/{GENERATIONS}" in shown
    assert "job 1: generation" not in shown  # a bar, not lines
