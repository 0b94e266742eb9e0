"""The actuator's Coulomb friction and lag: energy dissipation, RK4's limit on the velocity scale, the
lag's step response, and the fields' checks (docs/model.md, "The actuator and the sensor")."""

import math

import numpy as np
import pytest

import sim
from sim.actuator import coulomb_velocity_min, friction_torque, joint_inertia_bound, lag_factor
from sim.engines.numpy import rk4_step
from sim.trajectories import Trajectory
from tests.helpers.plant import random_poses

WEIGHTLESS = sim.Robot.default().replace(g=0.0)


def _joint_rates(robot, X, Xd):
    """ψ' = J X' (..., 6) [rad/s] at (X, X')."""
    return np.einsum("...ij,...j->...i", sim.jacobian(robot, X), Xd)


def _free_motion(robot, X, Xd, dt, steps):
    """The plant with τ = 0 from (X, X'): states (steps + 1, 6) each."""
    Xs, Xds = [X], [Xd]
    tau = np.zeros((1, 6))
    for _ in range(steps):
        X, Xd = rk4_step(robot, X, Xd, tau, dt)
        Xs.append(X)
        Xds.append(Xd)
    return np.concatenate(Xs), np.concatenate(Xds)


@pytest.mark.slow
def test_coulomb_friction_dissipates_energy_at_its_rate():
    """g = 0, τ = 0: E(t) - E(0) = -∫ Σ (τ_c tanh(ψ'/v) ψ' + b ψ'²) dt, the integral by Simpson's rule."""
    robot = WEIGHTLESS.replace(coulomb=20.0, coulomb_velocity=0.05, b=5.0)
    X0 = sim.HOME[None] + np.array([[0.01, -0.02, 0.01, 0.02, 0.0, -0.01]])
    Xd0 = np.array([[0.4, -0.3, 0.2, 0.3, -0.2, 0.4]])
    dt, steps = 2.5e-4, 800  # 0.2 s
    X, Xd = _free_motion(robot, X0, Xd0, dt, steps)
    energy = sim.kinetic_energy(robot, X, Xd)
    psi_d = _joint_rates(robot, X, Xd)
    coulomb_power = np.sum(robot.coulomb * np.tanh(psi_d / robot.coulomb_velocity) * psi_d, axis=-1)
    viscous_power = np.sum(robot.b * psi_d**2, axis=-1)
    power = coulomb_power + viscous_power
    weights = np.ones(steps + 1)
    weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
    dissipated = dt / 3.0 * np.sum(weights * power)
    assert energy[-1] < 0.5 * energy[0]  # the friction really takes the energy
    assert np.sum(weights * coulomb_power) > 0.5 * np.sum(weights * power)  # most of it Coulomb's
    assert energy[0] - energy[-1] == pytest.approx(dissipated, rel=1e-9)
    assert np.all(np.diff(energy) < 0.0)


def test_forward_dynamics_inverts_inverse_dynamics_with_coulomb_friction(rng):
    plant = sim.Robot.default().replace(coulomb=80.0, coulomb_velocity=0.1, b=10.0)
    X, Xd, A = random_poses(rng, 20), rng.normal(0, 0.3, (20, 6)), rng.normal(0, 2.0, (20, 6))
    tau = sim.inverse_dynamics(plant, X, Xd, A)
    assert np.abs(tau - sim.inverse_dynamics(plant.replace(coulomb=0.0), X, Xd, A)).max() > 10.0
    np.testing.assert_allclose(sim.forward_dynamics(plant, X, Xd, tau), A, rtol=0.0, atol=1e-9 * np.abs(A).max())


def test_friction_torque_is_viscous_plus_tanh():
    psi_d = np.array([[-1.0, -0.05, 0.0, 0.01, 0.05, 2.0]])
    robot = sim.Robot.default().replace(b=3.0, coulomb=10.0, coulomb_velocity=0.05)
    np.testing.assert_allclose(friction_torque(robot, psi_d), 3.0 * psi_d + 10.0 * np.tanh(psi_d / 0.05), rtol=1e-15)
    assert np.array_equal(friction_torque(robot.replace(coulomb=0.0), psi_d), 3.0 * psi_d)


def test_the_joint_inertia_bound_is_below_the_smallest_joint_space_inertia(rng):
    robot = sim.Robot.default()
    X = random_poses(rng, 100)
    J_inverse = np.linalg.inv(sim.jacobian(robot, X))
    joint_space = np.swapaxes(J_inverse, -1, -2) @ sim.mass_matrix(robot, X) @ J_inverse
    smallest = np.linalg.eigvalsh(joint_space)[:, 0]
    assert joint_inertia_bound(robot) == pytest.approx(2.0710625)
    assert np.all(smallest > joint_inertia_bound(robot))


