"""`robust.paths`: several paths tuned together, aggregated like the other scenario axes (checked by
hand against runs of each path built apart), refused when their lengths differ, each entry's faults
named by its index; and the spec hash of a spec without paths unchanged."""

from __future__ import annotations

import numpy as np
import pytest

import sim
import workers
from tests.helpers.jobs import ENGINE
from tests.helpers.plant import STABLE, WAYPOINTS
from workers.errors import InvalidSpec
from workers.spec.jobspec import canonical_json
from workers.tuning.scenarios import build_scenarios, build_validation_scenarios
from workers.tuning.tuner import Tuner

SPIRAL = {"trajectory": "spiral", "trajectory_params": {"radius": 0.05}}
OWN = {"trajectory": "waypoints", "trajectory_params": {"waypoints": WAYPOINTS}}
GAINS = {name: [value] * 6 for name, value in STABLE["model_based"].items()}


def _spec(*, paths=(SPIRAL, OWN), duration=0.4, **robust) -> dict:
    return {
        "scenario": {"engine": ENGINE, "duration": duration},
        "robust": {"paths": list(paths), **robust},
        "ga": {"population": 4, "generations": 2, "seed": 3},
    }


def _by_hand(path: dict, *, seed: int = 0, duration: float = 0.4) -> sim.Result:
    """J of the stable gains on one path, built without the spec's code: the scenario as sim takes it."""
    scenario = sim.Scenario(
        controller="model_based", engine=ENGINE, duration=duration, seed=seed, noise_std=1e-3, **path
    )
    return sim.evaluate(scenario, {name: np.array(values) for name, values in GAINS.items()})


def _reevaluated(spec: dict):
    (figures,) = workers.reevaluate(workers.validate_spec(spec), GAINS)
    return figures


def test_the_cost_is_the_mean_over_the_paths_by_hand():
    spiral, own = _by_hand(SPIRAL), _by_hand(OWN)
    assert spiral.cost[0] != own.cost[0]  # two different paths, so the aggregate has something to do
    figures = _reevaluated(_spec())
    assert figures.scenario_costs == [spiral.cost[0], own.cost[0]]  # each bit for bit a run of its own
    assert figures.cost == pytest.approx((spiral.cost[0] + own.cost[0]) / 2, rel=1e-15)
    assert figures.e_ms == pytest.approx((spiral.e_ms[0] + own.e_ms[0]) / 2, rel=1e-15)
    np.testing.assert_array_equal(figures.torque_peak, np.maximum(spiral.torque_peak[0], own.torque_peak[0]))


def test_the_max_aggregate_and_the_order_paths_then_seeds():
    hand = [_by_hand(path, seed=seed).cost[0] for path in (SPIRAL, OWN) for seed in (4, 5)]
    figures = _reevaluated(_spec(noise_seeds=[4, 5], aggregate="max"))
    assert figures.scenario_costs == hand
    assert figures.cost == max(hand)


def test_the_cvar_aggregate_over_paths_and_payloads():
    spec = workers.validate_spec(_spec(payload_scale=[1.0, 1.3], aggregate="cvar", cvar_alpha=0.5))
    scenarios = build_scenarios(spec)
    assert [s.trajectory for s in scenarios] == ["spiral", "spiral", "waypoints", "waypoints"]
    assert [s.robot.m_p for s in scenarios] == [100.0, 130.0, 100.0, 130.0]
    (figures,) = workers.reevaluate(spec, GAINS)
    worst_two = sorted(figures.scenario_costs, reverse=True)[:2]
    assert figures.cost == pytest.approx(np.mean(worst_two), rel=1e-15)  # CVaR_0.5 of 4: the worst 2


def test_a_tuning_run_reports_each_path_and_validates_on_the_nominal_path():
    spec = workers.validate_spec(_spec())
    tuner = Tuner(spec)
    while not tuner.done:
        tuner.step()
    result = tuner.result()
    assert len(result.scenario_costs) == 2 and result.cost == pytest.approx(np.mean(result.scenario_costs))
    # the validation seeds run on the scenario's own path (the spiral by default), the nominal plant
    assert {s.trajectory for s in build_validation_scenarios(spec)} == {"spiral"}
    assert result.validation is not None and len(result.validation.costs) == 4


