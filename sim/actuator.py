"""What a real actuator adds to the ideal torque source: friction, and a first-order lag of the command.

Both are fields of `sim.Robot` and off by default (docs/model.md, "The actuator and the sensor"):
- friction at each joint, viscous and Coulomb: τ_f = b ψ' + τ_c tanh(ψ'/v), opposing the motion;
- a lag of time constant T on the commanded torque, before the limit τ_max clips it, discretised
  exactly for a command held over each sample: y(k) = a y(k-1) + (1 - a) u(k), a = exp(-T_s/T).

The tanh is stiff near ψ' = 0 (slope τ_c/v), so its velocity scale v has a lower limit for RK4 at
the sample time, `coulomb_velocity_min`; `sim.Scenario` checks it against the plant.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InvalidParameter
from .robot import Robot

__all__ = [
    "RK4_DAMPING_LIMIT",
    "friction_torque",
    "joint_inertia_bound",
    "coulomb_velocity_min",
    "check_coulomb_velocity",
    "lag_factor",
]

RK4_DAMPING_LIMIT = 2.0
"""Largest T_s·d/J accepted for a damping d against an inertia J. RK4's amplification factor
R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 has |R| ≤ 1 for real z in [-2.785, 0]; on [-2, 0] it lies in
[0.27, 1], so friction that is this stiff still decays monotonically, with margin to the edge."""


def friction_torque(robot: Robot, psi_d):
    """Friction torque of each actuator, b ψ' + τ_c tanh(ψ'/v) [N·m], which opposes the motion.

    psi_d: (..., 6) joint rates [rad/s] -> (..., 6) [N·m]. Without Coulomb friction (τ_c = 0)
    this is b ψ' itself, the same bits as before the Coulomb term existed.
    """
    viscous = robot.b * psi_d
    if robot.coulomb == 0.0:
        return viscous
    return viscous + robot.coulomb * np.tanh(psi_d / robot.coulomb_velocity)


def joint_inertia_bound(robot: Robot) -> float:
    """A lower bound on the smallest eigenvalue of the joint-space inertia at any pose [kg·m²].

    The kinetic energy is a sum of non-negative terms: the arm's ½ (m_u a_u²/3 + J_m) ψ'², the
    platform's, and the lower link's (m_l/6)(|U'|² + U'·S' + |S'|²), which is at least
    (m_l/8)|U'|² = (m_l/8) a_u² ψ'² whatever S' (its minimum over S' is at S' = -U'/2). So
    ½ ψ'ᵀ M_q ψ' ≥ ½ (m_u a_u²/3 + J_m + m_l a_u²/8) |ψ'|² (2.07 kg·m² for the default robot,
    whose smallest eigenvalue near home is about 5-7 kg·m²).
    """
    return robot.arm_inertia + robot.m_l * robot.a_u**2 / 8.0


def coulomb_velocity_min(robot: Robot, sample_time: float) -> float:
    """The smallest Coulomb velocity scale v [rad/s] that keeps RK4 at `sample_time` [s] stable.

    Near ψ' = 0 the friction b ψ' + τ_c tanh(ψ'/v) is a damping of slope b + τ_c/v (its largest:
    sech² ≤ 1) on the joints, against a joint-space inertia of at least J = `joint_inertia_bound`;
    the fastest mode it adds decays at (b + τ_c/v)/J, so T_s (b + τ_c/v)/J ≤ RK4_DAMPING_LIMIT
    gives v ≥ τ_c T_s / (RK4_DAMPING_LIMIT J - b T_s). 0 without Coulomb friction; inf where the
    viscous friction alone uses up the margin.
    """
    if robot.coulomb == 0.0:
        return 0.0
    room = RK4_DAMPING_LIMIT * joint_inertia_bound(robot) - robot.b * sample_time
    if room <= 0.0:
        return math.inf
    return robot.coulomb * sample_time / room


def check_coulomb_velocity(robot: Robot, sample_time: float, field: str = "robot.coulomb_velocity") -> None:
    """Raise `InvalidParameter` naming `field` and the limit if the plant's v is below `coulomb_velocity_min`."""
    limit = coulomb_velocity_min(robot, sample_time)
    if robot.coulomb_velocity < limit:
        raise InvalidParameter(
            field,
            f"must be at least {limit:.4g} rad/s for coulomb = {robot.coulomb:g} N·m and b = {robot.b:g} N·m·s/rad "
            f"at a sample time of {sample_time:g} s (the tanh's slope coulomb/coulomb_velocity would make RK4 "
            f"unstable), got {robot.coulomb_velocity:g}",
        )


def lag_factor(robot: Robot, sample_time: float) -> float:
    """a = exp(-T_s/T) of the actuator lag's exact discretisation; 0 without a lag (T = 0: y = u).

    With the command u(k) held over [t_k, t_k+1), the lag's output at t_k+1 is
    a y(k-1) + (1 - a) u(k): a convex combination, stable for every T ≥ 0.
    """
    T = robot.actuator_time_constant
    return 0.0 if T == 0.0 else math.exp(-sample_time / T)
