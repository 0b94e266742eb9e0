"""Bad specs are rejected at submission with a message naming the field, and nothing is stored."""

from __future__ import annotations

import math

import pytest
from sqlalchemy import func, select

import workers
from workers.errors import InvalidSpec
from workers.store.models import JobRow
from workers.tuning.validation import MAX_SAMPLES, validate_spec

BAD_SPECS = [
    # bounds: lo >= hi, non-finite, outside the sane log10 range [-6, 12]
    pytest.param({"bounds": {"K_P": [5.8, 4.5]}}, "bounds.K_P", "lower bound must be below", id="lo>hi"),
    pytest.param({"bounds": {"K_D": [3.0, 3.0]}}, "bounds.K_D", "lower bound must be below", id="lo=hi"),
    pytest.param({"bounds": {"K_P": [math.nan, 5]}}, "bounds.K_P.0", "finite", id="nan"),
    pytest.param({"bounds": {"L_P": [5, math.inf]}}, "bounds.L_P.1", "finite", id="inf"),
    pytest.param({"bounds": {"L_D": [-7, 3]}}, "bounds.L_D.0", "-6", id="below-range"),
    pytest.param({"bounds": {"L_D": [2, 13]}}, "bounds.L_D.1", "12", id="above-range"),
    pytest.param({"bounds": {"K_P": [1, 2, 3]}}, "bounds.K_P", "", id="three-numbers"),
    # a gain the controller does not take
    pytest.param({"bounds": {"K_I": [0, 1]}}, "bounds.K_I", "not a gain of the model_based", id="unknown-gain"),
    pytest.param({"controller": "fic", "bounds": {"K_P": [0, 1]}}, "bounds.K_P", "S_e, S_d, S_u", id="fic-gain"),
    # a trajectory out of reach (the spiral's radius beyond the workspace) and other plant errors
    pytest.param(
        {"scenario": {"trajectory_params": {"radius": 0.3}}}, "scenario.trajectory", "out of reach", id="out-of-reach"
    ),
    pytest.param(
        {"scenario": {"trajectory": "sine", "trajectory_params": {"amplitude": [0, 0, 0.3, 0, 0, 0]}}},
        "scenario.trajectory",
        "leg",
        id="sine-out-of-reach",
    ),
    pytest.param(
        {"controller": "model_based", "scenario": {"model_robot": {"a_l": 0.5}}},
        "scenario.trajectory",
        "out of reach",
        id="model-robot-out-of-reach",
    ),
    pytest.param({"scenario": {"trajectory_params": {"radios": 0.1}}}, "scenario.trajectory_params.radios", "unknown"),
    pytest.param({"scenario": {"robot": {"mass": 3}}}, "scenario.robot.mass", "unknown robot field"),
    pytest.param({"scenario": {"robot": {"m_p": -1}}}, "scenario.robot.m_p", "must be in [0.001, "),
    pytest.param({"scenario": {"duration": 2.5}}, "scenario.duration", "exceeds"),
    pytest.param({"scenario": {"duration": 0.0005}}, "scenario.duration", "whole number of samples"),
    pytest.param({"scenario": {"trajectory_params": {"duration": 1e6}}}, "scenario.trajectory_params.duration", "60"),
    pytest.param(
        {"scenario": {"trajectory": "square", "trajectory_params": {"segment_time": 20.0}}},
        "scenario.trajectory_params.segment_time",
        "makes a path of 80 s; at most 60 s",
        id="square-too-long",
    ),
    pytest.param({"scenario": {"noise_std": -1e-3}}, "scenario.noise_std", ""),
    # the actuator's robot fields and the sensor's scenario fields
    pytest.param({"scenario": {"robot": {"coulomb": -1.0}}}, "scenario.robot.coulomb", "must be in [0.0, "),
    pytest.param(
        {"scenario": {"robot": {"coulomb": 200.0, "coulomb_velocity": 0.01}}},
        "scenario.robot.coulomb_velocity",
        "must be at least 0.04828 rad/s",
        id="coulomb-too-sharp-for-rk4",
    ),
    pytest.param(
        {"scenario": {"robot": {"actuator_time_constant": -0.001}}}, "scenario.robot.actuator_time_constant", ""
    ),
    pytest.param(
        {"scenario": {"robot": {"coulomb": 100.0}}, "robust": {"viscous_friction": [0.0, 4000.0]}},
        "robust.viscous_friction",
        "4000 N·m·s/rad: scenario.robot.coulomb_velocity: must be at least",
        id="friction-set-too-stiff-with-coulomb",
    ),
    pytest.param({"scenario": {"encoder_resolution": -1e-3}}, "scenario.encoder_resolution", "greater than"),
    pytest.param({"scenario": {"delay_samples": 2.5}}, "scenario.delay_samples", "valid integer"),
    pytest.param({"scenario": {"delay_samples": 5000}}, "scenario.delay_samples", "less than or equal to 1000"),
    # GA sizes out of range, alone or together
    pytest.param({"ga": {"population": 2}}, "ga.population", "greater than or equal to 4", id="population-small"),
    pytest.param({"ga": {"population": 5000}}, "ga.population", "less than or equal to 1000", id="population-big"),
    pytest.param({"ga": {"generations": 0}}, "ga.generations", "", id="generations-zero"),
    pytest.param({"ga": {"generations": 201}}, "ga.generations", "", id="generations-big"),
    pytest.param({"ga": {"crossover_prob": 1.5}}, "ga.crossover_prob", "", id="crossover"),
    pytest.param({"ga": {"seed": -1}}, "ga.seed", "", id="seed"),
    # numbers are strict: a boolean or a string is not read as a number
    pytest.param({"ga": {"crossover_prob": False}}, "ga.crossover_prob", "valid number", id="bool-float"),
    pytest.param({"ga": {"seed": True}}, "ga.seed", "valid integer", id="bool-int"),
    pytest.param({"scenario": {"noise_std": "0.001"}}, "scenario.noise_std", "valid number", id="string-float"),
    pytest.param({"bounds": {"K_P": [True, 5]}}, "bounds.K_P.0", "valid number", id="bool-bound"),
    pytest.param({"ga": {"population": 1000, "generations": 200}}, "ga", "simulated samples", id="budget"),
    pytest.param({"priority": 10**6}, "priority", ""),
]


