"""Who runs a campaign's tuning jobs: the `TuningBackend` contract, its typed answer `FinishedJob`,
and `LocalTuning`, which runs them in this process (the CLI adds one that runs them on the service)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any, Protocol

from workers.spec.jobspec import JobSpec
from workers.spec.records import HistoryRow, TuningResult
from workers.tuning.tuner import run as run_job
from workers.tuning.validation import validate_spec

__all__ = ["FinishedJob", "TuningBackend", "LocalTuning"]


@dataclasses.dataclass(frozen=True, kw_only=True)
class FinishedJob:
    """A tuning job that succeeded: its validated spec (with its seed), every generation's row and
    its result, as the workers record them; `job_id`: its id on a service (None in this process)."""

    job_id: int | None
    spec: JobSpec
    history: tuple[HistoryRow, ...]
    result: TuningResult


class TuningBackend(Protocol):
    """Runs tuning jobs: the specs (JSON fields) in, the finished jobs out, in the same order;
    `on_done(index)` is called as each one finishes."""

    def tune(
        self, specs: Sequence[dict[str, Any]], *, on_done: Callable[[int], None] | None = None
    ) -> list[FinishedJob]: ...


class LocalTuning:
    """Runs each job in this process, one after the other, exactly as a worker would."""

    def tune(
        self, specs: Sequence[dict[str, Any]], *, on_done: Callable[[int], None] | None = None
    ) -> list[FinishedJob]:
        finished = []
        for index, spec in enumerate(specs):
            checked = validate_spec(spec)
            history, result = run_job(checked)
            finished.append(FinishedJob(job_id=None, spec=checked, history=tuple(history), result=result))
            if on_done is not None:
                on_done(index)
        return finished
