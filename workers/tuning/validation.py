"""The submission boundary: a spec is parsed, checked against the plant and completed here, once.

`validate_spec` is what `workers.submit` calls before anything is stored; the inside (the
optimiser, the worker) trusts a spec that passed it. Besides the pydantic checks of
`workers.spec.jobspec`, it builds the `sim.Scenario`s the job will run and touches their reference path,
so an unknown trajectory parameter, a bad robot override or a path out of reach is rejected with
the field that caused it, and it checks what needs the plant: τ_ref defined where the effort is
optimised, validation seeds disjoint from the tuning seeds, the job's size. It completes the spec
with what makes its run reproducible: `ga.seed`, the validation seeds of a version-2 spec that
names none, and a pareto job's hypervolume reference point. `validate_submission` also returns
the submission's warnings (`workers.tuning.path_warnings`: a path needing more than τ_max), which
the store keeps with the job.
"""

from __future__ import annotations

import math
import secrets
from collections.abc import Mapping
from typing import Any

import pydantic

import sim
from sim.names import MAX_MARGIN_DELAY_SAMPLES
from sim.path_length import check_duration

from ..errors import InvalidSpec
from ..spec.base import SEED_MAX
from ..spec.goals import default_validation_seeds
from ..spec.jobspec import MAX_DURATION, JobSpec
from ..spec.names import MARGIN_CONSTRAINTS
from ..spec.records import JobWarning
from .path_warnings import torque_warnings
from .scenarios import (
    build_scenario,
    build_validation_scenarios,
    hold_cost,
    labelled_scenarios,
    path_field,
    tuning_seeds,
)

__all__ = ["MAX_SAMPLES", "validate_spec", "validate_submission", "parse_spec", "build_scenario", "check_scenario"]

MAX_SAMPLES = 100_000_000
"""Most simulated samples a job may ask for, population × generations × samples per run × tuning
scenarios (plus the validation runs): 25 times the default job (100 × 20 × 2,000), so a typo
cannot ask for a day of compute."""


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


def _check_path_length(spec: JobSpec) -> None:
    """Refuse a path longer than MAX_DURATION before sim samples it (which would take the memory)."""
    own = [("scenario", spec.scenario.trajectory, spec.scenario.trajectory_params)]
    paths = [
        (f"robust.paths.{i}", path.trajectory, path.trajectory_params) for i, path in enumerate(spec.robust.paths or ())
    ]
    for field, kind, params in own + paths:
        try:
            check_duration(kind, params, at_most=MAX_DURATION)
        except sim.InvalidParameter as exc:
            raise InvalidSpec([(f"{field}.{exc.field}", exc.message)]) from exc


def _out_of_reach(field: str, kind: str, exc: sim.OutOfReach) -> InvalidSpec:
    """A path out of reach, named by `field` (`scenario`, `robust.paths.<i>`): its waypoints when
    a waypoint is out of reach, else its kind."""
    if exc.waypoint is not None:
        return InvalidSpec([(f"{field}.trajectory_params.waypoints", str(exc))])
    return InvalidSpec([(f"{field}.trajectory", f"{kind} path: {exc}")])


def _kind(spec: JobSpec, field: str) -> str:
    if field == "scenario":
        return spec.scenario.trajectory
    return spec.robust.paths[int(field.rsplit(".", 1)[1])].trajectory


def check_scenario(spec: JobSpec) -> sim.Scenario:
    """The spec's `sim.Scenario` with its reference path built and checked: what `validate_spec`
    checks of the scenario (path length, what sim rejects, reach), for callers that simulate it
    (the service's POST /evaluate). Raises `InvalidSpec` naming the field."""
    _check_path_length(spec)
    scenario = build_scenario(spec)
    try:
        scenario.reference  # noqa: B018 - built here, so its errors are the spec's
    except sim.OutOfReach as exc:
        raise _out_of_reach("scenario", spec.scenario.trajectory, exc) from exc
    except sim.InvalidParameter as exc:
        raise InvalidSpec([(path_field(exc.field, "scenario"), exc.message)]) from exc
    return scenario


