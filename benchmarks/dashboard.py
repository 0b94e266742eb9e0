"""The dashboard in headless Chromium: how fast a job page with 200 generations renders, and that
the jobs table with 1,000 jobs in the store loads one page of them. Asserts nothing; prints.

Workload: `hexarot-tune serve` and one `hexarot-tune worker` on a fresh SQLite store (both started
here); a job of 200 generations (population 4, 0.05 s of the spiral: small, so it runs in
seconds); then, with the worker stopped, 1,000 more jobs submitted (queued). In Chromium (Debian's,
driven by Playwright): the job page opened afresh `--runs` times, timed from the navigation's start
(`performance.now()` in the page: the HTML, the scripts, the job and its history fetched, the
chart drawn) until its convergence chart holds all 200 generations and its figures are shown
(the tracking simulation that follows is not part of it). Then the jobs table: the time until
its first page shows, the rows drawn and the bytes of the jobs the page fetched against the
whole list's. The target of issue 12: the job page under 0.5 s; the table pages.

`--screenshots DIR` also takes the screenshots of docs/dashboard (jobs, an infeasible and a
saturated one among them, a job with its convergence, the submit form with a 422, compare, a
pareto job's front with its knee selected) before the 1,000 jobs.

Run: `python benchmarks/dashboard.py [--runs 5] [--screenshots docs/dashboard]` (about a minute).
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import httpx  # noqa: E402

from benchmarks._serving import free_port  # noqa: E402

CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
FAST_QUEUE = {"HEXAROT_POLL_SECONDS": "0.1", "HEXAROT_LEASE_SECONDS": "5", "HEXAROT_HEARTBEAT_SECONDS": "0.5"}


def _spawn(folder: Path, env: dict, *args: str) -> subprocess.Popen:
    log = open(folder / f"{args[0]}.log", "wb")  # noqa: SIM115 - the process holds it until it ends
    return subprocess.Popen(
        [sys.executable, "-m", "app.cli", *args],
        cwd=folder,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=log,
        stderr=subprocess.STDOUT,
    )


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        process.send_signal(signal.SIGTERM)
        try:
            process.wait(30)
        except subprocess.TimeoutExpired:
            process.kill()


def _wait(url: str, job_id: int, timeout: float = 300.0) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = httpx.get(f"{url}/jobs/{job_id}", timeout=10).json()
        if job["status"] in ("succeeded", "failed", "cancelled"):
            return job
        time.sleep(0.2)
    raise SystemExit(f"job {job_id} did not finish in {timeout} s")


def _submit(url: str, spec: dict) -> int:
    response = httpx.post(f"{url}/jobs", json=spec, timeout=30)
    response.raise_for_status()
    return response.json()["id"]


def screenshots(page, url: str, folder: Path) -> None:
    """The main pages, each at 1280 px wide, into `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    small = {"scenario": {"duration": 1.0}, "ga": {"population": 20, "generations": 30}}
    ids = [_submit(url, {**small, "controller": c}) for c in ("model_based", "pid", "observer_pd")]
    # a job whose best misses its constraint and one whose robot is too weak: the table's badges
    marked = [
        _submit(url, {**small, "constraints": {"torque_rms_max": 150.0}, "robust": {"noise_seed_count": 2}}),
        _submit(url, {**small, "scenario": {"duration": 1.0, "robot": {"tau_max": 400.0}}}),
    ]
    pareto = _submit(url, {**small, "objective": {"kind": "pareto"}, "ga": {"population": 20, "generations": 20}})
    for job_id in ids + marked + [pareto]:
        _wait(url, job_id)
    shot = lambda name: page.screenshot(path=str(folder / f"{name}.png"), full_page=True)  # noqa: E731
    page.goto(f"{url}/#/jobs")
    page.locator("table.jobs tbody tr").first.wait_for()
    shot("jobs")
    page.goto(f"{url}/#/jobs/{ids[0]}")
    page.wait_for_function("() => document.querySelector('#tracking-joints')?.dataset.points > 0")
    shot("job")
    page.goto(f"{url}/#/submit")
    page.fill("#field-ga-population", "2")
    page.fill("#field-scenario-duration", "0.5")
    page.click("#submit-button")
    page.locator('.field[data-field="ga.population"] .field-error').wait_for(state="visible")
    shot("submit-422")
    page.goto(f"{url}/#/compare?ids={ids[0]},{ids[1]},{marked[0]}")
    page.locator("#compare-table table").wait_for()
    shot("compare")
    page.goto(f"{url}/#/jobs/{pareto}")
    page.wait_for_function("() => document.querySelector('#front-chart, #job-front p:not(#front-loading)')")
    if page.locator("#front-chart").count():  # the knee is selected, its details beside the chart
        page.wait_for_function("() => document.querySelector('#front-tracking #tracking-joints')?.dataset.points > 0")
        page.locator("#job-front").screenshot(path=str(folder / "pareto-front.png"))
    else:
        print("no pareto front screenshot: this service has no GET /jobs/{id}/front")
    page.goto(f"{url}/#/workers")
    page.locator("table.workers tbody tr").first.wait_for()
    shot("workers")


def job_page_ms(page, url: str, job_id: int, generations: int) -> float:
    page.goto("about:blank")
    page.goto(f"{url}/#/jobs/{job_id}")
    page.wait_for_function(
        "n => document.querySelector('#convergence')?.dataset.points === String(n)"
        " && document.querySelector('#figures')",
        arg=generations,
        polling="raf",
    )
    return page.evaluate("performance.now()")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--jobs", type=int, default=1000)
    parser.add_argument("--screenshots", type=Path, default=None)
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    folder = Path(tempfile.mkdtemp(prefix="dashboard-bench-"))
    env = {k: v for k, v in os.environ.items() if not k.startswith("HEXAROT_")}
    env.update(FAST_QUEUE, HEXAROT_DATABASE_URL=f"sqlite:///{folder / 'jobs.db'}", PYTHONPATH=str(REPO))
    subprocess.run(
        [sys.executable, "-m", "app.cli", "db", "upgrade"], cwd=folder, env=env, check=True, capture_output=True
    )
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    serve = _spawn(folder, env, "serve", "--port", str(port))
    worker = _spawn(folder, env, "worker")
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                if httpx.get(f"{url}/healthz").status_code == 200:
                    break
            except httpx.HTTPError:
                time.sleep(0.1)
        long_job = _submit(url, {"scenario": {"duration": 0.05}, "ga": {"population": 4, "generations": 200}})
        _wait(url, long_job)
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            if args.screenshots:
                screenshots(page, url, args.screenshots)
            _stop(worker)
            history = httpx.get(f"{url}/jobs/{long_job}/history").content
            times = [job_page_ms(page, url, long_job, 200) for _ in range(args.runs)]
            print(
                f"job page, 200 generations ({len(history) / 1e3:.0f} kB of history): median "
                f"{statistics.median(times):.0f} ms, min {min(times):.0f} ms, max {max(times):.0f} ms "
                f"over {args.runs} loads (target < 500 ms)"
            )

            import workers
            from workers.store.database import Store

            store = Store(env["HEXAROT_DATABASE_URL"])
            start = time.monotonic()
            for _ in range(args.jobs):
                workers.submit({"scenario": {"duration": 0.05}, "ga": {"population": 4, "generations": 1}}, store=store)
            print(f"{args.jobs} jobs submitted in {time.monotonic() - start:.1f} s")
            fetched = []
            page.on("response", lambda r: fetched.append((r.url, len(r.body()))) if "/jobs?" in r.url else None)
            page.goto("about:blank")
            page.goto(f"{url}/#/jobs")
            page.locator("table.jobs tbody tr").first.wait_for()
            shown = page.evaluate("performance.now()")
            rows = page.locator("table.jobs tbody tr").count()
            total = httpx.get(f"{url}/jobs", params={"limit": 1}).json()["count"]
            whole = len(httpx.get(f"{url}/jobs", params={"limit": 500}).content) * total / 500
            print(
                f"jobs table with {total} jobs: {rows} rows shown in {shown:.0f} ms, "
                f"'{page.locator('#page-range').inner_text().strip()}'; fetched {fetched[0][1] / 1e3:.0f} kB "
                f"({fetched[0][0].split('?')[1]}) instead of about {whole / 1e6:.1f} MB for all"
            )
            browser.close()
    finally:
        _stop(worker)
        _stop(serve)


if __name__ == "__main__":
    main()
