"""The dashboard's job page shows a result's stability margins and gain drift as plain tables, in
headless Chromium against a real service and worker: the summary (stable, the worst disk margin,
the loop-gain factor range), one row per joint with its margins, the drift's runs; a result stored
before margins says they were not computed; a pareto job's front point shows its margins. It plots
the margins' two curves (GET /jobs/{id}/margins/curves) with the thresholds' lines (the job's own
margin limits, or the report's defaults, 6 dB and 45°, as α and as dB) and opens the acceptance
report, with a token too (fetched with the header, opened as a blob).

Skipped, saying why, where Playwright or Chromium is missing.
"""

from __future__ import annotations

import json

import httpx
import pytest
from sqlalchemy import create_engine, update

from app.acceptance import DEFAULT_MIN_GM_DB, DEFAULT_MIN_PM_DEG, SECTION_TITLES
from sim.margins.disk import disk_gain_db
from tests.helpers.jobs import ENGINE
from tests.helpers.processes import free_port, start_cli, stop_all
from tests.helpers.stack import FAST_QUEUE_ENV as FAST_QUEUE
from tests.helpers.stack import finished_job, store_env, submit_job, wait_healthy
from workers.store.models import JobRow
from workers.tuning.margin_bound import least_alpha

from .chromium import BROWSER_TEST, fresh_page, page_problems

pytestmark = BROWSER_TEST

TOKEN = "margins-token-7"

THRESHOLDS_OF = """async (constraints) => {
  const base = document.querySelector('script[type="module"]').src;
  const module = await import(new URL("views/margin_plots.js", base).href);
  return module.thresholds(constraints);
}"""
"""The dashboard's threshold lines of a job's constraints, from the page's own module."""

SMALL = {"scenario": {"duration": 0.4, "engine": ENGINE}, "ga": {"population": 8, "generations": 3, "seed": 2}}


def _seeded(seed: int) -> dict:
    return {**SMALL, "ga": {**SMALL["ga"], "seed": seed}}


@pytest.fixture(scope="module")
def stack(tmp_path_factory):
    """The service and one worker on a fresh SQLite file, with finished jobs: {name: job resource}."""
    import sim.engines.compiled

    sim.engines.compiled.warm_up()  # the processes load the shared compile cache
    workdir = tmp_path_factory.mktemp("margins-dashboard")
    env = store_env(workdir, **FAST_QUEUE)
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    processes = [start_cli(workdir, env, "serve", ["serve", "--port", str(port)])]
    processes.append(start_cli(workdir, env, "worker", ["worker"]))
    token_port = free_port()
    token_url = f"http://127.0.0.1:{token_port}"
    token_env = {**env, "HEXAROT_API_TOKEN": TOKEN}
    processes.append(start_cli(workdir, token_env, "serve-token", ["serve", "--port", str(token_port)]))
    wait_healthy(url, processes, workdir)
    wait_healthy(token_url, processes, workdir)
    specs = {
        "plain": SMALL,
        # its best gains saturate the torque on a third of the samples, and their loop linearised
        # without the clip is unstable at some pose
        "unstable": _seeded(4),
        "old": _seeded(5),
        "pareto": {**SMALL, "objective": {"kind": "pareto"}},
    }
    ids = {name: submit_job(url, spec) for name, spec in specs.items()}
    jobs = {name: finished_job(url, job_id) for name, job_id in ids.items()}
    assert all(job["status"] == "succeeded" for job in jobs.values())
    assert jobs["plain"]["result"]["margins"]["stable"] and not jobs["unstable"]["result"]["margins"]["stable"]
    # the "old" job's result as a result was stored before margins: without them
    old = {k: v for k, v in jobs["old"]["result"].items() if k not in ("margins", "drift")}
    engine = create_engine(env["HEXAROT_DATABASE_URL"])
    with engine.begin() as connection:
        connection.execute(update(JobRow).where(JobRow.id == ids["old"]).values(result=old))
    engine.dispose()
    yield {"url": url, "token_url": token_url, "jobs": jobs, "workdir": workdir}
    stop_all(processes)


@pytest.fixture
def page(browser):
    with fresh_page(browser, viewport={"width": 1280, "height": 2400}) as tab:
        yield tab


def _number(text: str) -> float:
    return float(text.strip().lstrip("±").rstrip("°").removesuffix(" dB").replace(",", ""))


