import numpy as np
import pytest

import sim
from sim.kinematics import euler_rate_dot_times_rates, euler_rate_matrix, euler_rates_from_omega
from tests.helpers.plant import random_poses


def test_home_is_reachable_and_well_conditioned(robot):
    psi = sim.inverse_kinematics(robot, sim.HOME)
    assert psi.shape == (6,) and np.all(np.abs(psi) <= np.pi)
    assert np.linalg.cond(sim.jacobian(robot, sim.HOME)) < 50.0


def test_inverse_kinematics_closes_every_leg(robot, rng):
    X = random_poses(rng, 50)
    psi = sim.inverse_kinematics(robot, X)
    R = sim.rotation(X[:, 3:])
    S = X[:, None, :3] + np.einsum("nij,kj->nki", R, robot.platform_joints)
    U = np.stack([robot.a_u * np.cos(psi), robot.a_u * np.sin(psi), np.broadcast_to(robot.h, psi.shape)], -1)
    assert np.allclose(np.linalg.norm(S - U, axis=-1), robot.a_l, rtol=0, atol=1e-12)


def test_batch_shapes(robot, rng):
    X = random_poses(rng, 12).reshape(3, 4, 6)
    assert sim.inverse_kinematics(robot, X).shape == (3, 4, 6)
    assert sim.jacobian(robot, X).shape == (3, 4, 6, 6)
    assert sim.jacobian_dot_xd(robot, X, np.zeros_like(X)).shape == (3, 4, 6)


def test_jacobian_matches_central_differences(robot, rng):
    X = random_poses(rng, 50)
    J = sim.jacobian(robot, X)
    h = 1e-6
    numeric = np.stack(
        [
            (sim.inverse_kinematics(robot, X + h * e) - sim.inverse_kinematics(robot, X - h * e)) / (2 * h)
            for e in np.eye(6)
        ],
        axis=-1,
    )
    relative = np.linalg.norm(J - numeric, axis=(-2, -1)) / np.linalg.norm(J, axis=(-2, -1))
    assert relative.max() < 1e-6


def test_second_order_term_matches_differences_of_the_jacobian(robot, rng):
    X, Xd = random_poses(rng, 20), rng.normal(0, 0.2, (20, 6))
    h = 1e-6
    numeric = (
        np.einsum("nij,nj->ni", sim.jacobian(robot, X + h * Xd), Xd)
        - np.einsum("nij,nj->ni", sim.jacobian(robot, X - h * Xd), Xd)
    ) / (2 * h)
    exact = sim.jacobian_dot_xd(robot, X, Xd)
    assert np.abs(exact - numeric).max() < 1e-6 * np.abs(exact).max()


def test_euler_rate_matrix_gives_the_angular_velocity(rng):
    angles, rates = rng.uniform(-0.5, 0.5, (10, 3)), rng.normal(0, 1, (10, 3))
    h = 1e-6
    R_plus, R_minus = sim.rotation(angles + h * rates), sim.rotation(angles - h * rates)
    Rdot = (R_plus - R_minus) / (2 * h)
    W = Rdot @ np.swapaxes(sim.rotation(angles), -1, -2)  # [ω]×
    omega = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1)
    E = euler_rate_matrix(angles)
    assert np.allclose(np.einsum("nij,nj->ni", E, rates), omega, atol=1e-8)
    assert np.allclose(euler_rates_from_omega(angles, omega), rates, atol=1e-8)
    Edot = (euler_rate_matrix(angles + h * rates) - euler_rate_matrix(angles - h * rates)) / (2 * h)
    assert np.allclose(euler_rate_dot_times_rates(angles, rates), np.einsum("nij,nj->ni", Edot, rates), atol=1e-8)


def test_forward_kinematics_inverts_inverse_kinematics(robot, rng):
    X = random_poses(rng, 50)
    X_back = sim.forward_kinematics(robot, sim.inverse_kinematics(robot, X))
    assert np.abs(X_back - X).max() < 1e-10


def test_out_of_reach_names_leg_and_index(robot):
    with pytest.raises(sim.OutOfReach, match="leg") as info:
        sim.inverse_kinematics(robot, np.array([0.0, 0.0, 3.0, 0, 0, 0]))
    assert isinstance(info.value, ValueError) and len(info.value.legs) >= 1
    X = np.tile(sim.HOME, (4, 1))
    X[2, 0] = 1.5
    with pytest.raises(sim.OutOfReach, match="index 2") as info:
        sim.inverse_kinematics(robot, X)
    assert info.value.index == 2


def test_forward_kinematics_reports_failure(robot):
    with pytest.raises(sim.NotConverged):
        sim.forward_kinematics(robot, np.full(6, 3.0))
