"""Rigid-body dynamics of the 13 bodies: inverse and forward dynamics, gravity torque, energy.

The paper derives the actuator torques by a Newton-Euler recursion over each leg (Eqs. 5-9);
this module uses the principle of virtual power instead, which gives the same torques (see
`inverse_dynamics` for why, and docs/model.md, "Dynamics: the formulation").

Formulation (the principle of virtual power, in the platform twist V = (O', ω)):
- the platform is a rigid body of mass m_p and inertia I_P about its centroid;
- arm i turns about the fixed vertical axis: kinetic energy ½ (m_u a_u²/3 + J_m) ψ_i'², no work
  by gravity (its centre of mass moves in a horizontal plane);
- lower link i is a slender rod with no inertia about its own axis. Its kinetic energy is exactly
  (m_l/6)(|U'|² + U'·S' + |S'|²), that of the "consistent" pair of point masses m_l/3 at each end
  coupled by m_l/6, and gravity acts as m_l g/2 at each end.
The virtual power of the inertia forces equals that of gravity and the actuator torques,
τ·ψ' - τ_f·ψ', τ_f = b ψ' + τ_c tanh(ψ'/v) the actuators' friction (`sim.actuator`). Inverse
dynamics evaluates the inertia forces body by body and maps the platform wrench to the joints
through the 6×6 line matrix of the links; forward dynamics assembles the mass matrix and bias of
the same equations and solves them. The two share no code path beyond the
kinematics, which is what makes `forward_dynamics(X, Xd, inverse_dynamics(X, Xd, A)) == A` a test.

Shapes: X, Xd, Xdd: (..., 6) pose, rates [m/s, rad/s], accelerations [m/s², rad/s²];
tau: (..., 6) actuator torques [N·m].
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .actuator import friction_torque
from .kinematics import (
    LegGeometry,
    euler_rate_dot_times_rates,
    euler_rate_matrix,
    euler_rates_from_omega,
    jacobian,
    jacobian_dot_xd,
    joint_acceleration_bias,
    leg_geometry,
    twist_jacobian,
)
from .robot import Robot

__all__ = [
    "inverse_dynamics",
    "gravity_torque",
    "forward_dynamics",
    "mass_matrix",
    "joint_space_inertia",
    "bias_torque",
    "kinetic_energy",
    "potential_energy",
    "plant_accelerations",
]


def _dot(a, b):
    return np.einsum("...k,...k->...", a, b)


def _matvec(A, x):
    return np.einsum("...ij,...j->...i", A, x)


class _Motion(NamedTuple):
    geometry: LegGeometry
    v: np.ndarray  # (..., 3) [m/s]
    omega: np.ndarray  # (..., 3) [rad/s]
    psi_d: np.ndarray  # (..., 6) [rad/s]
    c: np.ndarray  # (..., 6) velocity part of ψ'' [rad/s²]
    S_d: np.ndarray  # (..., 6, 3)
    l_d: np.ndarray  # (..., 6, 3)
    E: np.ndarray  # (..., 3, 3)
    inertia_world: np.ndarray  # (..., 3, 3) platform inertia about its centroid in {W}


def _motion(robot: Robot, X, Xd, *, check=True) -> _Motion:
    X, Xd = np.asarray(X, dtype=float), np.asarray(Xd, dtype=float)
    geometry = leg_geometry(robot, X, check=check)
    E = euler_rate_matrix(X[..., 3:6])
    omega = _matvec(E, Xd[..., 3:6])
    v = Xd[..., 0:3]
    psi_d, c, S_d, l_d = joint_acceleration_bias(geometry, v, omega)
    R = geometry.R
    inertia_world = R @ robot.platform_inertia @ np.swapaxes(R, -1, -2)
    return _Motion(geometry, v, omega, psi_d, c, S_d, l_d, E, inertia_world)


def _gravity(robot: Robot) -> np.ndarray:
    return np.array([0.0, 0.0, -robot.g])


def inverse_dynamics(robot: Robot, X, Xd, Xdd) -> np.ndarray:
    """Actuator torques that give the platform acceleration Xdd at state (X, Xd): the τ_i of Eq. 9.

    X: (..., 6) pose, Xd: (..., 6) rates, Xdd: (..., 6) accelerations -> tau: (..., 6) [N·m],
    including the friction b ψ' + τ_c tanh(ψ'/v) the actuators must overcome. Raises `OutOfReach`.

    Computed by virtual power, not by the paper's Newton-Euler recursion (Eqs. 5-9): the
    accelerations of every body follow from the kinematics (Eqs. 3-4), the inertia-minus-gravity
    forces of the arms and the lower links' ends are taken on the joint side, and the platform's
    wrench (with the links' ends at S_i) is carried to the joints through the 6×6 line matrix of
    the links. The two are equivalent: both are exact consequences of Newton's and Euler's laws
    for the same bodies, and the joints are ideal, so their reaction forces (the F_Si, F_Ui of
    Eqs. 5-7) do no work on any motion the joints allow; eliminating them by virtual power leaves
    exactly the actuator torques that the recursion finds by solving for them and projecting the
    moment on the actuator axis (Eq. 9). The gravity torque at home the model promises
    (docs/model.md) is a check of that.
    """
    Xdd = np.asarray(Xdd, dtype=float)
    m = _motion(robot, X, Xd)
    geo = m.geometry
    a = Xdd[..., 0:3]
    alpha = _matvec(m.E, Xdd[..., 3:6]) + euler_rate_dot_times_rates(np.asarray(X)[..., 3:6], np.asarray(Xd)[..., 3:6])
    omega = m.omega[..., None, :]
    a_S = a[..., None, :] + np.cross(alpha[..., None, :], geo.r) + np.cross(omega, np.cross(omega, geo.r))
    J_v = twist_jacobian(geo)
    psi_dd = _matvec(J_v, np.concatenate([a, alpha], axis=-1)) + m.c
    a_U = geo.w * psi_dd[..., None] - geo.U_h * m.psi_d[..., None] ** 2
    g = _gravity(robot)

    # inertia minus gravity forces of the lower links' two ends
    f_S = robot.m_l * (a_U / 6.0 + a_S / 3.0 - g / 2.0)
    f_U = robot.m_l * (a_U / 3.0 + a_S / 6.0 - g / 2.0)
    joint_side = robot.arm_inertia * psi_dd + _dot(geo.w, f_U)

    force = robot.m_p * (a - g) + f_S.sum(axis=-2)
    moment = (
        _matvec(m.inertia_world, alpha)
        + np.cross(m.omega, _matvec(m.inertia_world, m.omega))
        + np.cross(geo.r, f_S).sum(axis=-2)
    )
    wrench = np.concatenate([force, moment], axis=-1)
    # the wrench is carried by the six links: Σ λ_i [l_i; r_i × l_i] = wrench, τ_i ⊃ λ_i (l_i·w_i)
    lines = np.swapaxes(J_v * geo.lw[..., None], -1, -2)
    lam = np.linalg.solve(lines, wrench[..., None])[..., 0]
    return joint_side + lam * geo.lw + friction_torque(robot, m.psi_d)


def gravity_torque(robot: Robot, X) -> np.ndarray:
    """Static actuator torques that hold the platform at rest at X: the gravity terms of Eqs. 5-9.

    This is the paper's feedforward u_ID of Eq. 10 ("compensates the gravity effects on active
    joints using Eq. (8)"). X: (..., 6) -> (..., 6) [N·m]. Raises `OutOfReach`.
    """
    X = np.asarray(X, dtype=float)
    zero = np.zeros_like(X)
    return inverse_dynamics(robot, X, zero, zero)


class _TwistEquations(NamedTuple):
    M: np.ndarray  # (..., 6, 6) mass matrix in twist coordinates
    rhs_without_tau: np.ndarray  # (..., 6) gravity minus bias forces
    J_v: np.ndarray  # (..., 6, 6)
    psi_d: np.ndarray  # (..., 6)


def _twist_equations(robot: Robot, X, Xd, *, check=True) -> _TwistEquations:
    """M_v (O'', α) = G - h + J_vᵀ (τ - τ_f(ψ')), assembled body by body (without check: NaN when out of reach)."""
    m = _motion(robot, X, Xd, check=check)
    geo = m.geometry
    J_v = twist_jacobian(geo)
    r = geo.r
    batch = r.shape[:-2]

    # platform plus the point masses m_l/3 at the spherical joints
    point_mass = robot.m_l / 3.0
    M = np.zeros(batch + (6, 6))
    M[..., 0:3, 0:3] = (robot.m_p + 6.0 * point_mass) * np.eye(3)
    r_cross = _cross_matrix(r)  # (..., 6, 3, 3)
    M[..., 0:3, 3:6] = -point_mass * r_cross.sum(axis=-3)
    M[..., 3:6, 0:3] = point_mass * r_cross.sum(axis=-3)
    M[..., 3:6, 3:6] = m.inertia_world - point_mass * (r_cross @ r_cross).sum(axis=-3)

    # arms, the link ends at the universal joints and the coupling of the two ends
    g_vec = np.concatenate([geo.w, np.cross(r, geo.w)], axis=-1)  # (..., 6, 6): rows g_i
    k_joint = robot.arm_inertia + robot.m_l * robot.a_u**2 / 3.0
    coupling = robot.m_l / 6.0
    M = M + k_joint * np.einsum("...ia,...ib->...ab", J_v, J_v)
    M = M + coupling * (np.einsum("...ia,...ib->...ab", J_v, g_vec) + np.einsum("...ia,...ib->...ab", g_vec, J_v))

    omega = m.omega[..., None, :]
    a_S0 = np.cross(omega, np.cross(omega, r))
    a_U0 = geo.w * m.c[..., None] - geo.U_h * m.psi_d[..., None] ** 2
    f_S0 = point_mass * a_S0 + coupling * a_U0
    joint_side0 = k_joint * m.c + coupling * _dot(geo.w, a_S0)
    bias = np.concatenate(
        [
            f_S0.sum(axis=-2),
            np.cross(m.omega, _matvec(m.inertia_world, m.omega)) + np.cross(r, f_S0).sum(axis=-2),
        ],
        axis=-1,
    ) + np.einsum("...ia,...i->...a", J_v, joint_side0)

    g = _gravity(robot)
    end_weight = 0.5 * robot.m_l * g
    gravity = np.concatenate(
        [
            np.broadcast_to((robot.m_p + 6.0 * 0.5 * robot.m_l) * g, m.v.shape),
            np.cross(r, np.broadcast_to(end_weight, r.shape)).sum(axis=-2),
        ],
        axis=-1,
    )
    return _TwistEquations(M, gravity - bias, J_v, m.psi_d)


def _cross_matrix(r):
    zero = np.zeros(r.shape[:-1])
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    return np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], axis=-2)


def forward_dynamics(robot: Robot, X, Xd, tau) -> np.ndarray:
    """Platform accelerations under actuator torques tau: the equations of motion of Eqs. 5-9 solved for Xdd.

    X: (..., 6) pose, Xd: (..., 6) rates, tau: (..., 6) [N·m] -> Xdd: (..., 6) [m/s², rad/s²].
    The actuators' friction b ψ' + τ_c tanh(ψ'/v) opposes the joints. Raises `OutOfReach`.
    """
    return _accelerations(robot, X, Xd, tau, check=True)


def plant_accelerations(robot: Robot, X, Xd, tau) -> np.ndarray:
    """`forward_dynamics` for the closed loop, where leaving the workspace is data, not an error.

    X: (N, 6) pose, Xd: (N, 6) rates, tau: (N, 6) held torques [N·m] -> Xdd: (N, 6)
    [m/s², rad/s²], the same bits as `forward_dynamics` where every leg reaches, NaN in the
    rows of a pose out of reach (the numpy engine then counts the individual as diverged).
    """
    return _accelerations(robot, X, Xd, tau, check=False)


def _accelerations(robot: Robot, X, Xd, tau, *, check: bool) -> np.ndarray:
    X, Xd = np.asarray(X, dtype=float), np.asarray(Xd, dtype=float)
    eq = _twist_equations(robot, X, Xd, check=check)
    joint_torque = np.asarray(tau, dtype=float) - friction_torque(robot, eq.psi_d)
    rhs = eq.rhs_without_tau + np.einsum("...ia,...i->...a", eq.J_v, joint_torque)
    A = np.linalg.solve(eq.M, rhs[..., None])[..., 0]
    angles, rates = X[..., 3:6], Xd[..., 3:6]
    theta_dd = euler_rates_from_omega(angles, A[..., 3:6] - euler_rate_dot_times_rates(angles, rates))
    return np.concatenate([A[..., 0:3], theta_dd], axis=-1)


def mass_matrix(robot: Robot, X) -> np.ndarray:
    """The mass matrix M(X) of M X'' + h(X, X') = Jᵀ τ + G (the dynamics of Eqs. 5-9) in pose coordinates.

    X: (..., 6) -> (..., 6, 6) [kg, kg·m, kg·m²].
    """
    X = np.asarray(X, dtype=float)
    eq = _twist_equations(robot, X, np.zeros_like(X))
    T = np.zeros(X.shape[:-1] + (6, 6))
    T[..., 0:3, 0:3] = np.eye(3)
    T[..., 3:6, 3:6] = euler_rate_matrix(X[..., 3:6])
    return np.swapaxes(T, -1, -2) @ eq.M @ T


def joint_space_inertia(robot: Robot, X) -> np.ndarray:
    """The joint-space inertia M_q(X) of τ = M_q ψ'' + n(X, X') (`bias_torque`): M_q = J⁻ᵀ M J⁻¹.

    From M X'' + h = Jᵀ τ + G (`mass_matrix`) and X'' = J⁻¹ (ψ'' - J' X') (Eq. 4). Symmetric and
    positive definite wherever J is regular; ½ ψ'ᵀ M_q ψ' is the kinetic energy. X: (..., 6) ->
    (..., 6, 6) [kg·m²]. Raises `OutOfReach`.
    """
    X = np.asarray(X, dtype=float)
    J_transposed = np.swapaxes(jacobian(robot, X), -1, -2)
    left = np.linalg.solve(J_transposed, mass_matrix(robot, X))  # J⁻ᵀ M
    return np.swapaxes(np.linalg.solve(J_transposed, np.swapaxes(left, -1, -2)), -1, -2)  # (J⁻ᵀ (J⁻ᵀ M)ᵀ)ᵀ


def bias_torque(robot: Robot, X, Xd) -> np.ndarray:
    """The bias torques n(X, X') of τ = M_q ψ'' + n: the torques at zero joint acceleration, Coriolis and
    centrifugal, gravity and the actuators' friction.

    The inverse dynamics at the platform acceleration X'' = -J⁻¹ J' X' that gives ψ'' = 0 (Eq. 4).
    X, Xd: (..., 6) -> (..., 6) [N·m]. Raises `OutOfReach`.
    """
    X, Xd = np.asarray(X, dtype=float), np.asarray(Xd, dtype=float)
    joints_unaccelerated = np.linalg.solve(jacobian(robot, X), -jacobian_dot_xd(robot, X, Xd)[..., None])[..., 0]
    return inverse_dynamics(robot, X, Xd, joints_unaccelerated)


def kinetic_energy(robot: Robot, X, Xd) -> np.ndarray:
    """Total kinetic energy of the 13 bodies, summed body by body [J]. X, Xd: (..., 6) -> (...)."""
    m = _motion(robot, X, Xd)
    geo = m.geometry
    platform = 0.5 * robot.m_p * _dot(m.v, m.v) + 0.5 * _dot(m.omega, _matvec(m.inertia_world, m.omega))
    arms = 0.5 * robot.arm_inertia * (m.psi_d**2).sum(axis=-1)
    U_d = geo.w * m.psi_d[..., None]
    centre_d = 0.5 * (U_d + m.S_d)
    # a slender rod turns with ω⊥ = l × l' / a_l²; its inertia about the centre is m_l a_l²/12
    omega_perp = np.cross(geo.l, m.l_d) / robot.a_l**2
    links = 0.5 * robot.m_l * _dot(centre_d, centre_d) + 0.5 * (robot.m_l * robot.a_l**2 / 12.0) * _dot(
        omega_perp, omega_perp
    )
    return platform + arms + links.sum(axis=-1)


def potential_energy(robot: Robot, X) -> np.ndarray:
    """Gravitational potential energy of the platform and the lower links [J], zero at floor level.

    X: (..., 6) pose -> (...). The arms move in horizontal planes: their potential is constant.
    """
    geo = leg_geometry(robot, X)
    X = np.asarray(X, dtype=float)
    link_centres_z = 0.5 * (geo.U[..., 2] + geo.S[..., 2])
    return robot.g * (robot.m_p * X[..., 2] + robot.m_l * link_centres_z.sum(axis=-1))
