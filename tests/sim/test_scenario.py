"""What a run is asked: the scenario's and the gains' checks at the boundary, each naming its field."""

import math

import numpy as np
import pytest

import sim
from tests.helpers.plant import STABLE, numpy_scenario, per_joint


@pytest.mark.parametrize("duration", [0.1005, -1.0, 0.0, math.nan])
def test_bad_durations(duration):
    with pytest.raises(sim.InvalidParameter, match="duration"):
        sim.Scenario(duration=duration)


@pytest.mark.parametrize(
    "keywords, field",
    [
        ({"controller": "lqr"}, "controller"),
        ({"engine": "gpu"}, "engine"),
        ({"feedforward": "none"}, "feedforward"),
        ({"fic_form": "pi"}, "fic_form"),
        ({"integrator": "euler"}, "integrator"),
        ({"trajectory": "circle"}, "trajectory"),
        ({"noise_std": -1e-3}, "noise_std"),
        ({"noise_std": math.inf}, "noise_std"),
        ({"noise_std": 0.51}, "noise_std.*0.5 rad"),
        ({"seed": -1}, "seed"),
        ({"sample_time": 0.0}, "sample_time"),
        ({"robot": "default"}, "robot"),
        ({"torque_ref": 0.0}, "torque_ref"),
        ({"torque_ref": -100.0}, "torque_ref"),
        ({"torque_ref": math.inf}, "torque_ref"),
        ({"torque_ref": "2000"}, "torque_ref"),
    ],
)
def test_bad_scenarios_name_the_field(keywords, field):
    with pytest.raises(sim.InvalidParameter, match=field):
        sim.Scenario(**keywords)


def test_noise_up_to_half_a_radian_is_accepted():
    assert sim.Scenario(noise_std=sim.scenario.MAX_NOISE_STD).noise_std == 0.5


def test_the_effort_s_reference_torque():
    assert sim.Scenario().torque_reference == 2000.0  # the plant's τ_max
    assert sim.Scenario(torque_ref=500).torque_reference == 500.0
    unlimited = sim.Robot.default().replace(tau_max=math.inf)
    assert math.isinf(sim.Scenario(robot=unlimited).torque_reference)
    assert sim.Scenario(robot=unlimited, torque_ref=2000.0).torque_reference == 2000.0


def test_scenario_keywords_are_keyword_only():
    with pytest.raises(TypeError):
        sim.Scenario("pid")


def test_out_of_reach_trajectory_is_rejected_before_simulating():
    scenario = numpy_scenario(trajectory_params={"radius": 0.5})
    with pytest.raises(sim.OutOfReach, match=r"leg.*|t = "):
        sim.evaluate(scenario, per_joint(STABLE["model_based"]))


@pytest.mark.parametrize(
    "gains, field",
    [
        ({"K_P": 1e5, "K_D": 1e3, "L_P": 3e5}, "L_D"),
        ({"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3, "K_I": 1.0}, "K_I"),
        ({"K_P": math.nan, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3}, "K_P"),
        ({"K_P": -1.0, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3}, "K_P"),
        ({"K_P": math.inf, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3}, "K_P"),
    ],
)
def test_bad_gains_name_the_gain(gains, field):
    with pytest.raises(sim.InvalidParameter, match=field):
        sim.evaluate(numpy_scenario(duration=0.01), per_joint(gains))


def test_bad_gain_shapes():
    scenario = numpy_scenario(duration=0.01)
    good = per_joint(STABLE["model_based"])
    for bad in (np.ones(5), np.ones((2, 3)), np.ones((2, 6, 1)), "fast"):
        with pytest.raises(sim.InvalidParameter, match="K_P"):
            sim.evaluate(scenario, good | {"K_P": bad})
    with pytest.raises(sim.InvalidParameter, match="individuals"):
        sim.evaluate(scenario, good | {"K_P": np.ones((3, 6))})