def test_the_job_page_shows_the_margins_and_the_drift(stack, page):
    job = stack["jobs"]["plain"]
    margins, drift = job["result"]["margins"], job["result"]["drift"]
    page.goto(f"{stack['url']}/#/jobs/{job['id']}")
    block = page.locator("#job-result .margins-block")
    block.locator(".margins-joints").wait_for()
    summary = block.locator(".margins-summary").inner_text()
    assert "largest spectral radius" in summary and "< 1 at every pose" in summary
    disk = block.locator(".margins-disk").inner_text()
    assert _number(disk.split(" ")[0]) == pytest.approx(margins["disk_margin"], rel=1e-3)
    k_min, k_max = margins["gain_factor_range"]
    shown = block.locator(".margins-range").inner_text()  # "stable over [k_min, k_max]"
    low, high = (_number(part) for part in shown.removeprefix("stable over [").removesuffix("]").split(", "))
    assert low == pytest.approx(k_min, rel=1e-3) and high == pytest.approx(k_max, rel=1e-3)

    rows = block.locator(".margins-joints tbody tr")
    assert rows.count() == 6
    for i, joint in enumerate(margins["per_joint"]):
        cells = rows.nth(i).locator("td").all_inner_texts()
        assert cells[0] == str(joint["joint"]) == str(i + 1)
        disk = ("disk_margin", "disk_gain_margin_db", "disk_phase_margin_deg")
        for cell, field in zip(cells[1:4], disk, strict=True):
            assert _number(cell) == pytest.approx(joint[field], rel=5e-3)  # three digits
        for cell, field in zip(cells[4:], ("gain_margin_db", "phase_margin_deg"), strict=True):
            assert cell == "—" if joint[field] is None else _number(cell) == pytest.approx(joint[field], rel=1e-3)

    runs = block.locator(".drift-table tbody tr")
    labels = [runs.nth(i).locator("td").first.inner_text() for i in range(runs.count())]
    assert labels == ["nominal (k = 1)", "k = 0.5", "k = 0.8", "k = 1.25", "k = 2", "+1 sample(s) of delay"]
    nominal = runs.nth(0).locator("td").all_inner_texts()
    assert _number(nominal[1]) == pytest.approx(drift["nominal"]["J"], rel=1e-3) and nominal[3] == "no"
    page.screenshot(path=str(stack["workdir"] / "job-margins.png"), full_page=True)


def test_an_unstable_linearised_loop_shows_no_margins(stack, page):
    job = stack["jobs"]["unstable"]
    page.goto(f"{stack['url']}/#/jobs/{job['id']}")
    block = page.locator("#job-result .margins-block")
    block.locator(".margins-unstable").wait_for()
    radius = job["result"]["margins"]["spectral_radius_max"]
    text = block.locator(".margins-unstable").inner_text()
    assert "unstable" in text and f"{radius:.4g}" in text
    assert block.locator(".margins-joints").count() == 0
    assert block.locator(".drift-table tbody tr").count() == 6  # the drift is the nonlinear plant's, shown still


def test_a_result_stored_before_margins_says_so(stack, page):
    job = stack["jobs"]["old"]
    page.goto(f"{stack['url']}/#/jobs/{job['id']}")
    page.locator("#job-result .margins-none").wait_for()
    assert page.locator("#job-result .margins-joints").count() == 0
    assert "Not computed" in page.locator("#job-result .margins-block").inner_text()


def test_a_front_points_details_show_its_margins(stack, page):
    job = stack["jobs"]["pareto"]
    page.goto(f"{stack['url']}/#/jobs/{job['id']}")
    details = page.locator("#job-front .margins-block")
    details.first.locator(".margins-joints").wait_for()
    assert details.first.locator(".margins-joints tbody tr").count() == 6
    assert details.first.locator(".drift-table").count() == 0  # a front point has no drift


