"""A job's warnings (`jobs.warnings`, revision 0005) on both backends: set at submission from the
path's inverse dynamics, appended by the worker's fenced writes, kept by the upgrade of an older store."""

from __future__ import annotations

import json
from datetime import UTC, datetime

import numpy as np
import pytest
from sqlalchemy import text

import sim
import workers
from sim.dynamics import inverse_dynamics
from tests.helpers.jobs import TINY, spec_dict
from workers.errors import LeaseLost
from workers.runtime import queue
from workers.spec.records import JobWarning
from workers.spec.states import JobStatus
from workers.store import migrate
from workers.store.database import Store
from workers.tuning.path_warnings import TORQUE_ABOVE_MAX

T0 = datetime(2026, 12, 16, 12, 0, 0, tzinfo=UTC)
LEASE = 30.0
SATURATION = JobWarning(code="saturation", message="joint 3 clipped on 12 % of the samples")


def _claim(store, *, now=T0):
    with store.write() as session:
        return queue.claim_next(session, owner="w1", lease_seconds=LEASE, max_attempts=3, now=now)


def _sine_peak() -> float:
    path = sim.make_trajectory("sine")
    return float(np.abs(inverse_dynamics(sim.Robot.default(), path.X, path.Xd, path.Xdd)).max())


def _low_tau_max_spec(tau_max: float) -> dict:
    spec = spec_dict(population=4, generations=2, duration=None)
    spec["scenario"] = {**spec["scenario"], "trajectory": "sine", "robot": {"tau_max": tau_max}}
    del spec["scenario"]["duration"]
    return spec


def test_a_job_within_tau_max_has_no_warnings(store):
    job = workers.get(workers.submit(TINY, store=store), store=store)
    assert job.warnings == ()


def test_a_path_needing_more_than_tau_max_is_stored_with_a_warning(store):
    peak = _sine_peak()
    job = workers.get(workers.submit(_low_tau_max_spec(0.8 * peak), store=store), store=store)
    assert job.status is JobStatus.QUEUED  # a warning, not a refusal
    (warning,) = job.warnings
    assert warning.code == TORQUE_ABOVE_MAX
    assert "the sine path" in warning.message and f"{peak:.4g} N·m" in warning.message
    assert f"tau_max = {0.8 * peak:.4g} N·m" in warning.message


def test_a_tau_max_just_above_the_peak_warns_of_nothing():
    _, warnings = workers.validate_submission(_low_tau_max_spec(1.001 * _sine_peak()))
    assert warnings == []


def test_finish_appends_to_the_submissions_warnings(store):
    job_id = workers.submit(_low_tau_max_spec(0.8 * _sine_peak()), store=store)
    claim = _claim(store)
    assert claim.job_id == job_id
    with store.write() as session:
        queue.finish(session, claim, status=JobStatus.CANCELLED, warnings=[SATURATION])
    codes = [warning.code for warning in workers.get(job_id, store=store).warnings]
    assert codes == [TORQUE_ABOVE_MAX, "saturation"]


def test_appending_warnings_is_fenced(store):
    job_id = workers.submit(TINY, store=store)
    claim = _claim(store)
    with store.write() as session:
        queue.append_warnings(session, claim, warnings=[SATURATION])
    assert workers.get(job_id, store=store).warnings == (SATURATION,)
    later = datetime(2026, 12, 16, 13, 0, 0, tzinfo=UTC)  # the lease expired: another worker takes the job
    assert _claim(store, now=later).attempt == claim.attempt + 1
    with pytest.raises(LeaseLost), store.write() as session:
        queue.append_warnings(session, claim, warnings=[SATURATION])
    with pytest.raises(LeaseLost), store.write() as session:
        queue.finish(session, claim, status=JobStatus.SUCCEEDED, warnings=[SATURATION])
    assert workers.get(job_id, store=store).warnings == (SATURATION,)


def test_a_store_at_0004_gains_empty_warnings_and_keeps_its_jobs(store_url):
    store = Store(store_url)
    migrate.upgrade(store, "0004")
    spec = workers.validate_spec(TINY).model_dump(mode="json")
    with store.write() as session:  # today's job as the 0004 schema holds it: no warnings column
        session.execute(
            text(
                "INSERT INTO jobs (id, spec, spec_hash, status, priority, attempts, releases, cancel_requested, "
                "created_at, store_faults, lost_leases) "
                "VALUES (1, :spec, :hash, 'queued', 0, 0, 0, false, '2026-12-16 12:00:00', 0, 0)"
            ),
            {"spec": json.dumps(spec), "hash": "x" * 64},
        )
    migrate.upgrade(store)
    job = workers.get(1, store=store)
    assert job.status is JobStatus.QUEUED and job.warnings == ()
    with store.write() as session:
        queue.append_warnings(session, _claim(store), warnings=[SATURATION])
    assert workers.get(1, store=store).warnings == (SATURATION,)
    migrate.downgrade(store, "0004")  # and back: the column goes, the job stays
    with store.read() as session:
        assert session.execute(text("SELECT count(*) FROM jobs")).scalar() == 1
    store.dispose()
