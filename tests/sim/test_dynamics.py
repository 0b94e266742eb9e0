"""Physics checks of the rigid-body model: round trips, energy, statics, the gravity torques of docs/model.md."""

import numpy as np
import pytest

import sim
from sim.dynamics import bias_torque, joint_space_inertia
from sim.engines.numpy import rk4_step
from sim.kinematics import leg_geometry, wrap_angle
from tests.helpers.plant import random_poses

GRAVITY_AT_HOME = np.array([209.2, 266.3, 110.3, -219.5, -247.0, -119.3])


def test_gravity_torque_at_home_matches_docs_model(robot):
    assert np.allclose(sim.gravity_torque(robot, sim.HOME), GRAVITY_AT_HOME, atol=0.06)


def test_forward_dynamics_inverts_inverse_dynamics(robot, rng):
    X, Xd, A = random_poses(rng, 50), rng.normal(0, 0.3, (50, 6)), rng.normal(0, 2.0, (50, 6))
    for plant in (robot, robot.replace(b=100.0)):
        tau = sim.inverse_dynamics(plant, X, Xd, A)
        back = sim.forward_dynamics(plant, X, Xd, tau)
        assert np.abs(back - A).max() <= 1e-9 * np.abs(A).max()


def test_mass_matrix_is_symmetric_positive_definite_and_gives_kinetic_energy(robot, rng):
    X, Xd = random_poses(rng, 30), rng.normal(0, 0.3, (30, 6))
    M = sim.mass_matrix(robot, X)
    assert np.abs(M - np.swapaxes(M, -1, -2)).max() < 1e-12 * np.abs(M).max()
    assert np.linalg.eigvalsh(M).min() > 0.0
    quadratic = 0.5 * np.einsum("ni,nij,nj->n", Xd, M, Xd)
    assert np.allclose(quadratic, sim.kinetic_energy(robot, X, Xd), rtol=1e-12)


def test_inverse_dynamics_is_affine_in_the_acceleration(robot, rng):
    X, Xd, A = random_poses(rng, 10), rng.normal(0, 0.3, (10, 6)), rng.normal(0, 2.0, (10, 6))
    bias = sim.inverse_dynamics(robot, X, Xd, np.zeros_like(A))
    M = sim.mass_matrix(robot, X)
    tau = sim.inverse_dynamics(robot, X, Xd, A)
    # Jᵀ (τ - τ(A = 0)) = M A: the generalised forces of the torques equal the inertia forces
    J = sim.jacobian(robot, X)
    assert np.allclose(np.einsum("nji,nj->ni", J, tau - bias), np.einsum("nij,nj->ni", M, A), rtol=1e-9, atol=1e-9)


def test_joint_space_inertia_and_bias_give_the_inverse_dynamics_along_a_path(robot):
    """M_q ψ'' + n = τ of inverse_dynamics at every sample of a path, friction included; ψ'' by Eq. 4."""
    path = sim.make_trajectory("spiral").head(0.5)
    for plant in (robot, robot.replace(b=20.0, coulomb=50.0, m_p=130.0)):
        M_q = joint_space_inertia(plant, path.X)
        n = bias_torque(plant, path.X, path.Xd)
        psi_dd = np.einsum("kij,kj->ki", sim.jacobian(plant, path.X), path.Xdd) + sim.jacobian_dot_xd(
            plant, path.X, path.Xd
        )
        tau = sim.inverse_dynamics(plant, path.X, path.Xd, path.Xdd)
        assert np.abs(np.einsum("kij,kj->ki", M_q, psi_dd) + n - tau).max() <= 1e-9 * np.abs(tau).max()


def test_joint_space_inertia_is_symmetric_positive_definite_and_gives_kinetic_energy(robot, rng):
    X, Xd = random_poses(rng, 30), rng.normal(0, 0.3, (30, 6))
    M_q = joint_space_inertia(robot, X)
    assert M_q.shape == (30, 6, 6)
    assert np.abs(M_q - np.swapaxes(M_q, -1, -2)).max() < 1e-12 * np.abs(M_q).max()
    assert np.linalg.eigvalsh(M_q).min() > 0.0
    psi_d = np.einsum("nij,nj->ni", sim.jacobian(robot, X), Xd)
    quadratic = 0.5 * np.einsum("ni,nij,nj->n", psi_d, M_q, psi_d)
    assert np.allclose(quadratic, sim.kinetic_energy(robot, X, Xd), rtol=1e-12)


def test_the_bias_at_rest_is_the_gravity_torque(robot, rng):
    X = random_poses(rng, 10)
    np.testing.assert_allclose(bias_torque(robot, X, np.zeros_like(X)), sim.gravity_torque(robot, X), rtol=1e-12)