def _checked_paths(spec: JobSpec, labelled) -> None:
    """Build every tuning scenario's reference path (a varied plant is checked for reach too) and
    check that the paths of the set have one number of samples. `labelled`: `labelled_scenarios`."""
    for field, scenario in labelled:
        try:
            scenario.reference  # noqa: B018 - built here, so its errors are the spec's
        except sim.OutOfReach as exc:
            if field == "scenario":
                raise InvalidSpec(
                    [("robust", f"a varied plant cannot follow the {spec.scenario.trajectory} path: {exc}")]
                ) from exc
            raise _out_of_reach(field, _kind(spec, field), exc) from exc
        except sim.InvalidParameter as exc:
            raise InvalidSpec([(path_field(exc.field, field), exc.message)]) from exc
    first_field, first = labelled[0]
    for field, scenario in labelled[1:]:
        if scenario.reference.t.shape[0] != first.reference.t.shape[0]:
            raise InvalidSpec(
                [
                    (
                        "robust.paths",
                        "the paths of a set must have one number of samples (the kernel batches runs of one "
                        f"length, and J sums over samples): {first_field} ({_kind(spec, first_field)}) has "
                        f"{first.reference.t.shape[0]:,}, {field} ({_kind(spec, field)}) "
                        f"{scenario.reference.t.shape[0]:,}; set scenario.duration, or each path's duration",
                    )
                ]
            )


def _check_seeds(spec: JobSpec) -> None:
    count = spec.robust.noise_seed_count
    if count is not None and spec.scenario.seed + count - 1 > SEED_MAX:
        raise InvalidSpec([("robust.noise_seed_count", f"makes seeds beyond {SEED_MAX} from scenario.seed")])
    overlap = sorted(set(spec.validation.noise_seeds or ()) & set(tuning_seeds(spec)))
    if overlap:
        seeds = ", ".join(map(str, overlap))
        raise InvalidSpec([("validation.noise_seeds", f"must be disjoint from the tuning seeds; {seeds} tune too")])


def _check_margin_constraints(spec: JobSpec, labelled) -> None:
    """A margin constraint needs every tuning scenario's linearised loop, which is checked for a
    measurement delay of at most `sim.names.MAX_MARGIN_DELAY_SAMPLES`."""
    asked = [name for name in MARGIN_CONSTRAINTS if getattr(spec.constraints, name, None) is not None]
    longest = max(scenario.delay_samples for _, scenario in labelled)
    if asked and longest > MAX_MARGIN_DELAY_SAMPLES:
        raise InvalidSpec(
            [
                (
                    f"constraints.{asked[0]}",
                    f"needs the loops' margins, computed for a measurement delay of at most {MAX_MARGIN_DELAY_SAMPLES} "
                    f"samples; the job's delay is {longest} samples (scenario.delay_samples)",
                )
            ]
        )


def _torque_ref(spec: JobSpec, nominal: sim.Scenario) -> float | None:
    """τ_ref of the effort, or None where it is undefined (τ_max infinite and no torque_ref)."""
    ref = spec.objective.torque_ref
    tau_max = nominal.robot.tau_max
    if ref is None and math.isfinite(tau_max):
        return tau_max
    return ref


def _rounded_up(value: float, digits: int = 6) -> float:
    """`value` > 0 rounded up to `digits` significant digits."""
    step = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return float(f"{math.ceil(value / step) * step:.{digits}g}")


