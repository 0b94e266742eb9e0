"""Follow a job to its end: a live progress bar of generations with the best cost and an ETA.

The job's server-sent events (`GET /jobs/{id}/events`: one per finished generation, then the
final state) drive the display; if the service does not offer the stream, or the stream breaks
while the service still answers (a proxy that cuts or buffers it), the job is polled instead
(`GET /jobs/{id}`), which only makes the display coarser. A stream that ends before the job does
is opened again with `Last-Event-ID`, the last generation shown, so the service sends only what
is new.

A service that stops answering (a restart: the workers, and so the job, go on without it) is
waited for (`outage.Outage`): one line says it is unreachable, attempts follow with a bounded
back-off for up to `retry_seconds` (HEXAROT_CLIENT_RETRY_SECONDS), and when it answers again the
job and its history are read again, each generation not shown yet is shown, and the stream
resumes after the last one shown: none is shown twice, none is left out. Past the limit the
follower ends with one line. The first request is not retried: a wrong --url or a service that
was never started fails at once.

On a terminal the display is a rich progress bar; elsewhere (a CI log, a pipe) it is one plain
line per generation. For a job with constraints, the best J says whether a point that meets them
exists yet (`best_text`).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

from workers.spec.states import JobStatus

from .client import Client
from .errors import ClientError, ServiceError, Unreachable
from .options import DEFAULT_RETRY_SECONDS
from .outage import Outage, retryable

__all__ = ["watch", "eta_text", "best_text", "finished", "RowEta"]


_FINISHED = frozenset(state for state in JobStatus if state.finished)

# what a service without the event stream (or a proxy in front of it) answers GET /jobs/{id}/events with
_NO_STREAM = frozenset({404, 405, 406, 501})


def finished(status: str) -> bool:
    """Whether nothing changes any more in a job of this state (a state this client does not know: no)."""
    return status in _FINISHED


def eta_text(seconds: float | None) -> str:
    """`12 s`, `3 min 20 s`, `1 h 05 min`, `< 1 s` for a moment, `0 s` for done, or `?` when unknown."""
    if seconds is None or seconds != seconds or seconds < 0:
        return "?"
    if 0 < seconds < 0.5:
        return "< 1 s"
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


class _Display:
    """Progress of one job: a rich bar on a terminal, else a line per new generation."""

    def __init__(self, console: Console, *, job_id: int, generations: int, constrained: bool = False):
        self.console = console
        self.job_id = job_id
        self.generations = generations
        self.constrained = constrained  # the job has constraints: say whether its best meets them
        self.generation = 0
        self.status = "queued"
        self.unreachable = False  # the service does not answer; the bar's description says so
        self._progress: Progress | None = None
        self._task = None

    def __enter__(self) -> _Display:
        if self.console.is_terminal:
            self._progress = Progress(
                SpinnerColumn(),
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("best J {task.fields[best]}"),
                TextColumn("ETA {task.fields[eta]}"),
                TimeElapsedColumn(),
                console=self.console,
                transient=False,
            )
            self._progress.start()
            self._task = self._progress.add_task(
                self._description(), total=self.generations, best="–", eta="?", start=True
            )
        return self

    def __exit__(self, *exc_info) -> None:
        if self._progress is not None:
            self._progress.stop()

    def _description(self) -> str:
        waiting = " (waiting for a worker)" if self.status == "queued" else ""
        away = " (service unreachable, retrying)" if self.unreachable else ""
        return f"job {self.job_id} {self.status}{waiting}{away}"

    def note(self, text: str) -> None:
        """A line for the person watching (above the bar on a terminal)."""
        self._line(text)

    def away(self, unreachable: bool) -> None:
        """Whether the service is unreachable now (shown in the bar's description)."""
        if unreachable != self.unreachable:
            self.unreachable = unreachable
            if self._progress is not None:
                self._progress.update(self._task, description=self._description())

    def state(self, status: str) -> None:
        if status == self.status:
            return
        self.status = status
        if self._progress is not None:
            self._progress.update(self._task, description=self._description())
        elif not finished(status):  # the caller reports the end, with the result or the error
            self._line(f"job {self.job_id}: {status}")

    def generation_done(
        self,
        *,
        generation: int,
        best_cost: float | None,
        eta: float | None,
        mean: float | None,
        feasible: bool | None = None,
    ):
        if generation <= self.generation:
            return  # a replayed or repeated generation
        self.generation = generation
        best = best_text(best_cost, feasible if self.constrained else None)
        if self._progress is not None:
            self._progress.update(self._task, completed=generation, best=best, eta=eta_text(eta))
            return
        mean_text = "" if mean is None else f", mean J {mean:.6g}"
        self._line(
            f"job {self.job_id}: generation {generation}/{self.generations}, best J {best}{mean_text}, "
            f"ETA {eta_text(eta)}"
        )

    def _line(self, text: str) -> None:
        # stdout first: where both streams go to one pipe or file, what was printed before the
        # progress (the submitted job) stays before it
        sys.stdout.flush()
        self.console.print(text, highlight=False)
        self.console.file.flush()


def best_text(best_cost: float | None, feasible: bool | None) -> str:
    """`0.00412`, `0.00412 (feasible)`, or `0.0037 (no feasible point yet)`: the best J so far and,
    for a job with constraints (`feasible` not None), whether a point meeting them exists yet (the
    best is the best feasible one once one does, else the least infeasible one)."""
    best = "–" if best_cost is None else f"{best_cost:.6g}"
    if feasible is None:
        return best
    return f"{best} ({'feasible' if feasible else 'no feasible point yet'})"


class RowEta:
    """ETA from the history rows' `elapsed_s`: the job's own compute time, summed over attempts,
    a truer rate than the wall clock here, which also counts the wait for a worker and replayed
    events.

    The first generation of an attempt also pays its start-up (loading the compiled kernel,
    building the scenarios), several times a later generation's time on a small job, so the rate
    is taken between the first row seen and the latest: the mean time of the generations after
    it. With one row only, the rate is its mean over the generations so far, or unknown (None)
    at generation 1, whose time is mostly start-up.
    """

    def __init__(self, generations: int):
        self.generations = generations
        self.first: tuple[int, float] | None = None  # (generation, elapsed_s) of the first row seen

    def __call__(self, row: Mapping[str, Any]) -> float | None:
        """[s] the time left after `row` (a history row or a generation event), or None if unknown."""
        generation, elapsed = row.get("generation"), row.get("elapsed_s")
        if not generation or elapsed is None:
            return None
        generation, elapsed = int(generation), float(elapsed)
        if generation >= self.generations:
            return 0.0
        if self.first is None or generation <= self.first[0] or elapsed < self.first[1]:
            self.first = (generation, elapsed)  # the first row, or a replay from an earlier one
            return None if generation == 1 else elapsed / generation * (self.generations - generation)
        g0, e0 = self.first
        return (elapsed - e0) / (generation - g0) * (self.generations - generation)


class _PollEta:
    """ETA from the wall clock between polls (job resources carry no compute time)."""

    def __init__(self):
        self.first: tuple[float, int] | None = None

    def __call__(self, generation: int, generations: int) -> float | None:
        if generation >= generations:
            return 0.0
        now = time.monotonic()
        if self.first is None or generation < self.first[1]:
            self.first = (now, generation)
            return None
        t0, g0 = self.first
        if generation == g0:
            return None
        return (now - t0) / (generation - g0) * (generations - generation)


def _show_job(display: _Display, job: Mapping[str, Any], eta: _PollEta) -> None:
    display.state(job["status"])
    progress = job.get("progress") or {}
    generation = progress.get("generation") or 0
    if generation:
        display.generation_done(
            generation=generation,
            best_cost=progress.get("best_cost"),
            eta=eta(generation, display.generations),
            mean=None,
            feasible=progress.get("feasible"),
        )


def _show_rows(display: _Display, rows: list[Mapping[str, Any]], eta: RowEta) -> None:
    """Show each history row (or generation event) after the last generation shown, in order."""
    for row in rows:
        if int(row["generation"]) > display.generation:
            display.generation_done(
                generation=int(row["generation"]),
                best_cost=row.get("best_cost"),
                eta=eta(row),
                mean=row.get("mean_cost"),
                feasible=row.get("feasible"),
            )


def _follow_events(client: Client, job_id: int, display: _Display, eta: RowEta) -> bool:
    """Show the job's events until its final state (True) or the end of the stream (False)."""
    for event in client.events(job_id, last_event_id=display.generation):
        data = event.data
        if not isinstance(data, Mapping):
            continue
        if "status" in data:  # a job state (the final one ends the stream)
            display.state(str(data["status"]))
            if finished(data["status"]):
                return True
            continue
        if event.event == "generation" or ("generation" in data and "best_cost" in data):
            display.state("running")
            _show_rows(display, [data], eta)
    return False


def _catch_up(client: Client, job_id: int, display: _Display, eta: RowEta, outage: Outage) -> dict:
    """After an outage: the job and its history read again and each generation not shown yet
    shown; returns the job resource. The job is read first: its rows are written before its final
    state, so a finished job read here has all of them in the history read after it."""
    job = client.job(job_id)
    rows = client.history(job_id)
    progress = job.get("progress") or {}
    outage.answered(f"{job['status']}, at generation {progress.get('generation') or 0} of {display.generations}")
    display.away(False)
    display.state(job["status"])
    _show_rows(display, rows, eta)
    return job


def watch(
    client: Client,
    job_id: int,
    *,
    console: Console,
    poll_seconds: float = 1.0,
    retry_seconds: float = DEFAULT_RETRY_SECONDS,
) -> dict:
    """Follow job `job_id` until it is finished and return its final resource.

    poll_seconds: [s] the wait between two reads of the job when it is polled, and before a
    stream is opened again. retry_seconds: [s] how long a service that stops answering is waited
    for (0: not at all). Raises `ClientError` for an unknown or deleted job, a service that
    cannot be reached at the first request, or one that stays unreachable past `retry_seconds`.
    """
    job = client.job(job_id)
    generations = int(job["spec"]["ga"]["generations"])
    constrained = any(value is not None for value in (job["spec"].get("constraints") or {}).values())
    poll_eta, row_eta = _PollEta(), RowEta(generations)
    with _Display(console, job_id=job_id, generations=generations, constrained=constrained) as display:
        outage = Outage(url=client.url, job_id=job_id, retry_seconds=retry_seconds, say=display.note)
        _show_job(display, job, poll_eta)
        offers_events = True
        use_events = not finished(job["status"])
        while not finished(job["status"]):
            try:
                if outage.ongoing:
                    job = _catch_up(client, job_id, display, row_eta, outage)
                    use_events = offers_events  # the service is back: its stream resumes after what was shown
                else:
                    if use_events:
                        try:
                            _follow_events(client, job_id, display, row_eta)
                        except ServiceError as exc:
                            if exc.status_code not in _NO_STREAM:
                                raise
                            offers_events = use_events = False  # no event stream here: poll
                        except Unreachable:
                            use_events = False  # the stream broke; reading the job says whether the service is gone
                    job = client.job(job_id)
            except ClientError as exc:
                if not retryable(exc):
                    raise
                outage.failed(exc)  # says so, waits; raises past the limit
                display.away(True)
                continue
            _show_job(display, job, poll_eta)
            if not finished(job["status"]):
                time.sleep(poll_seconds)  # also between reconnects, so a stream that ends at once cannot spin
    return job
