"""A finished job's result carries its gains' stability margins and gain drift, and a pareto job's
last front its points' margins (workers/tuning/margins.py, called by the tuner's result and front):
computed on the job's nominal scenario, stored as JSON, reproduced by `workers.reevaluate`, and a
result stored before them reads as null."""

from __future__ import annotations

import math
import multiprocessing

import numpy as np
import pytest
from sqlalchemy import update

import workers
from tests.helpers.jobs import TINY, spec_dict
from workers.runtime import queue
from workers.runtime.worker import Worker
from workers.settings import Settings
from workers.spec.margins import DRIFT_RUNS, LoopMargins
from workers.spec.states import JobStatus
from workers.store.models import JobRow
from workers.tuning import margins as tuning_margins
from workers.tuning.margins import loop_margins
from workers.tuning.scenarios import build_scenario

SPEC = spec_dict(population=12, generations=3, duration=1.0, seed=3)
PARETO = spec_dict(population=12, generations=3, duration=0.5, seed=5, objective={"kind": "pareto"})


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """SPEC run by an in-process worker on a SQLite store: the job as stored."""
    url = f"sqlite:///{tmp_path_factory.mktemp('margins') / 'jobs.db'}"
    store = workers.Store(url)
    workers.upgrade(store)
    job_id = workers.submit(SPEC, store=store)
    worker = Worker(store, settings=Settings(database_url=url, lease_seconds=3600, heartbeat_seconds=1800))
    worker.run_claim(worker.claim())
    job = workers.get(job_id, store=store)
    store.dispose()
    return job


def test_a_finished_job_has_sane_margins(finished):
    assert finished.status is JobStatus.SUCCEEDED
    result = finished.result
    margins = result.margins
    assert margins is not None and margins.stable and margins.method
    assert 0.0 < margins.spectral_radius_max < 1.0
    k_min, k_max = margins.gain_factor_range
    assert (k_min is None or k_min < 1.0) and (k_max is None or k_max > 1.0)
    assert margins.disk_margin > 0.0 and margins.disk_gain_margin_db > 0.0
    assert 0.0 < margins.disk_phase_margin_deg <= 90.0
    # the worst over joints and poses: the smallest loop-at-a-time margin, at one of the frozen poses
    assert [joint.joint for joint in margins.per_joint] == [1, 2, 3, 4, 5, 6]
    assert margins.disk_margin == pytest.approx(min(joint.disk_margin for joint in margins.per_joint), rel=1e-12)
    pose_step = workers.validate_spec(SPEC).margins.pose_step
    assert 0.0 <= margins.worst_time <= SPEC["scenario"]["duration"]
    assert margins.worst_time / pose_step == pytest.approx(round(margins.worst_time / pose_step), abs=1e-6)
    # all six loops varied at once tolerate no more than each one alone
    assert margins.multiloop_disk_margin <= margins.disk_margin * (1 + 1e-9)
    assert margins.delay_margin_samples >= 0


def test_a_finished_job_has_its_gain_drift(finished):
    result = finished.result
    drift = result.drift
    assert [run.k for run in drift.factors] == [0.5, 0.8, 1.25, 2.0]
    assert len(drift.factors) + 2 == DRIFT_RUNS
    assert drift.extra_delay.samples == 1
    # the nominal run is the result's own simulation: the same scenario and gains, bit for bit
    assert drift.nominal.J == result.cost and not drift.nominal.diverged
    assert drift.nominal.e_ms == result.e_ms
    for run in [*drift.factors, drift.extra_delay]:
        assert run.diverged or (math.isfinite(run.J) and run.e_ms is not None)


def test_the_stored_margins_are_reproduced(finished):
    spec = finished.spec
    again = workers.reevaluate(spec, finished.result.gains, margins=True, drift=True)[0]
    assert again.margins == finished.result.margins
    assert again.drift == finished.result.drift
    # without asking, nothing is computed
    plain = workers.reevaluate(spec, finished.result.gains)[0]
    assert plain.margins is None and plain.drift is None


