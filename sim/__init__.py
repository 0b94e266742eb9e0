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

import importlib

# Each public name and the module that holds it. Names load on first use, so a client that needs
# only `sim.names` (the CLI's help, the job spec's enums) does not import numpy, scipy or numba.
_HOMES = {
    "CONTROLLERS": "names",
    "ENGINES": "names",
    "FEEDFORWARD": "names",
    "FIC_FORMS": "names",
    "TRAJECTORIES": "names",
    "gain_names": "names",
    "InvalidParameter": "errors",
    "NotConverged": "errors",
    "OutOfReach": "errors",
    "SimError": "errors",
    "Robot": "robot",
    "HOME": "kinematics",
    "forward_kinematics": "kinematics",
    "inverse_kinematics": "kinematics",
    "jacobian": "kinematics",
    "jacobian_dot_xd": "kinematics",
    "rotation": "kinematics",
    "forward_dynamics": "dynamics",
    "gravity_torque": "dynamics",
    "inverse_dynamics": "dynamics",
    "kinetic_energy": "dynamics",
    "mass_matrix": "dynamics",
    "potential_energy": "dynamics",
    "Trajectory": "trajectories",
    "make_trajectory": "trajectories",
    "divergence_penalty": "cost",
    "Result": "scenario",
    "Scenario": "scenario",
    "Series": "scenario",
    "evaluate": "simulate",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str):
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
