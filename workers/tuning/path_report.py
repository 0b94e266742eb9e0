"""A path checked before it is submitted: what a job's submission would say of it, and its figures.

`check_path(spec)` takes a spec (its scenario: path, sample time, duration, plant) and answers a
`PathReport`: the refusals a submission of it would meet (the path's parameters, its reach: the
first waypoint, or sample, out of reach, with its time and legs), its warnings (the inverse
dynamics above τ_max, `workers.tuning.path_warnings`), its duration and peak speeds, and a
preview of the sampled path to draw. `hexarot-tune path check` and the service's `POST
/paths/check` answer with it, so the command line, the dashboard and a submission agree.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict

import sim
from sim.kinematics import euler_rate_matrix, jacobian
from sim.path_length import check_duration

from ..errors import InvalidSpec
from ..spec.jobspec import MAX_DURATION, JobSpec
from ..spec.records import JobWarning
from .path_warnings import peak_torque, torque_warnings
from .validation import build_scenario, check_scenario, parse_spec

__all__ = ["PREVIEW_SAMPLES", "PathProblem", "PathPreview", "PathReport", "check_path"]

PREVIEW_SAMPLES = 1000
"""Most samples of the preview (a 60 s path has 60,000): enough to draw, little to send."""


class _Record(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PathProblem(_Record):
    """What a submission would refuse: `field` of the spec (dotted) and `message`."""

    field: str
    message: str


class PathPreview(_Record):
    """Every n-th sample of the path, at most PREVIEW_SAMPLES and the last one: t (P,) [s]; X (P, 6)
    pose [m, m, m, rad, rad, rad]."""

    t: list[float]
    X: list[list[float]]


class PathReport(_Record):
    """A path as a job would simulate it.

    ok: a submission would accept it (no `errors`); errors: what it would refuse, each naming its
    field; warnings: what it would store with the job (`JobWarning`s: a peak torque above τ_max);
    waypoints: the rows [t, x, y, z, roll, pitch, yaw] [s, m, m, m, rad, rad, rad] of a waypoints
    path (null for the other kinds); duration [s] and samples: the span simulated; peak_speed
    [m/s], peak_acceleration [m/s²]: of the platform's centre; peak_angular_rate [rad/s]: of its
    angular velocity; peak_joint_speed [rad/s], the fastest actuator, and peak_torque [N·m], the
    largest inverse-dynamics torque (its joint 1…6 and time [s]), null when the path is out of
    reach; tau_max [N·m] of the plant (null: unlimited); preview: the path to draw (null when
    its parameters are refused)."""

    ok: bool
    errors: list[PathProblem]
    warnings: list[JobWarning]
    waypoints: list[list[float]] | None
    duration: float | None
    samples: int | None
    peak_speed: float | None
    peak_acceleration: float | None
    peak_angular_rate: float | None
    peak_joint_speed: float | None
    peak_torque: float | None
    peak_torque_joint: int | None
    peak_torque_time: float | None
    tau_max: float | None
    preview: PathPreview | None


def _preview(path: sim.Trajectory) -> PathPreview:
    step = max(1, math.ceil(path.t.shape[0] / PREVIEW_SAMPLES))
    index = np.unique(np.r_[np.arange(0, path.t.shape[0], step), path.t.shape[0] - 1])
    return PathPreview(t=path.t[index].tolist(), X=path.X[index].tolist())


def _built(spec: JobSpec) -> tuple[sim.Scenario | None, sim.Trajectory | None, list[PathProblem]]:
    """(the scenario and its path when reachable, the path sampled even when out of reach, the
    path's refusals). Raises `InvalidSpec` for the rest of the scenario (a bad robot override)."""
    build_scenario(spec)  # the plant and the scenario's own fields: not the path's faults, the request's
    try:
        return check_scenario(spec), None, []
    except InvalidSpec as exc:
        problems = [PathProblem(field=field, message=message) for field, message in exc.errors]
    s = spec.scenario
    try:  # sampled without the reach check, so that a path leaving the workspace can be drawn
        check_duration(s.trajectory, s.trajectory_params, at_most=MAX_DURATION)  # never a path too long to sample
        path = sim.make_trajectory(s.trajectory, sample_time=s.sample_time, **s.trajectory_params)
        return None, path.head(s.duration) if s.duration is not None else path, problems
    except (sim.InvalidParameter, ValueError):
        return None, None, problems


def check_path(spec: JobSpec | Mapping[str, Any]) -> PathReport:
    """The `PathReport` of the scenario of `spec` (a `JobSpec` or its JSON fields). Raises
    `InvalidSpec` for a spec that does not parse or a scenario whose other fields a submission
    refuses (a robot override); the path's own faults (its parameters, its reach) are its `errors`."""
    spec = parse_spec(spec)
    scenario, unreachable, errors = _built(spec)
    path = scenario.reference if scenario is not None else unreachable
    robot = scenario.robot if scenario is not None else None
    plant = build_scenario(spec).robot
    tau_max = plant.tau_max if math.isfinite(plant.tau_max) else None
    figures: dict[str, Any] = dict.fromkeys(
        ("peak_speed", "peak_acceleration", "peak_angular_rate", "peak_joint_speed", "peak_torque")
    ) | {"peak_torque_joint": None, "peak_torque_time": None}
    if path is not None:
        omega = np.einsum("kij,kj->ki", euler_rate_matrix(path.X[:, 3:]), path.Xd[:, 3:])
        figures |= {
            "peak_speed": float(np.linalg.norm(path.Xd[:, :3], axis=1).max()),
            "peak_acceleration": float(np.linalg.norm(path.Xdd[:, :3], axis=1).max()),
            "peak_angular_rate": float(np.linalg.norm(omega, axis=1).max()),
        }
    warnings = []
    if robot is not None:
        psi_d = np.einsum("kij,kj->ki", jacobian(robot, path.X), path.Xd)
        torque, joint, time = peak_torque(scenario)
        figures |= {
            "peak_joint_speed": float(np.abs(psi_d).max()),
            "peak_torque": torque,
            "peak_torque_joint": joint,
            "peak_torque_time": time,
        }
        warnings = torque_warnings([(f"the {spec.scenario.trajectory} path", scenario)])
    params = spec.scenario.trajectory_params
    return PathReport(
        ok=not errors,
        errors=errors,
        warnings=warnings,
        waypoints=params.get("waypoints") if spec.scenario.trajectory == "waypoints" else None,
        duration=None if path is None else path.duration,
        samples=None if path is None else int(path.t.shape[0]),
        tau_max=tau_max,
        preview=None if path is None else _preview(path),
        **figures,
    )
