"""A robot from the command line (`submit --robot FILE`) and the robot's torque limit as a job's
spec states it.

The file is what `sim.Robot.load` reads: the robot's fields (`a_u`, `h`, `m_p`, `tau_max`, `b`,
`coulomb`, …, SI units) at the top level or under `[robot]`, in TOML or JSON. It is read here
with the standard library only, without the plant: the fields go into the spec's
`scenario.robot`, and the service checks them (an unknown field, a bad shape or a value out of
range is a 422 that names `scenario.robot.FIELD`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .errors import SpecInputError

__all__ = ["DEFAULT_TAU_MAX", "read_robot_file", "tau_max", "custom_robot"]

DEFAULT_TAU_MAX = 2000.0
"""[N·m] the default robot's torque limit (`sim.Robot.default().tau_max`; a test checks they agree),
for the client commands, which load no plant."""


def _finite(value: Any) -> bool:
    if isinstance(value, list):
        return all(_finite(item) for item in value)
    return not isinstance(value, float) or math.isfinite(value)


def read_robot_file(path: Path) -> dict:
    """The robot fields of a TOML or JSON robot file, as the spec's `scenario.robot` takes them."""
    from .spec_input import read_spec_file  # deferred for start-up speed: only `submit --robot` reads one

    document = read_spec_file(path, what="robot file")
    fields = document.get("robot", document)
    if not isinstance(fields, dict):
        raise SpecInputError(f"the robot file {path}: [robot] must be a table of fields, not {type(fields).__name__}")
    if not fields:
        raise SpecInputError(f"the robot file {path} holds no field (e.g. tau_max = 1500.0, at the top or in [robot])")
    for name, value in fields.items():
        if not _finite(value):  # JSON has no inf or nan, so the spec cannot carry them
            raise SpecInputError(f"the robot file {path}: {name} must be finite, got {value!r}")
    return fields


def tau_max(spec: Mapping[str, Any]) -> float:
    """[N·m] the torque limit of the robot a job's spec simulates (its override, else the default's)."""
    robot = (spec.get("scenario") or {}).get("robot") or {}
    value = robot.get("tau_max", DEFAULT_TAU_MAX)
    return float(value) if isinstance(value, (int, float)) else DEFAULT_TAU_MAX


def custom_robot(spec: Mapping[str, Any]) -> bool:
    """Whether a job's plant or its feedforward's model differs from the default robot."""
    scenario = spec.get("scenario") or {}
    return bool(scenario.get("robot")) or scenario.get("model_robot") is not None
