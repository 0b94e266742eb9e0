"""The named types of the job spec and the records: one JSON schema per concept, wherever it appears.

Each is a `TypeAliasType`, which pydantic writes once under its name (`$defs`, or the OpenAPI
document's `components/schemas`) and references everywhere else, so that a client generated from
the document has one `Controller` enum, one `Gains` map, one `RobotOverrides`, and a job's stored
spec, its result's gains and its engine are the very types it posts back. Validation is that of
the aliased type: naming a type changes no accepted value and no stored JSON.

`RobotOverrides` and `TrajectoryParams` keep their loose validation (a number, a 6-vector or a
3×3 matrix per key: `sim` checks each field and names it), but their schemas list the fields with
their types and units, so that a client can type them; `{}` stays valid for both.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, WithJsonSchema
from pydantic_core import PydanticCustomError
from typing_extensions import TypeAliasType

from sim.names import (
    CONTROLLERS,
    ENGINES,
    FEEDFORWARD,
    FIC_FORMS,
    MAX_WAYPOINTS,
    PATH_KINDS,
    PATH_PARAMETERS,
    TRAJECTORIES,
    ParameterRange,
    path_kinds_taking,
)

from .base import Number
from .jsonable import excerpt

__all__ = [
    "Controller",
    "Trajectory",
    "Engine",
    "Feedforward",
    "FicForm",
    "Gain",
    "Gains",
    "GAIN_MAX",
    "Ranged",
    "ROBOT_FIELDS",
    "TRAJECTORY_PARAMETERS",
    "Value",
    "RobotOverrides",
    "TrajectoryParams",
]

Controller = TypeAliasType("Controller", Literal[CONTROLLERS])
Trajectory = TypeAliasType("Trajectory", Literal[TRAJECTORIES])
Engine = TypeAliasType("Engine", Literal[ENGINES])
Feedforward = TypeAliasType("Feedforward", Literal[FEEDFORWARD])
FicForm = TypeAliasType("FicForm", Literal[FIC_FORMS])

GAIN_MAX = 1e12
"""Largest gain [SI]: 10 ** the top of a bound's log10 range (`workers.spec.jobspec.LOG10_RANGE`)."""

Gain = Annotated[Number, Field(ge=0.0, le=GAIN_MAX, allow_inf_nan=False)]
Gains = TypeAliasType(
    "Gains",
    Annotated[
        dict[str, Annotated[list[Gain], Field(min_length=6, max_length=6)]],
        Field(description="gain name -> six per-joint SI values, joints 1…6 (e.g. K_P [N·m/rad])"),
    ],
)
"""A set of gains, name -> six per-joint SI values: what a job's result, history, progress and
front hold and what /evaluate and /jobs/{id}/reevaluate take."""


class Ranged(ParameterRange):
    """A robot field or a path parameter (`sim.names.ParameterRange`: its shape, () a number,
    (6,) a 6-vector, (3, 3) a matrix or its three diagonal values; its sane range; what it is), as
    the spec describes it in its JSON schema and checks it. What a field must also be (a positive
    definite inertia, a path in reach) is sim's check."""

    __slots__ = ()

    def schema(self) -> dict[str, Any]:
        number: dict[str, Any] = {"type": "integer" if self.integer else "number", "maximum": self.high}
        number["exclusiveMinimum" if self.open_low else "minimum"] = self.low
        if self.shape == ():
            return {**number, "description": self.meaning}
        if self.shape == (6,):
            return {**_vector(6, number), "description": self.meaning}
        if self.shape == (-1, 7):  # rows of seven: the waypoints
            rows = {"type": "array", "items": _vector(7, number), "minItems": 2, "maxItems": MAX_WAYPOINTS}
            return {**rows, "description": self.meaning}
        return {"anyOf": [_vector(3, _vector(3, number)), _vector(3, number)], "description": self.meaning}

    def admits(self, value: Any) -> bool:
        """Whether every number in `value` (a number or nested lists of them) is in the range."""
        if isinstance(value, list):
            return all(self.admits(item) for item in value)
        above = value > self.low if self.open_low else value >= self.low
        return above and value <= self.high


