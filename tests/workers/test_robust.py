"""The issue's robust, constrained job: RMS torque at most 400 N·m over ten noise seeds on the spiral.

Tuned on seeds 0…9 (the whole 2 s spiral, σ = 1e-3 rad), the job must end feasible, and its gains
must keep every joint's RMS torque under 400 N·m on each of those seeds and on the four validation
seeds it never saw (10…13). The unconstrained job's best needs about three times that torque.
"""

from __future__ import annotations

import numpy as np
import pytest

import sim
import workers
from tests.helpers.jobs import ENGINE
from workers.runtime.worker import Worker
from workers.settings import Settings
from workers.tuning.scenarios import build_scenarios, build_validation_scenarios
from workers.tuning.tuner import Tuner

ROBUST = {"robust": {"noise_seed_count": 10}, "scenario": {"engine": ENGINE}}
CONSTRAINED = {
    **ROBUST,
    "constraints": {"torque_rms_max": 400.0},
    "ga": {"population": 30, "generations": 8, "seed": 1},
}


@pytest.fixture(scope="module")
def constrained(tmp_path_factory):
    """The job run by a worker from a store, as the service runs it."""
    url = f"sqlite:///{tmp_path_factory.mktemp('robust') / 'jobs.db'}"
    store = workers.Store(url)
    workers.upgrade(store)
    job_id = workers.submit(CONSTRAINED, store=store)
    Worker(store, settings=Settings(database_url=url, lease_seconds=600, heartbeat_seconds=300)).run(once=True)
    job = workers.get(job_id, store=store)
    history = workers.history(job_id, store=store)
    store.dispose()
    return job, history


@pytest.mark.slow
def test_the_job_ends_feasible_under_400_n_m_on_its_ten_seeds_and_on_the_validation_seeds(constrained):
    job, history = constrained
    result = job.result
    assert job.status is workers.JobStatus.SUCCEEDED, job.error
    assert result.feasible and result.constraint_violation == {"torque_rms_max": 0.0}
    assert max(result.torque_rms) < 400.0 and len(result.scenario_costs) == 10
    assert job.spec.validation.noise_seeds == [10, 11, 12, 13]
    gains = {name: np.array(values) for name, values in result.gains.items()}
    scenarios = build_scenarios(job.spec) + build_validation_scenarios(job.spec)
    assert [s.seed for s in scenarios] == list(range(14))
    for scenario in scenarios:
        again = sim.evaluate(scenario, gains)
        assert not again.diverged[0] and again.torque_rms[0].max() < 400.0, scenario.seed
    assert result.validation.costs == [sim.evaluate(s, gains).cost[0] for s in scenarios[10:]]
    assert history[-1].validation_cost == result.validation.mean


@pytest.mark.slow
def test_the_aggregate_is_the_mean_over_the_ten_seeds(constrained):
    result = constrained[0].result
    assert result.cost == pytest.approx(np.mean(result.scenario_costs), rel=1e-15)


# a robust set on a plant with Coulomb friction and a lagging actuator, read through a coarse, late encoder
REALISTIC = {
    "robust": {"noise_seed_count": 2, "payload_scale": [1.0, 1.2], "viscous_friction": [0.0, 20.0]},
    "scenario": {
        "engine": ENGINE,
        "duration": 0.2,
        "encoder_resolution": 1e-3,
        "delay_samples": 2,
        "robot": {"coulomb": 60.0, "coulomb_velocity": 0.08, "actuator_time_constant": 0.002},
    },
    "ga": {"population": 6, "generations": 2, "seed": 5},
}


def test_a_robust_set_carries_the_actuator_and_sensor_into_every_scenario():
    spec = workers.validate_spec(REALISTIC)
    scenarios = build_scenarios(spec)
    assert len(scenarios) == 8
    for scenario in scenarios + build_validation_scenarios(spec):
        assert (scenario.encoder_resolution, scenario.delay_samples) == (1e-3, 2)
        robot = scenario.robot
        assert (robot.coulomb, robot.coulomb_velocity, robot.actuator_time_constant) == (60.0, 0.08, 0.002)
    plants = sorted({(s.robot.m_p, s.robot.b) for s in scenarios})
    assert plants == [(100.0, 0.0), (100.0, 20.0), (120.0, 0.0), (120.0, 20.0)]


def test_a_robust_job_with_the_actuator_and_sensor_reproduces_its_cost():
    spec = workers.validate_spec(REALISTIC)
    tuner = Tuner(spec)
    while not tuner.done:
        tuner.step()
    result = tuner.result()
    gains = {name: np.array(values) for name, values in result.gains.items()}
    [again] = workers.reevaluate(spec, gains)
    assert again.cost == result.cost and again.scenario_costs == result.scenario_costs  # bit for bit
    ideal = dict(REALISTIC, scenario={"engine": ENGINE, "duration": 0.2})
    [plain] = workers.reevaluate(workers.validate_spec(ideal), gains)
    assert plain.cost != result.cost  # the effects change the job's numbers
