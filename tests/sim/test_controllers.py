"""The controllers' laws one sample at a time: Eq. 10's model-based law, the factory's errors."""

import numpy as np
import pytest

import sim
from sim import controllers
from sim.scenario import check_gains
from tests.helpers.plant import STABLE, per_joint


def test_unknown_controller_raises_instead_of_defaulting():
    with pytest.raises(sim.InvalidParameter, match="controller") as caught:
        controllers.make_controller("lqr", {"K_P": np.ones((1, 6))}, 1e-3)
    assert caught.value.field == "controller"


def test_model_based_is_observer_pd_plus_the_feedforward(rng):
    """Eq. 10: u(k) = u_ID(k) + u_c(k), u_c the observer-PD law, sample by sample."""
    gains = check_gains("model_based", per_joint(STABLE["model_based"], n=3))
    feedforward = rng.normal(0.0, 300.0, (5, 6))
    model_based = controllers.make_controller("model_based", gains, 1e-3, feedforward=feedforward)
    observer = controllers.make_controller("observer_pd", gains, 1e-3)
    u_prev = np.zeros((3, 6))
    for k in range(5):
        e = rng.normal(0.0, 1e-3, (3, 6))
        assert np.array_equal(model_based.control(k, e, u_prev), observer.control(k, e, u_prev) + feedforward[k])


def test_model_based_needs_its_feedforward():
    gains = check_gains("model_based", per_joint(STABLE["model_based"]))
    with pytest.raises(sim.InvalidParameter, match="feedforward"):
        controllers.make_controller("model_based", gains, 1e-3)


def test_the_feedforward_is_the_gravity_torque_or_the_inverse_dynamics(robot):
    path = sim.make_trajectory("sine").head(0.05)
    gravity = controllers.feedforward_torque(robot, "gravity", path.X, path.Xd, path.Xdd)
    full = controllers.feedforward_torque(robot, "full", path.X, path.Xd, path.Xdd)
    assert np.array_equal(gravity, sim.gravity_torque(robot, path.X))
    assert np.array_equal(full, sim.inverse_dynamics(robot, path.X, path.Xd, path.Xdd))


def test_a_scenario_prepares_the_feedforward_only_for_model_based():
    scenario = sim.Scenario(duration=0.05, feedforward="full", model_robot=sim.Robot.default().replace(m_p=120.0))
    path = scenario.reference
    expected = sim.inverse_dynamics(scenario.model_robot, path.X, path.Xd, path.Xdd)
    assert np.array_equal(scenario.prepared.feedforward, expected)
    assert not scenario.prepared.feedforward.flags.writeable
    assert scenario.replace(controller="observer_pd").prepared.feedforward is None
