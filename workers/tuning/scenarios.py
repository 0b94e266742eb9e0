"""The `sim.Scenario`s of a spec: its own (nominal) one, the robust tuning set and the validation set.

The tuning set is `robust`'s product of paths, noise seeds, payload factors and frictions, in that
order (`RobustSpec.combinations` for one path; `robust.paths` null: the scenario's own path alone);
a job without `robust` has one scenario, the nominal one, built exactly as a version-1 job's. Each
path of `robust.paths` replaces the scenario's two path fields; the rest of the scenario (its
duration, sample time, noise, plant) applies to every path. A varied plant keeps the nominal
robot as the feedforward's model (or the spec's `model_robot`), so the controller does not know the
change; it keeps the nominal plant's Coulomb friction and actuator lag, and every scenario has the
spec's encoder and delay. The validation set is the nominal scenario (its own path, the nominal
plant) with each validation seed.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping
from typing import Any

import numpy as np

import sim
from sim.cost import sample_cost

from ..errors import InvalidSpec
from ..spec.goals import PathSpec
from ..spec.jobspec import JobSpec

__all__ = [
    "build_scenario",
    "build_scenarios",
    "build_validation_scenarios",
    "labelled_scenarios",
    "path_field",
    "tuning_paths",
    "tuning_seeds",
    "hold_cost",
]


def _robot(overrides: Mapping[str, Any], field: str) -> sim.Robot:
    try:
        return _robot_of(json.dumps(overrides, sort_keys=True, allow_nan=False))
    except sim.InvalidParameter as exc:
        raise InvalidSpec([(f"{field}.{exc.field}", exc.message)]) from exc


@functools.lru_cache(maxsize=32)
def _robot_of(overrides: str) -> sim.Robot:
    # a robot is immutable (frozen, read-only arrays), and building one (checking its inertias)
    # costs half a millisecond: a spec's three scenarios, and the submissions of the same plant,
    # share it. Keyed by the overrides' JSON (a spec's are JSON already); a rejected one is not kept
    return sim.Robot.from_dict(json.loads(overrides))


def _scenario(
    spec: JobSpec,
    *,
    seed: int,
    robot: sim.Robot,
    model_robot: sim.Robot | None,
    path: PathSpec | None = None,
    field: str = "scenario",
) -> sim.Scenario:
    """The scenario on `path` (None: the scenario's own); `field`: where sim's errors of the path's
    fields are reported (`robust.paths.<i>` for a path of the set)."""
    s = spec.scenario
    own = path is None
    try:
        return sim.Scenario(
            controller=spec.controller,
            trajectory=s.trajectory if own else path.trajectory,
            trajectory_params=s.trajectory_params if own else path.trajectory_params,
            duration=s.duration,
            noise_std=s.noise_std,
            seed=seed,
            encoder_resolution=s.encoder_resolution,
            delay_samples=s.delay_samples,
            sample_time=s.sample_time,
            engine=s.engine,
            feedforward=s.feedforward,
            fic_form=s.fic_form,
            robot=robot,
            model_robot=model_robot,
            torque_ref=spec.objective.torque_ref,
        )
    except sim.InvalidParameter as exc:
        raise InvalidSpec([(f"{path_field(exc.field, field)}", exc.message)]) from exc


def path_field(sim_field: str, field: str) -> str:
    """The spec's field of a sim error: a path's own fields under `field` (`scenario`, or
    `robust.paths.<i>` for a path of the set), the rest of the scenario's under `scenario`."""
    if sim_field.split(".")[0] in ("trajectory", "trajectory_params"):
        return f"{field}.{sim_field}"
    return f"scenario.{sim_field}"


def _plants(spec: JobSpec) -> tuple[sim.Robot, sim.Robot | None]:
    """The nominal plant and the spec's feedforward model (None: the plant itself)."""
    s = spec.scenario
    robot = _robot(s.robot, "scenario.robot")
    model = None if s.model_robot is None else _robot(s.model_robot, "scenario.model_robot")
    return robot, model


def build_scenario(spec: JobSpec) -> sim.Scenario:
    """The spec's own scenario: its seed on its plant. Raises `InvalidSpec` (with the spec's
    field) for what sim rejects. The reference path is not built here (it is lazy in
    `sim.Scenario`); `workers.tuning.validation.check_scenario` builds it."""
    robot, model = _plants(spec)
    return _scenario(spec, seed=spec.scenario.seed, robot=robot, model_robot=model)


def tuning_seeds(spec: JobSpec) -> tuple[int, ...]:
    """The noise seeds of the tuning scenarios."""
    return spec.robust.seeds(spec.scenario.seed)


def tuning_paths(spec: JobSpec) -> list[tuple[str, PathSpec | None]]:
    """(the field that names it, the path; None: the scenario's own) of each path of the tuning set."""
    if spec.robust.paths is None:
        return [("scenario", None)]
    return [(f"robust.paths.{i}", path) for i, path in enumerate(spec.robust.paths)]


def build_scenarios(spec: JobSpec) -> tuple[sim.Scenario, ...]:
    """The tuning scenarios, in the order of the scenario set (what `scenario_costs` lists): each
    path of `tuning_paths`, and on each the combinations of `RobustSpec.combinations`."""
    return tuple(scenario for _, scenario in labelled_scenarios(spec))


def labelled_scenarios(spec: JobSpec) -> list[tuple[str, sim.Scenario]]:
    """`build_scenarios`, each with the field of its path (`scenario` or `robust.paths.<i>`)."""
    if spec.robust.is_nominal:
        return [("scenario", build_scenario(spec))]
    return [(field, scenario) for field, path in tuning_paths(spec) for scenario in _path_scenarios(spec, path, field)]


def _path_scenarios(spec: JobSpec, path: PathSpec | None, field: str) -> list[sim.Scenario]:
    nominal, model = _plants(spec)
    out = []
    for seed, payload, friction in spec.robust.combinations(spec.scenario.seed, nominal.b):
        plant = nominal
        if payload != 1.0:
            plant = plant.replace(m_p=nominal.m_p * payload, platform_inertia=nominal.platform_inertia * payload)
        if friction != nominal.b:
            plant = plant.replace(b=friction)
        # the feedforward believes the nominal plant (or the spec's model), not the varied one
        believed = model if model is not None or plant is nominal else nominal
        try:
            out.append(_scenario(spec, seed=seed, robot=plant, model_robot=believed, path=path, field=field))
        except InvalidSpec as exc:
            if friction == nominal.b:
                raise
            # the nominal plant passed: a friction of the set made the Coulomb term too stiff for RK4
            errors = [
                ("robust.viscous_friction", f"{friction:g} N·m·s/rad: {name}: {message}")
                for name, message in exc.errors
            ]
            raise InvalidSpec(errors) from exc
    return out


def build_validation_scenarios(spec: JobSpec) -> tuple[sim.Scenario, ...]:
    """The nominal plant with each validation seed (none when validation is off or not yet drawn)."""
    seeds = spec.validation.noise_seeds or ()
    nominal, model = _plants(spec)
    return tuple(_scenario(spec, seed=seed, robot=nominal, model_robot=model) for seed in seeds)


def hold_cost(scenario: sim.Scenario) -> float:
    """J (Eq. 12) of a robot that holds its first pose for the whole path [SI]: the cost of doing
    nothing, the default J of a pareto job's hypervolume reference point."""
    prepared = scenario.prepared
    joint = prepared.psi_ref - prepared.psi_ref[0]
    pose = prepared.X_ref - prepared.X_ref[0]
    return float(np.sum(sample_cost(joint, pose)))