def test_the_job_page_plots_the_margins_curves(stack, page):
    job = stack["jobs"]["plain"]
    curves = httpx.get(f"{stack['url']}/jobs/{job['id']}/margins/curves", timeout=120).json()
    assert curves["stable"] and curves["curves"] is not None
    c = curves["curves"]
    page.goto(f"{stack['url']}/#/jobs/{job['id']}")
    frequency = page.locator("#job-margin-plots #margin-frequency")
    frequency.locator("canvas").wait_for()
    path = page.locator("#job-margin-plots #margin-path")
    path.locator("canvas").wait_for()
    # every grid frequency and every frozen pose drawn
    assert frequency.get_attribute("data-points") == str(len(c["frequency_hz"]))
    assert path.get_attribute("data-points") == str(len(c["times"]))
    legend = frequency.locator(".u-legend").inner_text()
    assert "all six loops (μ bound)" in legend and "joint 6 alone" in legend
    assert ("python-control (AB13MD)" in legend) == (c["control_alpha"] is not None)
    title = frequency.locator(".u-title").inner_text()
    assert f"t = {curves['worst_time']:.3g} s" in title or f"t = {curves['worst_time']} s" in title
    assert "joint 1" in path.locator(".u-legend").inner_text()
    # the report's default thresholds (the job asks for no margin), as α and as the disk gain margin
    gm = least_alpha("disk_gain_margin_min_db", DEFAULT_MIN_GM_DB)
    pm = least_alpha("disk_phase_margin_min_deg", DEFAULT_MIN_PM_DEG)
    assert json.loads(frequency.get_attribute("data-thresholds")) == pytest.approx([gm, pm], rel=1e-12)
    assert json.loads(path.get_attribute("data-thresholds")) == pytest.approx(
        [DEFAULT_MIN_GM_DB, float(disk_gain_db(pm))]
    )
    assert f"{DEFAULT_MIN_GM_DB:g} dB gain margin (the report's default, α {gm:.3f})" in legend
    assert f"{DEFAULT_MIN_PM_DEG:g}° phase margin (the report's default, α {pm:.3f}" in legend
    assert f"{DEFAULT_MIN_PM_DEG:g}° phase margin" in path.locator(".u-legend").inner_text()
    # a job's own margin limits replace the defaults: only the limits it sets are drawn
    own = page.evaluate(THRESHOLDS_OF, {"disk_gain_margin_min_db": 3.0, "disk_phase_margin_min_deg": None})
    assert [line["alpha"] for line in own] == pytest.approx([least_alpha("disk_gain_margin_min_db", 3.0)], rel=1e-12)
    assert own[0]["label"].startswith("3 dB gain margin (the job's limit")
    own = page.evaluate(THRESHOLDS_OF, {"disk_phase_margin_min_deg": 30.0})
    assert [line["db"] for line in own] == pytest.approx(
        [float(disk_gain_db(least_alpha("disk_phase_margin_min_deg", 30.0)))]
    )
    page.locator("#job-margin-plots").scroll_into_view_if_needed()
    page.locator("#job-margin-plots").screenshot(path=str(stack["workdir"] / "job-margin-plots.png"))


def test_an_unstable_loop_has_no_plots_but_says_why(stack, page):
    job = stack["jobs"]["unstable"]
    page.goto(f"{stack['url']}/#/jobs/{job['id']}")
    note = page.locator("#job-margin-plots .margin-plots-none")
    note.wait_for()
    assert "unstable" in note.inner_text()
    assert page.locator("#job-margin-plots canvas").count() == 0


def test_the_report_opens_with_a_token_set(stack, page):
    url, job = stack["token_url"], stack["jobs"]["plain"]
    sent = []
    page.on("request", lambda r: sent.append((r.url, r.headers.get("authorization"))))
    page.goto(f"{url}/#/jobs/{job['id']}")
    page.locator("#token-form").wait_for(state="visible")
    page.fill("#token-input", TOKEN)
    page.click("#token-form button[type=submit]")
    page.locator("#job-report").wait_for()
    watched = []  # the new tab's problems, collected from its first event (a policy violation at load)
    page.context.on("page", lambda tab: watched.append(page_problems(tab)))
    with page.context.expect_page(timeout=120_000) as opened:
        page.click("#job-report")
    report = opened.value
    report.wait_for_load_state()
    assert report.url.startswith("blob:")
    report.locator("section h2").first.wait_for()
    titles = report.eval_on_selector_all("section h2", "els => els.map(e => e.textContent)")
    assert titles == list(SECTION_TITLES)
    assert f"job {job['id']}" in report.title()
    assert report.locator('img[data-figure="margin_frequency"]').count() == 1
    assert report.eval_on_selector_all("img", "els => els.every(e => e.complete && e.naturalWidth > 0)")
    asked = [(a, auth) for a, auth in sent if a.endswith(f"/jobs/{job['id']}/report")]
    assert asked and all(auth == f"Bearer {TOKEN}" for _, auth in asked)
    assert all(TOKEN not in address for address, _ in sent)
    report.screenshot(path=str(stack["workdir"] / "report-tab.png"))
    report.close()
    assert watched == [[]]
