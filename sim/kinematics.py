"""Rotations, platform joints, closed-form inverse kinematics (Eqs. 1-2), Jacobian (Eqs. 3-4), forward kinematics.

Every function takes poses with any leading batch shape: `X: (..., 6)` is
(x, y, z, roll, pitch, yaw) [m, m, m, rad, rad, rad] with R = Rz(yaw) Ry(pitch) Rx(roll), and
returns arrays with the same leading shape.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .errors import NotConverged, OutOfReach
from .names import HOME_POSE
from .robot import Robot

__all__ = [
    "HOME",
    "wrap_angle",
    "rotation",
    "euler_rate_matrix",
    "euler_rate_dot_times_rates",
    "euler_rates_from_omega",
    "inverse_kinematics",
    "jacobian",
    "jacobian_dot_xd",
    "forward_kinematics",
]

HOME = np.array(HOME_POSE)
"""Home pose X0 (6,) [m, m, m, rad, rad, rad]: every leg reaches it, the Jacobian is well conditioned."""
HOME.flags.writeable = False


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles [rad] of any shape wrapped to [-π, π)."""
    return np.remainder(np.asarray(angle, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


def rotation(angles: np.ndarray) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll). angles: (..., 3) [rad] -> (..., 3, 3)."""
    angles = np.asarray(angles, dtype=float)
    cr, cp, cy = np.cos(angles[..., 0]), np.cos(angles[..., 1]), np.cos(angles[..., 2])
    sr, sp, sy = np.sin(angles[..., 0]), np.sin(angles[..., 1]), np.sin(angles[..., 2])
    rows = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def euler_rate_matrix(angles: np.ndarray) -> np.ndarray:
    """E with ω = E (roll', pitch', yaw'); columns Rz Ry e_x, Rz e_y, e_z. angles: (..., 3) [rad] -> (..., 3, 3)."""
    angles = np.asarray(angles, dtype=float)
    cp, cy = np.cos(angles[..., 1]), np.cos(angles[..., 2])
    sp, sy = np.sin(angles[..., 1]), np.sin(angles[..., 2])
    zero, one = np.zeros_like(cp), np.ones_like(cp)
    rows = [[cy * cp, -sy, zero], [sy * cp, cy, zero], [-sp, zero, one]]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def euler_rate_dot_times_rates(angles: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """E'(θ, θ') θ', the part of the angular acceleration α = E θ'' + E' θ' not due to θ''.

    angles, rates: (..., 3) [rad], [rad/s] -> (..., 3) [rad/s²].
    """
    angles, rates = np.asarray(angles, dtype=float), np.asarray(rates, dtype=float)
    cp, cy = np.cos(angles[..., 1]), np.cos(angles[..., 2])
    sp, sy = np.sin(angles[..., 1]), np.sin(angles[..., 2])
    rd, pd, yd = rates[..., 0], rates[..., 1], rates[..., 2]
    return np.stack(
        [
            (-sy * cp * yd - cy * sp * pd) * rd - cy * yd * pd,
            (cy * cp * yd - sy * sp * pd) * rd - sy * yd * pd,
            -cp * pd * rd,
        ],
        axis=-1,
    )


def euler_rates_from_omega(angles: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """θ' = E⁻¹ ω in closed form (singular at pitch = ±90°, far outside the workspace).

    angles: (..., 3) [rad], omega: (..., 3) [rad/s] -> (..., 3) [rad/s].
    """
    cp, cy = np.cos(angles[..., 1]), np.cos(angles[..., 2])
    sp, sy = np.sin(angles[..., 1]), np.sin(angles[..., 2])
    roll_rate = (cy * omega[..., 0] + sy * omega[..., 1]) / cp
    pitch_rate = -sy * omega[..., 0] + cy * omega[..., 1]
    yaw_rate = omega[..., 2] + sp * roll_rate
    return np.stack([roll_rate, pitch_rate, yaw_rate], axis=-1)


class LegGeometry(NamedTuple):
    """The legs' configuration at a batch of poses; world-frame vectors, shapes (..., 6, 3) or (..., 6)."""

    R: np.ndarray  # (..., 3, 3) platform orientation
    r: np.ndarray  # (..., 6, 3) platform centroid -> spherical joint S_i [m]
    S: np.ndarray  # (..., 6, 3) spherical joints [m]
    U: np.ndarray  # (..., 6, 3) universal joints [m]
    w: np.ndarray  # (..., 6, 3) dU_i/dψ_i [m/rad]
    U_h: np.ndarray  # (..., 6, 3) horizontal part of U_i [m]; d²U_i/dψ_i² = -U_h
    l: np.ndarray  # (..., 6, 3) lower link U_i -> S_i [m]
    lw: np.ndarray  # (..., 6) l_i · w_i [m²/rad]
    cos_psi: np.ndarray  # (..., 6)
    sin_psi: np.ndarray  # (..., 6)
    margin: np.ndarray  # (..., 6) ρ² - c² [m²]; negative means out of reach


def leg_geometry(robot: Robot, X: np.ndarray, *, check: bool = True) -> LegGeometry:
    """Closed-form inverse kinematics (Eqs. 1-2) with every intermediate the dynamics needs.

    The lower link l_i = S_i - U_i is Eq. 1's a_li = O + p_i - a_ui; ψ_i solves Eq. 2 in the
    form d_x cos ψ + d_y sin ψ = c_i (docs/model.md, "Kinematics").

    X: (..., 6) pose. With `check`, an unreachable pose raises `OutOfReach`; without it, the
    unreachable legs hold NaN (callers inside a batch treat that as divergence).
    """
    X = np.asarray(X, dtype=float)
    R = rotation(X[..., 3:6])
    r = np.einsum("...jk,ik->...ij", R, robot.platform_joints)
    S = X[..., None, 0:3] + r
    dx, dy = S[..., 0], S[..., 1]
    dz = S[..., 2] - robot.h
    rho2 = dx * dx + dy * dy
    c = (rho2 + dz * dz + robot.a_u**2 - robot.a_l**2) / (2.0 * robot.a_u)
    margin = rho2 - c * c
    bad = ~(margin >= 0.0) | ~(rho2 > 0.0)
    if check and np.any(bad):
        _raise_out_of_reach(bad)
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(margin)
        # cos ψ, sin ψ of ψ = atan2(dy, dx) + acos(c/ρ), written without transcendentals
        cos_psi = (dx * c - dy * root) / rho2
        sin_psi = (dy * c + dx * root) / rho2
    zero = np.zeros_like(cos_psi)
    height = np.broadcast_to(robot.h, cos_psi.shape)
    U_h = robot.a_u * np.stack([cos_psi, sin_psi, zero], axis=-1)
    U = np.stack([U_h[..., 0], U_h[..., 1], height], axis=-1)
    w = robot.a_u * np.stack([-sin_psi, cos_psi, zero], axis=-1)
    l = S - U
    lw = np.einsum("...k,...k->...", l, w)
    return LegGeometry(R, r, S, U, w, U_h, l, lw, cos_psi, sin_psi, margin)


def _raise_out_of_reach(bad: np.ndarray):
    first = np.argwhere(bad.reshape(-1, 6).any(axis=-1))[0, 0]
    legs = np.flatnonzero(bad.reshape(-1, 6)[first]) + 1
    index = None if bad.ndim == 1 else tuple(int(i) for i in np.unravel_index(first, bad.shape[:-1]))
    if index is not None and len(index) == 1:
        index = index[0]
    raise OutOfReach(legs, index=index)


def inverse_kinematics(robot: Robot, X: np.ndarray) -> np.ndarray:
    """Joint angles of the pose(s), closed form (Eq. 2, "+" assembly mode).

    X: (..., 6) pose [m, m, m, rad, rad, rad] -> psi: (..., 6) [rad], each wrapped to (-π, π].
    Raises `OutOfReach` naming the leg(s) and the pose index.
    """
    geometry = leg_geometry(robot, X)
    return np.arctan2(geometry.sin_psi, geometry.cos_psi)


def twist_jacobian(geometry: LegGeometry) -> np.ndarray:
    """J_v with ψ' = J_v (O', ω), Eq. 3 in twist coordinates: row i is [l_i, r_i × l_i] / (l_i · w_i).

    geometry: of a batch of poses (...) -> (..., 6, 6) [rad/m | rad/rad].
    """
    moment = np.cross(geometry.r, geometry.l)
    return np.concatenate([geometry.l, moment], axis=-1) / geometry.lw[..., None]


def _pose_rate_map(X: np.ndarray) -> np.ndarray:
    """T = blockdiag(I3, E): twist (O', ω) = T X'. X: (..., 6) -> (..., 6, 6)."""
    T = np.zeros(X.shape[:-1] + (6, 6))
    T[..., 0:3, 0:3] = np.eye(3)
    T[..., 3:6, 3:6] = euler_rate_matrix(X[..., 3:6])
    return T


def jacobian(robot: Robot, X: np.ndarray) -> np.ndarray:
    """J with ψ' = J X' (Eq. 3). X: (..., 6) pose -> (..., 6, 6) [rad/m | rad/rad]."""
    X = np.asarray(X, dtype=float)
    return twist_jacobian(leg_geometry(robot, X)) @ _pose_rate_map(X)


def joint_acceleration_bias(geometry: LegGeometry, v: np.ndarray, omega: np.ndarray) -> tuple:
    """ψ' (Eq. 3) and the velocity-only part c of ψ'' = J_v (O'', α) + c (Eq. 4 in twist coordinates).

    From the link constraint |S_i - U_i|² = a_l² differentiated twice:
    l·(S'' - U'') + |S' - U'|² = 0 with U'' = w ψ'' - U_h ψ'².
    v, omega: (..., 3) platform velocity [m/s] and angular velocity [rad/s].
    Returns psi_d (..., 6) [rad/s], c (..., 6) [rad/s²], and S_d, l_d (..., 6, 3) [m/s].
    """
    S_d = v[..., None, :] + np.cross(omega[..., None, :], geometry.r)
    psi_d = np.einsum("...k,...k->...", geometry.l, S_d) / geometry.lw
    l_d = S_d - geometry.w * psi_d[..., None]
    centripetal = np.cross(omega[..., None, :], np.cross(omega[..., None, :], geometry.r))
    c = (
        np.einsum("...k,...k->...", geometry.l, centripetal)
        + np.einsum("...k,...k->...", geometry.l, geometry.U_h) * psi_d**2
        + np.einsum("...k,...k->...", l_d, l_d)
    ) / geometry.lw
    return psi_d, c, S_d, l_d


def jacobian_dot_xd(robot: Robot, X: np.ndarray, Xd: np.ndarray) -> np.ndarray:
    """The second-order term J' X' of ψ'' = J X'' + J' X' (Eq. 4).

    X: (..., 6) pose, Xd: (..., 6) pose rates [m/s, rad/s] -> (..., 6) [rad/s²].
    """
    X, Xd = np.asarray(X, dtype=float), np.asarray(Xd, dtype=float)
    geometry = leg_geometry(robot, X)
    omega = np.einsum("...jk,...k->...j", euler_rate_matrix(X[..., 3:6]), Xd[..., 3:6])
    _, c, _, _ = joint_acceleration_bias(geometry, Xd[..., 0:3], omega)
    alpha_from_rates = euler_rate_dot_times_rates(X[..., 3:6], Xd[..., 3:6])
    J_v = twist_jacobian(geometry)
    return c + np.einsum("...ij,...j->...i", J_v[..., 3:6], alpha_from_rates)


def forward_kinematics(
    robot: Robot, psi: np.ndarray, guess: np.ndarray | None = None, *, tol: float = 1e-13, max_iter: int = 50
) -> np.ndarray:
    """The pose whose inverse kinematics gives `psi`: Newton's method on the closed-form IK (Eq. 2).

    psi: (..., 6) joint angles [rad]; guess: (6,) or (..., 6) starting pose (default: home).
    Returns X: (..., 6). The solution is the assembly mode nearest the guess; raises
    `NotConverged` if the joint residual does not fall below `tol` [rad] in `max_iter` steps.
    """
    psi = np.asarray(psi, dtype=float)
    X = np.array(np.broadcast_to(HOME if guess is None else guess, psi.shape), dtype=float)
    for _ in range(max_iter):
        try:
            geometry = leg_geometry(robot, X)
        except OutOfReach as exc:
            raise NotConverged(f"forward kinematics left the workspace: {exc}") from exc
        residual = wrap_angle(psi - np.arctan2(geometry.sin_psi, geometry.cos_psi))
        if np.max(np.abs(residual), initial=0.0) < tol:
            return X
        J = twist_jacobian(geometry) @ _pose_rate_map(X)
        X = X + np.linalg.solve(J, residual[..., None])[..., 0]
    raise NotConverged(f"forward kinematics did not converge to {tol:g} rad in {max_iter} iterations")
