"""The acceptance report of a job with margin constraints: its goals show each constraint as the lower
limit it is (≥, with its unit), and its verdicts hold one line per margin constraint that checks the
reported margin against the job's own limit, beside the job's feasibility, in the page and the PDF
(`app.acceptance.report`, which GET /jobs/{id}/report serves: tests/app/acceptance/test_report.py);
a limit the reported margin misses fails its line and the job's constraints line; the dashboard's
threshold lines default to the report's thresholds."""

from __future__ import annotations

import html
import re
from pathlib import Path

import pytest

import workers
from app import acceptance
from app.acceptance.verdicts import MARGIN_LIMITS
from tests.app.acceptance.test_report import _pdf_text
from tests.helpers.jobs import spec_dict
from tests.helpers.plant import stable_box
from tests.helpers.service import make_client, run_jobs
from workers.spec.names import MARGIN_CONSTRAINTS

LIMITS = {
    "met": {"disk_gain_margin_min_db": 3.0, "disk_phase_margin_min_deg": 20.0},
    "missed": {"disk_gain_margin_min_db": 40.0},
}


def _spec(limits: dict) -> dict:
    # held near gains whose linearised loop is stable, so that the result has margins to check
    box = stable_box("model_based")
    return spec_dict(
        population=8, generations=2, duration=1.0, seed=3, controller="model_based", bounds=box, constraints=limits
    )


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    url = f"sqlite:///{tmp_path_factory.mktemp('report-margin-constraint') / 'jobs.db'}"
    with make_client(url) as client:
        ids = {name: client.post("/jobs", json=_spec(limits)).json()["id"] for name, limits in LIMITS.items()}
        run_jobs(client)
        store = client.app.state.store
        out = {}
        for name, job_id in ids.items():
            job = workers.get(job_id, store=store)
            made = acceptance.report(job, workers.history(job_id, store=store), None)
            out[name] = (job, made, made.html, made.pdf())
        yield out


def test_the_report_knows_every_margin_constraint():
    assert set(MARGIN_LIMITS) == set(MARGIN_CONSTRAINTS)


@pytest.mark.parametrize("name", LIMITS)
def test_the_constraints_are_shown_as_lower_limits_and_each_has_its_verdict(reports, name):
    job, made, page, pdf = reports[name]
    result = job.result
    assert job.status.value == "succeeded" and result.margins is not None and result.margins.stable
    text = _pdf_text(pdf)
    for constraint, limit in LIMITS[name].items():
        field, what, unit = MARGIN_LIMITS[constraint]
        shown = f"{constraint} ≥ {limit:g}{unit}"
        assert html.escape(shown) in page and f"{constraint} ≤" not in page
        (line,) = [v for v in made.verdicts if v.check.startswith(f"job's margin constraint {constraint}")]
        reported = getattr(result.margins, field)
        assert line.required == f"≥ {limit:g}{unit}" and what in line.check
        assert line.passed == (reported is None or reported >= limit)
        assert html.escape(line.check) in page and html.escape(line.value) in page
        assert reported is None or f"{reported:.3f}" in line.value
        assert constraint.encode("latin-1") in text
    # the job's constraints line says what the result says
    (feasible,) = [v for v in made.verdicts if v.check == "job's constraints"]
    assert feasible.passed == result.feasible
    # a feasible result's reported margins meet its margin limits (the bound is conservative)
    if result.feasible:
        assert all(v.passed for v in made.verdicts if v.check.startswith("job's margin constraint"))


def test_a_missed_limit_fails_its_line_and_the_jobs_constraints(reports):
    job, made, _, _ = reports["missed"]
    (line,) = [v for v in made.verdicts if v.check.startswith("job's margin constraint")]
    assert line.passed is False and not job.result.feasible
    assert job.result.constraint_violation["disk_gain_margin_min_db"] > 0
    assert [v.passed for v in made.verdicts if v.check == "job's constraints"] == [False]


def test_the_dashboards_threshold_lines_default_to_the_reports_thresholds():
    """The margin plots draw the report's defaults for a job without margin limits: the same numbers."""
    source = (Path(__file__).resolve().parents[3] / "app/api/dashboard/static/js/views/margin_plots.js").read_text()
    found = re.search(
        r"REPORT_THRESHOLDS = \{ disk_gain_margin_min_db: ([\d.]+), disk_phase_margin_min_deg: ([\d.]+) \}", source
    )
    assert found, "margin_plots.js holds REPORT_THRESHOLDS"
    assert (float(found[1]), float(found[2])) == (acceptance.DEFAULT_MIN_GM_DB, acceptance.DEFAULT_MIN_PM_DEG)
