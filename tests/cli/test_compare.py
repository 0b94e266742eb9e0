"""`compare` on a service: `ServiceTuning` hands the campaign the workers' records, not JSON, and
the service re-simulates the tuned gains exactly as this process does."""

from __future__ import annotations

import dataclasses

import pytest
from fastapi.testclient import TestClient

import report
from app.api.main import create_app
from app.api.settings import ApiSettings
from app.cli import options
from app.cli.client import Client
from app.cli.compare import ServiceTuning
from app.cli.resimulate import Resimulator
from report import FinishedJob
from report.study.jobs import spec_key
from tests.helpers.fake_service import TINY_SPEC, job_resource
from workers.spec.jobspec import JobSpec
from workers.spec.records import HistoryRow, TuningResult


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


# the TestClient warns that it ignores per-request timeouts; the client sets them for a real network
@pytest.mark.filterwarnings("ignore:You should not use the .timeout. argument")
def test_the_services_re_simulations_equal_the_local_ones(tmp_path, monkeypatch):
    """`compare`'s evaluations go through the CLI's one re-simulation helper: by the service's
    POST /evaluate they give the same evaluations, series and tables as in this process (a
    variant with a friction, so the plant changes travel as robot overrides)."""
    variants = (report.VARIANTS[0], report.VARIANTS[-1])  # pid; the incremental FIC with b = 100 N·m·s/rad
    assert variants[1].friction
    campaign = report.Campaign(population=4, generations=1, duration=0.2, noise_seeds=1, variants=variants)
    tuned = report.LocalTuning().tune([campaign.job_spec(v) for v in variants])

    class Tuned:  # the same finished jobs for both runs: only the re-simulation differs
        def tune(self, specs, *, on_done=None):
            return tuned

    app = create_app(ApiSettings(database_url=f"sqlite:///{tmp_path / 'jobs.db'}"))
    with TestClient(app) as http:
        service = Resimulator(Client(url=str(http.base_url), http=http))
        on_service = report.run_campaign(campaign, backend=Tuned(), evaluator=service)
    local = report.run_campaign(campaign, backend=Tuned(), evaluator=Resimulator(local=True))
    assert [dataclasses.asdict(e) for e in on_service.evaluations] == [dataclasses.asdict(e) for e in local.evaluations]
    assert {e.plant_change for e in local.evaluations} == {0.0, *report.campaign.PLANT_CHANGES}
    for key, series in local.series.items():
        for name in ("X", "tau"):
            assert str(on_service.series[key][name].tolist()) == str(series[name].tolist()), (key, name)
    tables = [report.tables.to_markdown(t) for t in report.tables.tables(local)]
    assert [report.tables.to_markdown(t) for t in report.tables.tables(on_service)] == tables


def test_a_study_on_the_service_submits_each_spec_under_its_own_idempotency_key(fake, tiny_run):
    """`compare --full` on a service: run again after an interruption, it attaches to the jobs it
    had submitted instead of queueing them twice (the service answers a repeated key with its job)."""
    spec, history, result = tiny_run
    submit = fake.handle
    keys = []

    def handle(request):
        answer = submit(request)
        if request.method == "POST" and request.url.path == "/jobs":
            keys.append(request.headers.get("Idempotency-Key"))
            fake.add(job_resource(answer.json()["id"], spec, history=history, result=result), history)
        return answer

    fake.handle = handle
    with options.connect("http://fake", None) as client:
        ServiceTuning(client, poll_seconds=0.0, idempotent=True).tune([TINY_SPEC])
        ServiceTuning(client, poll_seconds=0.0).tune([TINY_SPEC])
    assert keys == [f"study-{spec_key(TINY_SPEC)}", None]