def test_paths_of_unequal_length_are_refused_naming_robust_paths(sqlite_store):
    short = {"trajectory": "waypoints", "trajectory_params": {"waypoints": WAYPOINTS, "duration": 1.0}}
    with pytest.raises(InvalidSpec) as caught:
        workers.submit(_spec(paths=(SPIRAL, short), duration=None), store=sqlite_store)
    ((field, message),) = caught.value.errors
    assert field == "robust.paths"
    assert "robust.paths.0 (spiral) has 2,000, robust.paths.1 (waypoints) 1,000" in message
    assert workers.list_jobs(store=sqlite_store) == ([], 0)
    # a scenario.duration within both makes them one length
    workers.submit(_spec(paths=(SPIRAL, short), duration=0.5), store=sqlite_store)


@pytest.mark.parametrize(
    ("path", "field", "words"),
    [
        (
            {"trajectory": "waypoints", "trajectory_params": {"waypoints": [WAYPOINTS[0], WAYPOINTS[0]]}},
            "robust.paths.1.trajectory_params.waypoints",
            "waypoint 2: times must increase strictly",
        ),
        ({"trajectory": "spiral", "trajectory_params": {"radius": 0.5}}, "robust.paths.1.trajectory", "out of reach"),
        ({"trajectory": "spiral", "trajectory_params": {"edge": 0.5}}, "robust.paths.1.trajectory_params.edge", ""),
        ({"trajectory": "circle"}, "robust.paths.1.trajectory", "Input should be"),
        ({"trajectory": "spiral", "trajectory_params": {"duration": 90}}, "robust.paths.1.trajectory_params", "60"),
    ],
)
def test_a_bad_path_of_the_set_is_named_by_its_index(sqlite_store, path, field, words):
    with pytest.raises(InvalidSpec) as caught:
        workers.submit(_spec(paths=(SPIRAL, path)), store=sqlite_store)
    assert any(f.startswith(field) and words in m for f, m in caught.value.errors), caught.value.errors
    assert workers.list_jobs(store=sqlite_store)[1] == 0


def test_a_waypoint_out_of_reach_in_the_set_names_the_waypoint():
    far = [list(row) for row in WAYPOINTS]
    far[2][3] = 1.5  # waypoint 3, at t = 0.8 s
    path = {"trajectory": "waypoints", "trajectory_params": {"waypoints": far}}
    with pytest.raises(InvalidSpec) as caught:
        workers.validate_spec(_spec(paths=(SPIRAL, path), duration=None))
    ((field, message),) = caught.value.errors
    assert field == "robust.paths.1.trajectory_params.waypoints"
    assert message.startswith("waypoint 3 out of reach at t = 0.8 s: leg")
    workers.validate_spec(_spec(paths=(SPIRAL, path), duration=0.4))  # a head that ends before it never goes there


def test_an_empty_set_of_paths_is_refused():
    with pytest.raises(InvalidSpec, match="robust.paths: must name at least one path"):
        workers.validate_spec(_spec(paths=()))


def test_the_paths_are_hashed_and_a_spec_without_them_hashes_as_before():
    with_paths = workers.validate_spec(_spec())
    assert '"paths":[{"trajectory":"spiral"' in canonical_json(with_paths)
    other = workers.validate_spec(_spec(paths=(SPIRAL, SPIRAL)))
    assert workers.spec_hash(other) != workers.spec_hash(with_paths)
    without = workers.validate_spec({"ga": {"seed": 3}, "scenario": {"engine": ENGINE}})
    assert '"paths"' not in canonical_json(without)


def test_a_path_of_the_set_beyond_tau_max_is_named_in_the_warning():
    spec = _spec(paths=(SPIRAL, {"trajectory": "sine"}), duration=None)
    spec["scenario"]["robot"] = {"tau_max": 1000.0}  # the sine needs about 1,400 N·m, the small spiral far less
    _, warnings = workers.validate_submission(spec)
    (warning,) = warnings
    assert warning.code == "torque_above_max"
    assert warning.message.startswith("the sine path of robust.paths.1 (robust scenario 2 of 2) needs")
