"""A pareto job's front: non-dominated, sorted by J, reproduced point by point, stored each
generation so that it can be read while the job runs."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.indicators.hv import HV

import workers
from tests.helpers.jobs import spec_dict
from workers.errors import JobNotFound, JobNotPareto
from workers.runtime import queue
from workers.runtime.worker import Worker
from workers.settings import Settings
from workers.store.models import JobRow
from workers.tuning.tuner import Tuner

PARETO = {**spec_dict(population=16, generations=5, duration=0.1, seed=8), "objective": {"kind": "pareto"}}


@pytest.fixture(scope="module")
def pareto_run():
    spec = workers.validate_spec(PARETO)
    tuner, history = Tuner(spec), []
    while not tuner.done:
        history.append(tuner.step())
    return spec, history, tuner.front(), tuner.result()


def test_the_front_is_non_dominated_and_sorted_by_cost(pareto_run):
    _, history, front, result = pareto_run
    points = np.array([(point.cost, point.effort) for point in front])
    assert len(front) >= 2 and np.all(np.diff(points[:, 0]) >= 0)
    for i, (cost, effort) in enumerate(points):
        others = np.delete(points, i, axis=0)
        dominated = np.any(np.all(others <= (cost, effort), axis=1) & np.any(others < (cost, effort), axis=1))
        assert not dominated, f"point {i} is dominated"
    last = history[-1]
    assert last.front_size == len(front) and last.best_cost == front[0].cost == result.cost
    assert last.best_effort == points[:, 1].min() and last.best_gains == front[0].gains
    assert result.objective_value == result.cost  # a pareto job's objective value is its J


def test_the_hypervolume_is_pymoos_against_the_fixed_reference_point(pareto_run):
    spec, history, front, _ = pareto_run
    reference = np.array(spec.objective.reference_point)
    points = np.array([(point.cost, point.effort) for point in front])
    assert history[-1].hypervolume == pytest.approx(HV(ref_point=reference)(points), rel=1e-12)
    volumes = [row.hypervolume for row in history]
    assert all(b >= a for a, b in zip(volumes, volumes[1:], strict=False))  # NSGA-II is elitist
    assert all(row.front_size is not None for row in history)


def test_every_point_of_the_front_is_reproduced_by_re_simulation(pareto_run):
    spec, _, front, _ = pareto_run
    gains = {name: np.array([point.gains[name] for point in front]) for name in spec.gain_names}
    for point, fresh in zip(front, workers.reevaluate(spec, gains), strict=True):
        assert (fresh.cost, fresh.effort, fresh.e_ms, fresh.saturation) == (
            point.cost,
            point.effort,
            point.e_ms,
            point.saturation,
        )
        assert fresh.torque_rms == point.torque_rms and fresh.torque_peak == point.torque_peak


def test_other_jobs_have_no_front_fields():
    history, _ = workers.run(workers.validate_spec(spec_dict(population=4, generations=2, duration=0.05)))
    assert all((row.front_size, row.hypervolume, row.best_effort) == (None, None, None) for row in history)


@pytest.mark.slow
def test_the_front_is_stored_each_generation_and_read_while_running(store, pareto_run):
    spec, _, final, _ = pareto_run
    job_id = workers.submit(spec, store=store)
    assert workers.front(job_id, store=store) == []  # before its first generation
    settings = Settings(database_url=store.url, lease_seconds=60, heartbeat_seconds=30)
    with store.write() as session:
        claim = queue.claim_next(session, owner="w", lease_seconds=60, max_attempts=3)
    tuner = Tuner(claim.spec)
    row = tuner.step()
    with store.write() as session:
        queue.record_generation(
            session, claim, row=row, state=tuner.checkpoint(), lease_seconds=60, front=tuner.front()
        )
    assert workers.front(job_id, store=store) == tuner.front()  # the front so far
    with store.write() as session:  # the worker dies; another claims the job once its lease expires
        session.execute(JobRow.__table__.update().values(lease_expires_at=claim.lease_expires_at.replace(year=2000)))
    assert Worker(store, settings=settings).run(once=True) == 1
    assert workers.get(job_id, store=store).status is workers.JobStatus.SUCCEEDED
    assert workers.front(job_id, store=store) == final


def test_only_a_pareto_job_has_a_front(store):
    job_id = workers.submit(spec_dict(population=4, generations=1, duration=0.05), store=store)
    with pytest.raises(JobNotPareto, match="eq12"):
        workers.front(job_id, store=store)
    with pytest.raises(JobNotFound):
        workers.front(job_id + 1, store=store)