def _energy_growth(robot, dt, steps=100):
    """Largest ratio E(k+1)/E(k) of the free plant (g = 0, τ = 0) from a slow start: > 1 where RK4 is unstable."""
    X0 = sim.HOME[None]
    Xd0 = np.array([[1e-3, -1e-3, 5e-4, 1e-3, 0.0, -1e-3]])  # joint rates far inside the tanh's steep part
    X, Xd = _free_motion(robot, X0, Xd0, dt, steps)
    energy = sim.kinetic_energy(robot, X, Xd)
    return np.max(energy[1:] / energy[:-1])


def test_the_velocity_scale_limit_keeps_rk4_stable_and_is_needed():
    """At the limit the friction's fast mode decays monotonically; ten times below it, RK4 blows up."""
    dt = 1e-3
    robot = WEIGHTLESS.replace(coulomb=200.0)
    limit = coulomb_velocity_min(robot, dt)
    assert limit == pytest.approx(200.0 * dt / (2.0 * joint_inertia_bound(robot)))
    assert _energy_growth(robot.replace(coulomb_velocity=limit), dt) < 0.8
    assert _energy_growth(robot.replace(coulomb_velocity=limit / 10.0), dt) > 3.0


def test_a_velocity_scale_below_the_limit_is_rejected_naming_field_and_limit():
    plant = sim.Robot.default().replace(coulomb=100.0, coulomb_velocity=0.01)
    limit = coulomb_velocity_min(plant, 1e-3)
    assert limit == pytest.approx(100.0 * 1e-3 / (2.0 * 2.0710625))
    with pytest.raises(sim.InvalidParameter) as caught:
        sim.Scenario(robot=plant)
    assert isinstance(caught.value, ValueError)
    assert caught.value.field == "robot.coulomb_velocity"
    assert f"{limit:.4g}" in caught.value.message
    sim.Scenario(robot=plant.replace(coulomb_velocity=limit))  # the limit itself is accepted
    sim.Scenario(robot=plant, sample_time=2e-4)  # a finer step allows a sharper tanh
    # viscous friction uses up part of RK4's margin: the limit rises with b
    assert coulomb_velocity_min(plant.replace(b=1000.0), 1e-3) > limit
    assert coulomb_velocity_min(plant.replace(b=5000.0), 1e-3) == math.inf
    assert coulomb_velocity_min(sim.Robot.default(), 1e-3) == 0.0


def _step_path(K, k0, acceleration):
    """Home held still for K samples, with a reference acceleration that steps from 0 to `acceleration`
    at sample k0: the full feedforward of a model-based controller without gains then steps too."""
    Xdd = np.zeros((K, 6))
    Xdd[k0:] = acceleration
    return Trajectory("step", {}, 1e-3, np.arange(K) * 1e-3, np.tile(sim.HOME, (K, 1)), np.zeros((K, 6)), Xdd)


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
def test_the_lag_step_response_is_one_minus_exp(engine):
    """τ(k) = u_0 + Δu (1 - exp(-(k - k0 + 1) T_s / T)) from the step at k0; before it the lag rests on u_0."""
    K, k0, T = 40, 10, 5e-3
    path = _step_path(K, k0, np.array([3.0, 1.0, 2.0, 0.5, 0.5, 5.0]))
    zero = {name: np.zeros(6) for name in ("K_P", "K_D", "L_P", "L_D")}
    ideal = sim.Scenario(trajectory=path, feedforward="full", noise_std=0.0, engine=engine)
    lagged = ideal.replace(robot=ideal.robot.replace(actuator_time_constant=T))
    command = sim.evaluate(ideal, zero, series=True).series.tau[:, 0]
    tau = sim.evaluate(lagged, zero, series=True).series.tau[:, 0]
    before, step = command[0], command[k0] - command[0]
    np.testing.assert_array_equal(command[:k0], np.tile(before, (k0, 1)))  # the gravity torque at home
    assert np.abs(step).min() > 1.0 and np.abs(command).max() < 2000.0
    np.testing.assert_allclose(tau[:k0], command[:k0], rtol=1e-14)
    t = (np.arange(k0, K) - k0 + 1)[:, None] * 1e-3  # the end of each hold
    np.testing.assert_allclose(tau[k0:], before + step * (1.0 - np.exp(-t / T)), rtol=1e-12, atol=1e-12)


def test_lag_factor_and_the_robot_fields():
    robot = sim.Robot.default()
    assert lag_factor(robot, 1e-3) == 0.0
    assert lag_factor(robot.replace(actuator_time_constant=2e-3), 1e-3) == pytest.approx(math.exp(-0.5))
    assert (robot.coulomb, robot.coulomb_velocity, robot.actuator_time_constant) == (0.0, 0.05, 0.0)
    for field, value in (("coulomb", -1.0), ("coulomb_velocity", 0.0), ("actuator_time_constant", -1e-3)):
        with pytest.raises(sim.InvalidParameter, match=field):
            robot.replace(**{field: value})
    with pytest.raises(sim.InvalidParameter, match="coulomb"):
        robot.replace(coulomb=math.inf)
