"""The version-2 spec at submission: bad combinations named by field, the scenario sets, the seeds
and the reference point completed and stored."""

from __future__ import annotations

import numpy as np
import pytest

import sim
import workers
from tests.helpers.jobs import spec_dict
from workers.errors import InvalidSpec
from workers.spec.goals import default_validation_seeds
from workers.tuning import validation
from workers.tuning.scenarios import build_scenario, build_scenarios, build_validation_scenarios, hold_cost

SMALL = spec_dict(duration=0.1)


@pytest.mark.parametrize(
    ("extra", "field", "words"),
    [
        ({"objective": {"kind": "pareto"}, "algorithm": {"name": "ga"}}, "algorithm.name", "needs nsga2"),
        ({"algorithm": {"name": "nsga2"}}, "algorithm.name", "single-objective"),
        ({"objective": {"kind": "weighted"}}, "objective.torque_weight", "required"),
        ({"objective": {"torque_weight": 0.1}}, "objective.torque_weight", "only a weighted objective"),
        ({"objective": {"reference_point": [1, 1]}}, "objective.reference_point", "only a pareto objective"),
        ({"objective": {"kind": "sum"}}, "objective.kind", "eq12"),
        ({"constraints": {"torque_max": 300}}, "constraints.torque_max", "Extra inputs"),
        ({"constraints": {"torque_rms_max": -3}}, "constraints.torque_rms_max", "greater than 0"),
        ({"constraints": {"saturation_max": 1.5}}, "constraints.saturation_max", "less than or equal to 1"),
        ({"robust": {"noise_seeds": []}}, "robust.noise_seeds", "empty scenario set"),
        ({"robust": {"payload_scale": []}}, "robust.payload_scale", "empty scenario set"),
        ({"robust": {"viscous_friction": []}}, "robust.viscous_friction", "empty scenario set"),
        ({"robust": {"noise_seeds": [1, 1]}}, "robust.noise_seeds", "more than once"),
        ({"robust": {"noise_seeds": [1], "noise_seed_count": 2}}, "robust.noise_seed_count", "not both"),
        ({"robust": {"aggregate": "cvar"}}, "robust.cvar_alpha", "required"),
        ({"robust": {"cvar_alpha": 0.5}}, "robust.cvar_alpha", "only the cvar aggregate"),
        ({"robust": {"noise_seed_count": 20, "payload_scale": [1, 2, 3, 4, 5, 6]}}, "robust", "at most 100"),
        (
            {"robust": {"noise_seed_count": 3}, "validation": {"noise_seeds": [2, 7]}},
            "validation.noise_seeds",
            "2 tune",
        ),
        ({"validation": {"noise_seeds": [0]}}, "validation.noise_seeds", "disjoint"),
        ({"algorithm": {"name": "de", "CR": 1.5}}, "algorithm.CR", "less than or equal to 1"),
        ({"algorithm": {"name": "pso", "speed": 1}}, "algorithm.speed", "Extra inputs"),
        ({"algorithm": {"name": "simplex"}}, "algorithm.name", "does not match"),
        ({"algorithm": {"name": "de"}, "ga": {"crossover_prob": 0.5}}, "ga.crossover_prob", "the GA's own option"),
        (
            {"robust": {"noise_seed_count": 40}, "ga": {"population": 1000, "generations": 50}},
            "ga",
            "simulated samples",
        ),
    ],
)
@pytest.mark.slow
def test_bad_combinations_are_named_by_field_and_nothing_is_stored(sqlite_store, extra, field, words):
    with pytest.raises(InvalidSpec) as caught:
        workers.submit({**SMALL, **extra}, store=sqlite_store)
    errors = dict(caught.value.errors)
    assert field in errors and words in errors[field], errors
    assert workers.list_jobs(store=sqlite_store)[1] == 0


def test_default_validation_seeds_are_four_unused_ones_stored_with_the_spec():
    spec = workers.validate_spec({**SMALL, "robust": {"noise_seeds": [7, 3]}})
    assert spec.validation.noise_seeds == [8, 9, 10, 11]
    assert workers.validate_spec(spec).validation.noise_seeds == [8, 9, 10, 11]  # stored: not drawn again
    assert workers.validate_spec({**SMALL, "validation": {"noise_seeds": []}}).validation.noise_seeds == []
    assert default_validation_seeds((2**32 - 2, 0, 2)) == [1, 3, 4, 5]  # the smallest unused ones near the top
    counted = workers.validate_spec({**SMALL, "robust": {"noise_seed_count": 10}})
    assert counted.validation.noise_seeds == [10, 11, 12, 13]


def test_the_scenario_set_is_seeds_then_payloads_then_frictions_on_a_plant_the_feedforward_does_not_know():
    spec = workers.validate_spec(
        {**SMALL, "robust": {"noise_seeds": [3, 5], "payload_scale": [1.0, 1.5], "viscous_friction": [0.0, 20.0]}}
    )
    scenarios = build_scenarios(spec)
    nominal = sim.Robot.default()
    assert [(s.seed, s.robot.m_p / nominal.m_p, s.robot.b) for s in scenarios] == [
        (seed, payload, friction) for seed in (3, 5) for payload in (1.0, 1.5) for friction in (0.0, 20.0)
    ]
    heavy = scenarios[2]
    np.testing.assert_array_equal(heavy.robot.platform_inertia, 1.5 * nominal.platform_inertia)
    assert heavy.model_robot.m_p == nominal.m_p and heavy.model_robot.b == nominal.b  # the nominal model
    assert scenarios[0].model_robot is None  # the nominal plant is simulated as a version-1 job's
    assert [(s.seed, s.robot.m_p, s.model_robot) for s in build_validation_scenarios(spec)] == [
        (seed, nominal.m_p, None) for seed in (6, 7, 8, 9)
    ]


def test_a_pareto_job_gets_a_fixed_reference_point_at_submission():
    spec = workers.validate_spec({**SMALL, "objective": {"kind": "pareto"}})
    assert spec.algorithm.name == "nsga2"
    # J of holding the first pose, rounded up to six digits (its last bits move between machines); E of τ_max
    # on every sample
    hold = hold_cost(build_scenario(spec))
    assert spec.objective.reference_point == (float(f"{spec.objective.reference_point[0]:.6g}"), 1.0)
    assert hold <= spec.objective.reference_point[0] <= hold * (1 + 1e-5)
    given = workers.validate_spec({**SMALL, "objective": {"kind": "pareto", "reference_point": [0.5, 0.25]}})
    assert given.objective.reference_point == (0.5, 0.25)


def test_the_effort_needs_a_finite_scale():
    spec = validation.parse_spec
    unbounded = build_scenario(validation.parse_spec(SMALL)).replace(robot=sim.Robot.default().replace(tau_max=np.inf))
    weighted = spec({**SMALL, "objective": {"kind": "weighted", "torque_weight": 1.0}})
    with pytest.raises(InvalidSpec, match="objective.torque_ref"):
        validation._completed_objective(weighted, unbounded)
    pareto = spec({**SMALL, "objective": {"kind": "pareto", "torque_ref": 500.0}})
    with pytest.raises(InvalidSpec, match="objective.reference_point"):
        validation._completed_objective(pareto, unbounded)
    assert validation._completed_objective(spec(SMALL), unbounded) == spec(SMALL).objective  # J alone needs none
