"""Running the study's tuning jobs: side by side in worker processes (`ProcessTuning`) or on a
service (any `report.TuningBackend`), each finished job kept in a `JobCache` so that an
interrupted study, run again, tunes only what it had not finished (`tune_specs`).
"""

from __future__ import annotations

import concurrent.futures
import hashlib
import json
import multiprocessing
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from sim.path_length import path_length
from workers.spec.jobspec import JobSpec
from workers.spec.records import HistoryRow, TuningResult

from ..tuning import FinishedJob, TuningBackend
from .records import Job

__all__ = ["JobCache", "ProcessTuning", "spec_key", "tune_specs"]


def spec_key(spec: dict[str, Any]) -> str:
    """The hash of a spec as submitted (JSON fields), keying its finished job in the cache."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True, allow_nan=False).encode()).hexdigest()


class JobCache:
    """Finished jobs on disk, one JSON file per submitted spec (`spec_key`); None: kept in memory only."""

    def __init__(self, directory: str | os.PathLike | None):
        self.directory = None if directory is None else Path(directory)
        self._memory: dict[str, Job] = {}
        if self.directory is not None:
            self.directory.mkdir(parents=True, exist_ok=True)

    def get(self, spec: dict[str, Any]) -> Job | None:
        key = spec_key(spec)
        if key in self._memory:
            return self._memory[key]
        if self.directory is not None:
            path = self.directory / f"{key}.json"
            if path.exists():
                self._memory[key] = Job.from_json(json.loads(path.read_text()))
                return self._memory[key]
        return None

    def put(self, spec: dict[str, Any], job: Job) -> None:
        key = spec_key(spec)
        self._memory[key] = job
        if self.directory is not None:
            partial = self.directory / f"{key}.json.partial"
            partial.write_text(json.dumps(job.as_json()))
            partial.replace(self.directory / f"{key}.json")  # whole or absent, whenever it is interrupted


def _share_cores(threads: int) -> None:
    import numba

    # the kernel runs its lanes on numba's threads: a worker with all of them would contend with
    # the other workers (and pymoo's serial part of each generation would leave them idle)
    numba.set_num_threads(threads)


def _tune_in_worker(spec: dict[str, Any]) -> Job:
    from workers.tuning.tuner import run as run_job
    from workers.tuning.validation import validate_spec

    checked = validate_spec(spec)
    history, result = run_job(checked)
    return Job.of(FinishedJob(job_id=None, spec=checked, history=tuple(history), result=result))


def samples(spec: dict[str, Any]) -> float:
    """What a job costs, roughly: the seconds of path it simulates per individual (its path's
    length, or the spec's cut, times its noise seeds), the order in which `ProcessTuning` hands jobs over."""
    scenario = spec.get("scenario", {})
    length = path_length(scenario.get("trajectory", "spiral"), scenario.get("trajectory_params") or {}) or 1.0
    if scenario.get("duration") is not None:
        length = min(length, scenario["duration"])
    seeds = (spec.get("robust") or {}).get("noise_seeds") or [0]
    return length * len(seeds)


class ProcessTuning:
    """A `report.TuningBackend` that runs the jobs in `processes` worker processes of this machine
    (default: one per core), each exactly as a worker of the service would run it."""

    def __init__(self, processes: int | None = None):
        self.processes = processes or os.cpu_count() or 1

    def tune(
        self, specs: Sequence[dict[str, Any]], *, on_done: Callable[[int], None] | None = None
    ) -> list[FinishedJob]:
        def done(index: int, job: Job) -> None:
            if on_done is not None:
                on_done(index)

        return [_finished(job) for job in self.tune_stored(specs, on_job=done)]

    def tune_stored(
        self, specs: Sequence[dict[str, Any]], *, on_job: Callable[[int, Job], None] | None = None
    ) -> list[Job]:
        """The finished jobs as JSON fields, in order; `on_job(index, job)` as each one finishes."""
        if not specs:
            return []
        out: list[Job | None] = [None] * len(specs)
        # forkserver: workers forked from a clean server that has imported the tuner (a fork of
        # this process could inherit OpenMP's threads, which GNU OpenMP refuses)
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(["workers.tuning.tuner", "workers.tuning.validation"])
        workers = min(self.processes, len(specs))
        threads = max(1, (os.cpu_count() or 1) // workers)
        with concurrent.futures.ProcessPoolExecutor(
            workers, mp_context=context, initializer=_share_cores, initargs=(threads,)
        ) as pool:
            # longest first: a long job handed over last would leave the other processes idle at the end
            order = sorted(range(len(specs)), key=lambda i: -samples(specs[i]))
            futures = {pool.submit(_tune_in_worker, specs[i]): i for i in order}
            for future in concurrent.futures.as_completed(futures):
                index = futures[future]
                out[index] = future.result()
                if on_job is not None:
                    on_job(index, out[index])
        return [job for job in out if job is not None]


def _finished(job: Job) -> FinishedJob:
    return FinishedJob(
        job_id=job.job_id,
        spec=JobSpec.model_validate(job.spec),
        history=tuple(HistoryRow.model_validate(row) for row in job.history),
        result=TuningResult.model_validate(job.result),
    )


def tune_specs(
    specs: Sequence[dict[str, Any]],
    *,
    backend: TuningBackend | ProcessTuning,
    cache: JobCache,
    log: Callable[[str], None],
    what: str,
) -> list[Job]:
    """Every spec's finished job, in order: from the cache, or tuned by `backend` (all missing
    ones handed over at once, so they run side by side) and then cached as each one finishes."""
    jobs: list[Job | None] = [cache.get(spec) for spec in specs]
    missing = [i for i, job in enumerate(jobs) if job is None]
    if not missing:
        log(f"{what}: {len(specs)} jobs, all done before")
        return jobs  # type: ignore[return-value]
    log(f"{what}: tuning {len(missing)} jobs ({len(specs) - len(missing)} done before)")
    start = time.perf_counter()
    done = 0
    todo = [specs[i] for i in missing]

    def finished(index: int) -> None:
        nonlocal done
        done += 1
        elapsed = time.perf_counter() - start
        left = elapsed / done * (len(todo) - done)
        if done % max(1, len(todo) // 10) and done != len(todo):
            return  # about ten lines a part
        log(f"  {what}: {done}/{len(todo)} tuned, {elapsed:.0f} s, about {left:.0f} s left")

    if isinstance(backend, ProcessTuning):

        def keep(index: int, job: Job) -> None:
            cache.put(todo[index], job)  # at once: an interrupted phase keeps what it finished
            finished(index)

        tuned = backend.tune_stored(todo, on_job=keep)
    else:
        tuned = [Job.of(job) for job in backend.tune(todo, on_done=finished)]
    for index, job in zip(missing, tuned, strict=True):
        cache.put(specs[index], job)
        jobs[index] = job
    return jobs  # type: ignore[return-value]