def test_friction_adds_b_times_joint_rate(robot, rng):
    X, Xd, A = random_poses(rng, 5), rng.normal(0, 0.3, (5, 6)), rng.normal(0, 2.0, (5, 6))
    psi_d = np.einsum("nij,nj->ni", sim.jacobian(robot, X), Xd)
    difference = sim.inverse_dynamics(robot.replace(b=100.0), X, Xd, A) - sim.inverse_dynamics(robot, X, Xd, A)
    assert np.allclose(difference, 100.0 * psi_d, rtol=1e-12, atol=1e-9)


def _integrate(robot, X, Xd, tau, steps, dt=1e-3):
    for _ in range(steps):
        X, Xd = rk4_step(robot, X, Xd, tau, dt)
        yield X, Xd


@pytest.mark.slow
def test_kinetic_energy_is_conserved_without_gravity_or_torque(robot):
    plant = robot.replace(g=0.0)
    X = sim.HOME[None].copy()
    Xd = np.array([[0.03, -0.02, 0.01, np.deg2rad(1.0), np.deg2rad(-2.0), np.deg2rad(3.0)]])
    E0 = sim.kinetic_energy(plant, X, Xd)[0]
    energies = np.array(
        [sim.kinetic_energy(plant, x, xd)[0] for x, xd in _integrate(plant, X, Xd, np.zeros((1, 6)), 1000)]
    )
    drift = np.abs(energies - E0).max() / E0
    # reached: 1e-15 (RK4 at 1 ms on this slow motion is exact to rounding)
    assert drift < 1e-9


@pytest.mark.slow
def test_work_energy_balance_under_gravity_and_constant_torque(robot):
    X = sim.HOME[None].copy()
    Xd = np.zeros((1, 6))
    tau = sim.gravity_torque(robot, X) + np.array([30.0, -20.0, 10.0, 25.0, -15.0, 20.0])
    psi0 = psi_prev = sim.inverse_kinematics(robot, X)
    H0 = (sim.kinetic_energy(robot, X, Xd) + sim.potential_energy(robot, X))[0]
    H, kinetic = [], []
    for x, xd in _integrate(robot, X, Xd, tau, 1000):
        psi = psi_prev + wrap_angle(sim.inverse_kinematics(robot, x) - psi_prev)
        psi_prev = psi
        H.append((sim.kinetic_energy(robot, x, xd) + sim.potential_energy(robot, x) - np.sum(tau * (psi - psi0)))[0])
        kinetic.append(sim.kinetic_energy(robot, x, xd)[0])
    assert max(kinetic) > 10.0  # the platform really moved (by 0.4 m)
    # reached: 2.5e-12 of the peak kinetic energy
    assert np.abs(np.array(H) - H0).max() < 1e-5 * max(kinetic)


@pytest.mark.slow
def test_gravity_torque_holds_the_platform(robot, rng):
    for X0 in (sim.HOME, random_poses(rng, 1)[0]):
        start = X0[None].copy()
        tau = sim.gravity_torque(robot, start)
        *_, (X, _) = _integrate(robot, start, np.zeros((1, 6)), tau, 500)
        assert np.abs(X[0] - X0).max() < 1e-9  # m and rad, after 0.5 s


def test_without_torque_the_platform_falls_out_of_reach(robot):
    fall_time = None
    states = _integrate(robot, sim.HOME[None].copy(), np.zeros((1, 6)), np.zeros((1, 6)), 600)
    for step, (X, _) in enumerate(states, start=1):
        reachable = np.all(np.isfinite(X)) and np.all(leg_geometry(robot, X, check=False).margin >= 0.0)
        if not reachable:
            fall_time = step * 1e-3
            break
    assert fall_time is not None and 0.1 < fall_time < 0.5  # docs/model.md: after about 0.25 s


def test_dynamics_shapes(robot):
    z = np.zeros((2, 3, 6))
    X = np.broadcast_to(sim.HOME, z.shape)
    assert sim.inverse_dynamics(robot, X, z, z).shape == (2, 3, 6)
    assert sim.forward_dynamics(robot, X, z, z).shape == (2, 3, 6)
    assert sim.mass_matrix(robot, X).shape == (2, 3, 6, 6)
    assert sim.kinetic_energy(robot, X, z).shape == (2, 3)


def test_out_of_reach_state_raises(robot):
    with pytest.raises(sim.OutOfReach):
        sim.inverse_dynamics(robot, np.array([0, 0, 3.0, 0, 0, 0]), np.zeros(6), np.zeros(6))
