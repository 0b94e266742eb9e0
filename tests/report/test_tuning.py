"""`LocalTuning` runs each job as a worker would and returns the workers' records."""

from __future__ import annotations

import workers
from report import FinishedJob, LocalTuning

TINY = {"scenario": {"duration": 0.1}, "ga": {"population": 4, "generations": 2, "seed": 5}}


def test_local_tuning_returns_the_records_a_worker_stores():
    done = []
    [job] = LocalTuning().tune([TINY], on_done=done.append)
    assert isinstance(job, FinishedJob) and job.job_id is None and done == [0]
    spec = workers.validate_spec(TINY)
    history, result = workers.run(spec)
    assert (job.spec, job.result) == (spec, result)

    def timeless(rows):  # elapsed_s is the one field that differs between two runs
        return [row.model_copy(update={"elapsed_s": 0.0}) for row in rows]

    assert timeless(job.history) == timeless(history)
