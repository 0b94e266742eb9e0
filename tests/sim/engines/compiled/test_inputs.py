"""The kernel's inputs laid out once per set of scenarios (`sim.engines.compiled._inputs`)."""

import numpy as np

import sim
from sim.engines import compiled


def test_a_calls_scenarios_are_laid_out_once_and_kept_apart_from_others():
    one, other = sim.Scenario(duration=0.05), sim.Scenario(duration=0.05, seed=7)
    first = compiled._inputs([one.prepared], "model_based")
    again = compiled._inputs([one.prepared], "model_based")
    assert all(a is b for a, b in zip(first, again, strict=True))  # the generations' calls reuse it
    theirs = compiled._inputs([one.prepared, other.prepared], "model_based")
    assert theirs[1].shape[0] == 2
    np.testing.assert_array_equal(theirs[1][0], first[1][0])
    np.testing.assert_array_equal(theirs[1][1], compiled._tracks([other.prepared], "model_based")[0])
    # the same scenario for another controller is another entry
    assert compiled._inputs([one.prepared], "pid")[1] is not first[1]


def test_kept_inputs_are_bounded_and_a_freed_scenarios_id_cannot_reuse_them():
    for seed in range(compiled.KEPT_INPUTS + 3):
        compiled._inputs([sim.Scenario(duration=0.02, seed=seed).prepared], "pid")
    assert len(compiled._KEPT_INPUTS) == compiled.KEPT_INPUTS
    # each entry holds the scenarios it was laid out from: their ids stay theirs while it lives
    for key, (prepared, _, _) in compiled._KEPT_INPUTS.items():
        assert key[:-1] == tuple(map(id, prepared))


def test_results_are_the_same_with_the_inputs_kept_or_made_anew():
    scenario = sim.Scenario(duration=0.1)
    gains = {name: np.full((3, 6), value) for name, value in {"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3}.items()}
    kept = sim.evaluate(scenario, gains)
    compiled._KEPT_INPUTS.clear()
    fresh = sim.evaluate(scenario, gains)
    np.testing.assert_array_equal(kept.cost, fresh.cost)
    np.testing.assert_array_equal(kept.torque_peak, fresh.torque_peak)
