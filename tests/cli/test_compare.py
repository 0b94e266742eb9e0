"""`compare` on a service: `ServiceTuning` hands the campaign the workers' records, not JSON."""

from __future__ import annotations

from app.cli import options
from app.cli.compare import ServiceTuning
from report import FinishedJob
from workers.records import HistoryRow, TuningResult
from workers.spec import JobSpec

from .conftest import TINY_SPEC, job_resource


def test_service_tuning_returns_the_workers_records(fake, tiny_run):
    spec, history, result = tiny_run
    submit = fake.handle

    def handle(request):  # the job has run by the time the client first asks for it
        answer = submit(request)
        if request.method == "POST" and request.url.path == "/jobs":
            fake.add(job_resource(answer.json()["id"], spec, history=history, result=result), history)
        return answer

    fake.handle = handle
    done = []
    with options.connect("http://fake", None) as client:
        [job] = ServiceTuning(client, poll_seconds=0.0).tune([TINY_SPEC], on_done=done.append)
    assert isinstance(job, FinishedJob) and done == [0] and job.job_id == 1
    assert isinstance(job.spec, JobSpec) and job.spec.model_dump(mode="json") == spec
    assert all(isinstance(row, HistoryRow) for row in job.history)
    assert [row.model_dump(mode="json") for row in job.history] == history
    assert isinstance(job.result, TuningResult) and job.result.model_dump(mode="json") == result
