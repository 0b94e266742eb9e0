"""The workers' stand-in for sim's multi-scenario evaluation (`workers._sim`): the effort and the
saturated share as defined, in both engines, batch invariant; every scenario of one call alike."""

from __future__ import annotations

import numpy as np
import pytest

import sim
from workers._sim import evaluate_scenarios, make_scenario, torque_ref

GAINS = {
    "K_P": np.full((3, 6), 2e5),
    "K_D": np.full((3, 6), 1e3),
    "L_P": np.full((3, 6), 1e6),
    "L_D": np.full((3, 6), 1e3),
}


def _scenario(**fields):
    return make_scenario(**{"duration": 0.05, **fields})


def test_a_zero_torque_run_has_no_effort_and_no_saturation():
    scenario = _scenario(controller="pid", noise_std=0.0, engine="numpy")
    zero = {name: np.zeros((2, 6)) for name in ("K_P", "K_I", "K_D")}
    [result] = evaluate_scenarios([scenario], zero)
    assert result.effort.tolist() == [0.0, 0.0] and result.saturation.tolist() == [0.0, 0.0]


@pytest.mark.parametrize("engine", sim.ENGINES)
def test_a_run_clipped_on_every_sample_and_joint_has_the_effort_of_tau_max(engine):
    weak = sim.Robot.default().replace(tau_max=1e-3)  # far below the gravity feedforward on every joint
    scenario = _scenario(robot=weak, duration=0.01, engine=engine, torque_ref=2e-3)
    [result] = evaluate_scenarios([scenario], GAINS)
    assert not result.diverged.any()
    assert result.saturation.tolist() == [1.0, 1.0, 1.0]
    assert result.effort == pytest.approx((1e-3 / 2e-3) ** 2, rel=1e-12)
    assert torque_ref(scenario) == 2e-3 and torque_ref(_scenario()) == sim.Robot.default().tau_max


def test_the_engines_agree_and_the_figures_are_batch_invariant():
    results = {engine: evaluate_scenarios([_scenario(engine=engine)], GAINS)[0] for engine in sim.ENGINES}
    assert results["compiled"].effort == pytest.approx(results["numpy"].effort, rel=1e-9)
    assert results["compiled"].saturation.tolist() == results["numpy"].saturation.tolist()
    alone = evaluate_scenarios([_scenario()], {name: value[:1] for name, value in GAINS.items()})[0]
    assert alone.effort[0] == results["compiled"].effort[0] and alone.saturation[0] == results["compiled"].saturation[0]


def test_each_scenario_is_simulated_as_alone_and_they_must_agree_on_the_loop():
    scenarios = [_scenario(seed=1), _scenario(seed=2, robot=sim.Robot.default().replace(b=10.0))]
    together = evaluate_scenarios(scenarios, GAINS)
    for scenario, result in zip(scenarios, together, strict=True):
        assert result.cost.tolist() == sim.evaluate(scenario, GAINS).cost.tolist()
    with pytest.raises(sim.InvalidParameter, match="controller"):
        evaluate_scenarios([_scenario(), _scenario(controller="observer_pd")], GAINS)
    with pytest.raises(sim.InvalidParameter, match="torque_ref"):
        make_scenario(torque_ref=-1.0)
