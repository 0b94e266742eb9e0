"""`hexarot-tune compare`: the paper's comparison, tuned in this process or on the service.

On the service every tuning job is submitted at once, so the jobs run side by side on as many
workers as there are; this client then waits for all of them and re-simulates their stored best
gains locally (`report.run_campaign`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from .client import Client, ClientError

__all__ = ["ServiceTuning"]

_FINISHED = {"succeeded", "failed", "cancelled"}


class ServiceTuning:
    """A `report.campaign.TuningBackend` that runs the jobs on a hexarot-tune service."""

    def __init__(self, client: Client, *, poll_seconds: float = 1.0, timeout_seconds: float = 6 * 3600.0):
        self.client = client
        self.poll_seconds = poll_seconds
        self.timeout_seconds = timeout_seconds

    def tune(self, specs: Sequence[dict], *, on_done: Callable[[int], None] | None = None) -> list[tuple]:
        """Submit every spec, wait until all are finished; (job id, spec, history, result) each, in order."""
        ids = [self.client.submit(spec)["id"] for spec in specs]
        pending = dict(enumerate(ids))
        finished: dict[int, dict] = {}
        deadline = time.monotonic() + self.timeout_seconds
        while pending:
            for index, job_id in list(pending.items()):
                job = self.client.job(job_id)
                if job["status"] in _FINISHED:
                    if job["status"] != "succeeded":
                        raise ClientError(f"job {job_id} {job['status']}: {job.get('error') or 'no result'}")
                    finished[index] = job
                    del pending[index]
                    if on_done is not None:
                        on_done(index)
            if pending:
                if time.monotonic() > deadline:
                    raise ClientError(f"jobs {sorted(pending.values())} did not finish in {self.timeout_seconds:g} s")
                time.sleep(self.poll_seconds)
        return [
            (job["id"], job["spec"], self.client.history(job["id"]), job["result"])
            for job in (finished[index] for index in range(len(specs)))
        ]


def run_compare(
    *,
    out,
    local: bool,
    sweep: bool,
    campaign=None,
    client: Client | None = None,
    command: str = "",
    log: Callable[[str], None] = print,
):
    """Run the campaign (in this process, or on the service through `client`) and write its report
    into `out`; returns the path of `report.md` and the tables it shows."""
    import report

    campaign = campaign or report.Campaign()
    if not local and client is None:
        raise ValueError("run_compare needs a client unless local")
    backend = report.LocalTuning() if local else ServiceTuning(client)
    result = report.run_campaign(campaign, backend=backend, sweep=sweep, log=log)
    path = report.write_report(result, out, command=command)
    log(f"report written to {path} ({result.wall_time_s:.1f} s)")
    return path, report.tables.tables(result)
