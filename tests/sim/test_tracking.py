"""The four controllers close the loop on the whole spiral, on the default (compiled) engine.

Which controller does what is a property of the control laws, not of an engine: the engines agree
on every controller to 1e-9 on the whole spiral (tests/sim/engines/compiled/test_engine.py), so
these runs use the fast one.
"""

import numpy as np
import pytest

import sim
from tests.helpers.plant import STABLE, per_joint

INCREMENTAL_FIC = {"S_e": 0.34, "S_d": 0.14, "S_u": 430.0}  # a fuzzy PI: needs friction to settle


@pytest.mark.parametrize("controller", sorted(STABLE))
def test_each_controller_tracks_the_spiral(controller):
    result = sim.evaluate(sim.Scenario(controller=controller), per_joint(STABLE[controller]))
    assert not result.diverged[0]
    assert result.e_ms[0] < 0.05  # deg²; the default noise is σ = 1e-3 rad = 0.057° (docs/model.md)
    assert result.cost[0] < 0.2
    assert np.all(result.torque_peak <= 2000.0)


def test_incremental_fic_settles_with_friction():
    gains = per_joint(INCREMENTAL_FIC)
    damped = sim.evaluate(
        sim.Scenario(controller="fic", fic_form="incremental", robot=sim.Robot.default().replace(b=100.0)), gains
    )
    undamped = sim.evaluate(sim.Scenario(controller="fic", fic_form="incremental"), gains)
    assert not damped.diverged[0] and damped.e_ms[0] < 0.2
    assert undamped.diverged[0] or undamped.e_ms[0] > 2.0 * damped.e_ms[0]


def test_model_based_beats_observer_pd_with_the_same_gains():
    gains = per_joint(STABLE["observer_pd"])
    feedback = sim.evaluate(sim.Scenario(controller="observer_pd"), gains)
    feedforward = sim.evaluate(sim.Scenario(controller="model_based"), gains)
    assert feedforward.cost[0] < 0.8 * feedback.cost[0]
    assert feedforward.e_ms[0] < 0.8 * feedback.e_ms[0]