def _completed_objective(spec: JobSpec, nominal: sim.Scenario):
    objective = spec.objective
    ref = _torque_ref(spec, nominal)
    if objective.uses_effort and ref is None:
        raise InvalidSpec(
            [("objective.torque_ref", "is required: the robot's tau_max is infinite, so the effort has no scale")]
        )
    if objective.kind != "pareto" or objective.reference_point is not None:
        return objective
    tau_max = nominal.robot.tau_max
    if not math.isfinite(tau_max):
        raise InvalidSpec(
            [("objective.reference_point", "is required: with an infinite tau_max the effort has no upper bound")]
        )
    # the hypervolume's box: J of holding the first pose, and the effort of a torque clipped at
    # τ_max on every sample and joint, the largest there is. J is rounded up to six digits: a
    # simulated J differs in its last bits between machines, and the stored spec (and its hash) must not
    point = (_rounded_up(hold_cost(nominal)), (tau_max / ref) ** 2)
    return objective.model_copy(update={"reference_point": point})


def validate_spec(spec: JobSpec | Mapping[str, Any] | str | bytes | None = None) -> JobSpec:
    """Check a spec for submission and return the spec to store: complete, with its seeds set.
    Raises `InvalidSpec` as `validate_submission` does."""
    return validate_submission(spec)[0]


def _path_labels(spec: JobSpec, labelled) -> list[tuple[str, sim.Scenario]]:
    """Each tuning scenario with what a warning calls its path and plant."""
    out = []
    for i, (field, scenario) in enumerate(labelled):
        path = f"the {_kind(spec, field)} path" + ("" if field == "scenario" else f" of {field}")
        out.append((path if len(labelled) == 1 else f"{path} (robust scenario {i + 1} of {len(labelled)})", scenario))
    return out


def validate_submission(
    spec: JobSpec | Mapping[str, Any] | str | bytes | None = None,
) -> tuple[JobSpec, list[JobWarning]]:
    """Check a spec for submission: the spec to store (complete, with its seeds set) and the
    warnings to store with it (a path whose inverse dynamics exceed τ_max; empty when none).

    Raises `InvalidSpec` naming the field for: pydantic errors (types, ranges, unknown keys, bounds
    with lo >= hi, non-finite or outside LOG10_RANGE, a gain the controller does not take, GA sizes
    out of range, a bad combination of objective, constraints, robust set and algorithm); what sim
    rejects (trajectory parameters, robot overrides, a duration that is not a whole number of
    samples or longer than the path); a path out of reach; τ_ref undefined where the effort is
    optimised; validation seeds that also tune; a job larger than MAX_SAMPLES simulated samples.
    """
    spec = parse_spec(spec)
    nominal = check_scenario(spec)
    if spec.spec_version >= 2 and spec.validation.noise_seeds is None:
        seeds = default_validation_seeds(tuning_seeds(spec))
        spec = spec.model_copy(update={"validation": spec.validation.model_copy(update={"noise_seeds": seeds})})
    _check_seeds(spec)
    labelled = labelled_scenarios(spec)
    _checked_paths(spec, labelled)
    _check_margin_constraints(spec, labelled)
    # the tuning paths share one length (checked above); the validation runs on the nominal path
    samples, nominal_samples = labelled[0][1].reference.t.shape[0], nominal.reference.t.shape[0]
    validation = len(build_validation_scenarios(spec))
    runs = spec.ga.population * len(labelled) + validation
    work = (spec.ga.population * len(labelled) * samples + validation * nominal_samples) * spec.ga.generations
    if work > MAX_SAMPLES:
        per_run = f"{samples}" if samples == nominal_samples else f"{samples} (validation: {nominal_samples})"
        raise InvalidSpec(
            [
                (
                    "ga",
                    f"(population × scenarios + validation seeds) × generations × samples = {runs} × "
                    f"{spec.ga.generations} × {per_run} = {work:.3g} simulated samples, more than the limit "
                    f"{MAX_SAMPLES:.3g}",
                )
            ]
        )
    updates = {"objective": _completed_objective(spec, nominal)}
    if spec.ga.seed is None:
        updates["ga"] = spec.ga.model_copy(update={"seed": secrets.randbelow(2**32)})
    return spec.model_copy(update=updates), torque_warnings(_path_labels(spec, labelled))