def test_margins_are_batched_over_gain_sets():
    spec = workers.validate_spec(SPEC)
    scenario = build_scenario(spec)
    base = np.array([[10 ** ((lo + hi) / 2)] * 6 for lo, hi in spec.bounds.values()])  # (G, 6)
    sets = np.stack([base, base * 1.5, base * 0.7])
    together = loop_margins(spec, scenario, sets)
    alone = [loop_margins(spec, scenario, one)[0] for one in sets]
    assert together == alone
    assert all(isinstance(m, LoopMargins) for m in together)
    assert loop_margins(spec, scenario, sets[:0]) == []


def test_a_pareto_jobs_last_front_has_margins():
    spec = workers.validate_spec(PARETO)
    tuner = workers.Tuner(spec)
    while True:
        tuner.step()
        if tuner.done:
            break
        # what the generations before the last write: no margins, which cost the job's end only
        assert all(point.margins is None for point in tuner.front())
    last = tuner.front()
    assert last and all(point.margins is not None for point in last)
    gains = {name: [point.gains[name] for point in last] for name in spec.gain_names}
    again = workers.reevaluate(spec, gains, margins=True)
    assert [point.margins for point in last] == [figures.margins for figures in again]
    assert tuner.result().margins == last[0].margins  # the result is the front's point of lowest J


def test_a_pareto_jobs_result_and_front_compute_each_gain_sets_margins_once(monkeypatch):
    spec = workers.validate_spec(PARETO)
    computed = []
    real = tuning_margins.sim_margins.loop_margins

    def counted(robot, scenario, controller, gains, **keywords):
        found = real(robot, scenario, controller, gains, **keywords)
        computed.extend(np.stack([gains[name] for name in spec.gain_names], axis=1).tolist())
        return found

    # counted from the first step: the last one starts the best's margins in a thread of their own
    monkeypatch.setattr(tuning_margins.sim_margins, "loop_margins", counted)
    tuner = workers.Tuner(spec)
    while not tuner.done:
        tuner.step()
    result, front = tuner.result(), tuner.front()
    distinct = {tuple(map(tuple, (point.gains[name] for name in spec.gain_names))) for point in front}
    assert len(computed) == len(distinct)  # the result's gain set is the front's first point's
    assert result.margins == front[0].margins
    # and what they share is what each computed alone gives
    alone = loop_margins(spec, tuner.scenario, np.array([front[0].gains[name] for name in spec.gain_names]))
    assert alone[0] == result.margins


def test_a_result_stored_before_margins_reads_as_null(store):
    job_id = workers.submit(TINY, store=store)
    _, result = workers.run(workers.validate_spec(TINY))
    with store.write() as session:
        claim = queue.claim_next(session, owner="w", lease_seconds=60, max_attempts=3)
        queue.finish(session, claim, status=JobStatus.SUCCEEDED, result=result)
    old = result.model_dump(mode="json", exclude={"margins", "drift"})  # as a result was stored before
    with store.write() as session:
        session.execute(update(JobRow).where(JobRow.id == job_id).values(result=old))
    stored = workers.get(job_id, store=store).result
    assert stored.margins is None and stored.drift is None
    assert stored.cost == result.cost


# the numpy engine in both processes, as in the fork server: a process that has run the compiled kernel
# started OpenMP's threads, and numba ends a child forked from it
FORKED = {**TINY, "scenario": {**TINY.get("scenario", {}), "engine": "numpy"}}


def _job_in_child(queue):
    _, result = workers.run(workers.validate_spec(FORKED))
    queue.put(result.margins is not None)


def test_a_process_forked_after_a_job_ended_computes_its_own_jobs_margins():
    """A worker pool's fork server runs one generation of a job before it forks (`workers.runtime.preload`):
    the margins that generation started, in a thread of the fork server, must not leave a forked
    worker waiting for a thread it does not have."""
    tuner = workers.Tuner(workers.validate_spec(FORKED))
    while not tuner.done:
        tuner.step()  # the last step starts its best's margins beside it
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=_job_in_child, args=(queue,))
    child.start()
    child.join(timeout=120)
    assert child.exitcode == 0 and queue.get(timeout=5) is True
    assert tuner.result().margins is not None
