"""The hexarot plant: kinematics, rigid-body dynamics, controllers, trajectories and the cost.

Conventions (one page for the whole package; every docstring refers to it):
- SI units everywhere: m, rad, kg, s, N·m. Degrees only in e_MS (deg², Eq. 13) and at the edges.
- A pose X is (x, y, z, roll, pitch, yaw) [m, m, m, rad, rad, rad] of the platform centroid in
  the world frame, R = Rz(yaw) Ry(pitch) Rx(roll); X' holds the Euler-angle rates.
- Arrays carry any leading batch shape before the last axis: X (..., 6), J (..., 6, 6).
  A population is the first axis: gains and per-individual figures (N, 6) or (N,);
  time series (T, N, 6).
- A `Robot` is immutable; per-run state lives in arrays apart from it.
- Errors for bad input are `SimError` subclasses, which are `ValueError`s.
"""

from .controllers import CONTROLLERS, FIC_FORMS, gain_names
from .cost import divergence_penalty
from .dynamics import (
    forward_dynamics,
    gravity_torque,
    inverse_dynamics,
    kinetic_energy,
    mass_matrix,
    potential_energy,
)
from .errors import InvalidParameter, NotConverged, OutOfReach, SimError
from .kinematics import HOME, forward_kinematics, inverse_kinematics, jacobian, jacobian_dot_xd, rotation
from .robot import Robot
from .simulate import ENGINES, FEEDFORWARD, Result, Scenario, Series, evaluate
from .trajectories import TRAJECTORIES, Trajectory, make_trajectory

__all__ = [
    "CONTROLLERS",
    "ENGINES",
    "FEEDFORWARD",
    "FIC_FORMS",
    "HOME",
    "TRAJECTORIES",
    "InvalidParameter",
    "NotConverged",
    "OutOfReach",
    "Result",
    "Robot",
    "Scenario",
    "Series",
    "SimError",
    "Trajectory",
    "divergence_penalty",
    "evaluate",
    "forward_dynamics",
    "forward_kinematics",
    "gain_names",
    "gravity_torque",
    "inverse_dynamics",
    "inverse_kinematics",
    "jacobian",
    "jacobian_dot_xd",
    "kinetic_energy",
    "make_trajectory",
    "mass_matrix",
    "potential_energy",
    "rotation",
]
