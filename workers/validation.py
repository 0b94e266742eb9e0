"""The submission boundary: a spec is parsed, checked against the plant and completed here, once.

`validate_spec` is what `workers.submit` calls before anything is stored; the inside (the GA, the
worker) trusts a spec that passed it. Besides the pydantic checks of `workers.spec`, it builds the
`sim.Scenario` the job will run and touches its reference path, so an unknown trajectory
parameter, a bad robot override or a path out of reach is rejected with the field that caused it.
"""

from __future__ import annotations

import secrets
from collections.abc import Mapping
from typing import Any

import pydantic

import sim
from sim.trajectories import check_duration

from .errors import InvalidSpec
from .spec import MAX_DURATION, JobSpec

__all__ = ["MAX_SAMPLES", "validate_spec", "parse_spec", "build_scenario", "check_scenario"]

MAX_SAMPLES = 100_000_000
"""Most simulated samples a job may ask for, population × generations × samples per run: 25 times
the default job (100 × 20 × 2,000), so a typo cannot ask for a day of compute."""


def parse_spec(spec: JobSpec | Mapping[str, Any] | str | bytes | None) -> JobSpec:
    """A `JobSpec` from a spec, a mapping of its JSON fields or JSON text (None: the default job).

    Raises `InvalidSpec` naming each offending field.
    """
    if isinstance(spec, JobSpec):
        return spec
    try:
        if spec is None:
            return JobSpec()
        if isinstance(spec, (str, bytes)):
            return JobSpec.model_validate_json(spec)
        if isinstance(spec, Mapping):
            return JobSpec.model_validate(dict(spec))
    except pydantic.ValidationError as exc:
        raise InvalidSpec.from_pydantic(exc) from exc
    raise InvalidSpec([("", f"a job spec must be a JobSpec, a mapping or JSON text, got {type(spec).__name__}")])


def _robot(overrides: Mapping[str, Any], field: str) -> sim.Robot:
    try:
        return sim.Robot.from_dict(overrides)
    except sim.InvalidParameter as exc:
        raise InvalidSpec([(f"{field}.{exc.field}", exc.message)]) from exc


def build_scenario(spec: JobSpec) -> sim.Scenario:
    """The `sim.Scenario` of a spec. Raises `InvalidSpec` (with the spec's field) for what sim rejects.

    The reference path is not built here (it is lazy in `sim.Scenario`); `validate_spec` builds it.
    """
    s = spec.scenario
    robot = _robot(s.robot, "scenario.robot")
    model_robot = None if s.model_robot is None else _robot(s.model_robot, "scenario.model_robot")
    try:
        return sim.Scenario(
            controller=spec.controller,
            trajectory=s.trajectory,
            trajectory_params=s.trajectory_params,
            duration=s.duration,
            noise_std=s.noise_std,
            seed=s.seed,
            sample_time=s.sample_time,
            engine=s.engine,
            feedforward=s.feedforward,
            fic_form=s.fic_form,
            robot=robot,
            model_robot=model_robot,
        )
    except sim.InvalidParameter as exc:
        raise InvalidSpec([(f"scenario.{exc.field}", exc.message)]) from exc


def _check_path_length(spec: JobSpec) -> None:
    """Refuse a path longer than MAX_DURATION before sim samples it (which would take the memory)."""
    try:
        check_duration(spec.scenario.trajectory, spec.scenario.trajectory_params, at_most=MAX_DURATION)
    except sim.InvalidParameter as exc:
        raise InvalidSpec([(f"scenario.{exc.field}", exc.message)]) from exc


def check_scenario(spec: JobSpec) -> sim.Scenario:
    """The spec's `sim.Scenario` with its reference path built and checked: what `validate_spec`
    checks of the scenario (path length, what sim rejects, reach), for callers that simulate it
    (the service's POST /evaluate). Raises `InvalidSpec` naming the field."""
    _check_path_length(spec)
    scenario = build_scenario(spec)
    try:
        scenario.reference  # noqa: B018 - built here, so its errors are the spec's
    except sim.OutOfReach as exc:
        raise InvalidSpec([("scenario.trajectory", f"{spec.scenario.trajectory} path: {exc}")]) from exc
    except sim.InvalidParameter as exc:
        raise InvalidSpec([(f"scenario.{exc.field}", exc.message)]) from exc
    return scenario


def validate_spec(spec: JobSpec | Mapping[str, Any] | str | bytes | None = None) -> JobSpec:
    """Check a spec for submission and return the spec to store: complete, with `ga.seed` set.

    Raises `InvalidSpec` naming the field for: pydantic errors (types, ranges, unknown keys, bounds
    with lo >= hi, non-finite or outside LOG10_RANGE, a gain the controller does not take, GA sizes
    out of range); what sim rejects (trajectory parameters, robot overrides, a duration that is not
    a whole number of samples or longer than the path); a path out of reach; a job larger than
    MAX_SAMPLES simulated samples.
    """
    spec = parse_spec(spec)
    samples = check_scenario(spec).reference.t.shape[0]
    work = spec.ga.population * spec.ga.generations * samples
    if work > MAX_SAMPLES:
        raise InvalidSpec(
            [
                (
                    "ga",
                    f"population × generations × samples = {spec.ga.population} × {spec.ga.generations} × {samples} "
                    f"= {work:.3g} simulated samples, more than the limit {MAX_SAMPLES:.3g}",
                )
            ]
        )
    if spec.ga.seed is None:
        spec = spec.model_copy(update={"ga": spec.ga.model_copy(update={"seed": secrets.randbelow(2**32)})})
    return spec
