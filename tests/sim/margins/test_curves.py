"""sim.margins.curves: one gain set's disk margin against frequency at a pose and along the path is
the margins' own computation, at the grain a plot needs: its path is the grid's minimum at each pose
(`loop_margins`' worst is no larger than it, and its refinement only lowers it), its worst pose is
`loop_margins`' own, and an unstable loop has none."""

import numpy as np
import pytest

import sim
from sim.errors import InvalidParameter
from sim.margins import disk_margin_curves, loop_margins
from sim.margins.frequency import grid, sweep
from sim.margins.report import prepare
from tests.helpers.plant import STABLE

GAINS = np.array(list(STABLE["model_based"].values()))


@pytest.fixture(scope="module")
def scenario():
    return sim.Scenario(controller="model_based", duration=0.6, delay_samples=1)


def test_the_curves_are_the_margins_grid_at_each_pose(scenario):
    reported = loop_margins(None, scenario, "model_based", GAINS)[0]
    found = disk_margin_curves(scenario, GAINS, at_time=reported["worst_time"])
    _, plant, loop, _ = prepare(None, scenario, "model_based", GAINS, 0.1)
    swept = sweep(loop, grid(plant.sample_time), np.array([0]))
    assert np.array_equal(found.times, plant.times) and np.array_equal(found.omega, grid(plant.sample_time))
    assert np.array_equal(found.path_alpha, swept.disk[0])
    assert found.times[found.pose] == reported["worst_time"]
    # at the worst pose, each joint's curve has its grid minimum where the path says
    np.testing.assert_allclose(found.joint_alpha.min(axis=0), found.path_alpha[found.pose], rtol=1e-12)
    assert found.joint_alpha.min() >= reported["disk_margin"] and found.path_alpha.min() >= reported["disk_margin"]
    # the multi-loop bound is below each loop alone at every frequency, and its minimum is the reported one's
    assert np.all(found.multi_alpha <= found.joint_alpha.min(axis=1) * (1 + 1e-9))
    assert reported["multiloop_disk_margin"] <= found.multi_alpha.min() * (1 + 1e-6)
    # the loop's parts at that pose: the frozen plant there, the delay, the form's D
    assert np.array_equal(found.loop.Phi, plant.Phi[found.pose]) and found.loop.delay == 1
    assert found.loop.D.shape == (6, 6) and found.loop.sample_time == scenario.sample_time


def test_an_unstable_loop_has_no_curves_and_one_gain_set_is_asked(scenario):
    unstable = GAINS * np.array([30.0, 1.0, 1.0, 1.0])
    assert not loop_margins(None, scenario, "model_based", unstable)[0]["stable"]
    assert disk_margin_curves(scenario, unstable) is None
    with pytest.raises(InvalidParameter, match="one gain set"):
        disk_margin_curves(scenario, np.stack([GAINS, GAINS]))