def _vector(size: int, item: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": item, "minItems": size, "maxItems": size}


_LENGTH = 100.0  # [m] no hexarot, nor any of its paths, is larger
_MASS = 1e6  # [kg], [kg·m²]

ROBOT_FIELDS: dict[str, Ranged] = {
    "a_u": Ranged((), 1e-3, _LENGTH, "arm length [m] (default 0.63)"),
    "a_l": Ranged((), 1e-3, _LENGTH, "lower link length [m] (default 0.728)"),
    "h": Ranged((6,), 1e-3, _LENGTH, "heights of the arms' planes of rotation, joints 1…6 [m]"),
    "s_1": Ranged((), 1e-3, _LENGTH, "circumradius of the platform triangle [m] (default 0.774)"),
    "s_2": Ranged((), 1e-3, _LENGTH, "spacing of the two joints of one vertex pair [m], below √3·s_1 (default 0.06)"),
    "m_p": Ranged((), 1e-3, _MASS, "platform mass [kg] (default 100)"),
    "platform_inertia": Ranged(
        (3, 3),
        -_MASS,
        _MASS,
        "inertia about the platform centroid in {P} [kg·m²]: a symmetric positive definite 3×3 matrix, "
        "or its three diagonal values (default diag(15, 15, 30))",
    ),
    "m_u": Ranged((), 1e-3, _MASS, "arm mass [kg] (default 10)"),
    "J_m": Ranged((), 0.0, _MASS, "rotor inertia [kg·m²] (default 0.5)"),
    "m_l": Ranged((), 1e-3, _MASS, "lower link mass [kg] (default 5)"),
    "b": Ranged((), 0.0, 1e6, "viscous friction [N·m·s/rad] (default 0)"),
    "tau_max": Ranged((), 0.0, 1e9, "torque limit [N·m] (default 2000)", open_low=True),
    "g": Ranged((), 0.0, 100.0, "gravitational acceleration along -z of {W} [m/s²] (default 9.81)"),
    "coulomb": Ranged((), 0.0, 1e6, "Coulomb friction τ_c [N·m] of b ψ' + τ_c tanh(ψ'/v) (default 0: none)"),
    "coulomb_velocity": Ranged(
        (), 0.0, 1e3, "the Coulomb term's smoothing velocity v [rad/s], at least RK4's limit (default 0.05)", True
    ),
    "actuator_time_constant": Ranged(
        (), 0.0, 10.0, "T [s] of a first-order lag on the commanded torque (default 0: none)"
    ),
}
"""The fields of `sim.Robot` a spec may override (a test checks that they are the robot's fields)."""


def _default(kind: str, value) -> str:
    # None: the kind derives it (the waypoints' duration is their last time)
    return "its last waypoint's time" if value is None and kind == "waypoints" else f"{value:g}"


def _path_parameter(name: str, parameter: ParameterRange) -> Ranged:
    """A path parameter as the spec checks and describes it: the kinds that take it, and its default
    where it is a number (the same in every kind, or per kind)."""
    kinds = path_kinds_taking(name)
    taken_by = "every kind" if kinds == tuple(PATH_KINDS) else ", ".join(kinds)
    defaults = {kind: PATH_KINDS[kind][name] for kind in kinds}
    described = f"{taken_by}: {parameter.meaning}"
    if parameter.shape == ():
        # the first kind's default plainly, the other kinds' where theirs differs: "(default 2; random 10)"
        first = defaults[kinds[0]]
        others = [f"{kind} {_default(kind, value)}" for kind, value in defaults.items() if value != first]
        described += f" (default {'; '.join([_default(kinds[0], first), *others])})"
    return Ranged(parameter.shape, parameter.low, parameter.high, described, parameter.open_low, parameter.integer)


TRAJECTORY_PARAMETERS: dict[str, Ranged] = {
    name: _path_parameter(name, parameter) for name, parameter in PATH_PARAMETERS.items()
}
"""Every trajectory's parameters, as `sim.names` defines them."""

_KINDS_TAKE = "; ".join(f"{kind}: {', '.join(parameters)}" for kind, parameters in PATH_KINDS.items())


def _object(title: str, fields: dict[str, Ranged], description: str) -> dict[str, Any]:
    return {
        "type": "object",
        "title": title,
        "description": description,
        "properties": {name: field.schema() for name, field in fields.items()},
        "additionalProperties": False,
    }


def _in_range(fields: dict[str, Ranged]):
    def check(values: dict[str, Any]) -> dict[str, Any]:
        for key, value in values.items():
            field = fields.get(key)
            if field is not None and not field.admits(value):
                opening = "(" if field.open_low else "["
                raise PydanticCustomError(
                    "out_of_range",
                    f"must be in {opening}{{lo}}, {{hi}}], got {{value}}",
                    {"key": key, "lo": field.low, "hi": field.high, "value": value},
                )
        return values

    return AfterValidator(check)


def _json_value(value: Any) -> Any:
    """A finite number, a list of them (a 6-vector) or a list of such lists (a 3×3 matrix)."""

    def number(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    ok = number(value) or (
        isinstance(value, list)
        and (all(number(v) for v in value) or all(isinstance(v, list) and all(number(w) for w in v) for v in value))
    )
    if not ok:
        raise PydanticCustomError(
            "json_number",
            "must be a finite number, a list of numbers or a list of lists of numbers, got {value}",
            {"value": excerpt(value)[0]},  # a short excerpt: the value may be megabytes, or nested deep
        )
    return value


# a trajectory parameter or a robot field as JSON gives it; sim checks its name, shape and range
Value = Annotated[Any, AfterValidator(_json_value)]

RobotOverrides = TypeAliasType(
    "RobotOverrides",
    Annotated[
        dict[str, Value],
        _in_range(ROBOT_FIELDS),
        WithJsonSchema(
            _object(
                "RobotOverrides",
                ROBOT_FIELDS,
                "Overrides of the default robot's fields (sim.Robot), SI units; every field is optional and "
                '`{}` is the default robot. Example: `{"m_p": 120.0, "b": 5.0}`.',
            )
        ),
    ],
)

TrajectoryParams = TypeAliasType(
    "TrajectoryParams",
    Annotated[
        dict[str, Value],
        _in_range(TRAJECTORY_PARAMETERS),
        WithJsonSchema(
            _object(
                "TrajectoryParams",
                TRAJECTORY_PARAMETERS,
                "The path's parameters, SI units with angles in rad, each optional (`{}`: the kind's defaults) "
                "but the waypoints kind's rows. "
                f"A kind takes only its own: {_KINDS_TAKE}. "
                'Examples: spiral `{"radius": 0.04, "turns": 2}`; sine '
                '`{"frequency": 1.5, "amplitude": [0.02, 0.02, 0.02, 0, 0, 0]}`; square `{"edge": 0.1}`; '
                'random `{"seed": 7, "cutoff": 2.0}`; waypoints '
                '`{"waypoints": [[0, 0, 0, 0.85, 0, 0, 0], [1.0, 0.05, 0, 0.85, 0, 0, 0]]}`.',
            )
        ),
    ],
)