@pytest.mark.parametrize(("data", "field", "message"), BAD_SPECS)
def test_bad_specs_are_rejected_naming_the_field(data, field, message):
    with pytest.raises(InvalidSpec) as caught:
        validate_spec(data)
    error = caught.value
    assert isinstance(error, ValueError) and isinstance(error, workers.WorkersError)
    fields = [f for f, _ in error.errors]
    assert field in fields, error.errors
    assert message in str(error)
    assert f"{field}:" in str(error)


@pytest.mark.parametrize(("data", "field", "message"), BAD_SPECS[::3])
def test_nothing_is_stored_on_rejection(sqlite_store, data, field, message):
    with pytest.raises(InvalidSpec):
        workers.submit(data, store=sqlite_store)
    with sqlite_store.read() as session:
        assert session.scalar(select(func.count()).select_from(JobRow)) == 0


def test_a_seed_is_drawn_at_submission_and_stored_before_hashing(sqlite_store):
    job_id = workers.submit({"scenario": {"duration": 0.1}}, store=sqlite_store)
    job = workers.get(job_id, store=sqlite_store)
    assert job.spec.ga.seed is not None
    assert job.spec_hash == workers.spec_hash(job.spec)
    # a given seed is kept
    assert validate_spec({"ga": {"seed": 42}}).ga.seed == 42


def test_the_default_job_is_within_the_budget():
    spec = validate_spec({})
    assert spec.ga.population * spec.ga.generations * 2000 * 25 == MAX_SAMPLES


@pytest.mark.parametrize("controller", ["pid", "fic", "observer_pd", "model_based"])
@pytest.mark.parametrize("trajectory", ["spiral", "sine", "square", "random"])
def test_every_default_path_and_controller_is_accepted(controller, trajectory):
    spec = validate_spec({"controller": controller, "scenario": {"trajectory": trajectory}})
    assert spec.controller == controller
