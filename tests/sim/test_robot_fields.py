"""docs/model.md's table of the robot's fields and examples/robot-heavy.toml name every field of
`sim.Robot`, each with the same unit and with the default robot's value."""

from __future__ import annotations

import ast
import dataclasses
import re
import tomllib

import numpy as np

import sim
from tests.helpers.jobs import REPO

EXAMPLE = REPO / "examples" / "robot-heavy.toml"


def _table() -> dict[str, tuple[str, str]]:
    """field -> (unit, default) of docs/model.md's table of the robot's fields."""
    text = (REPO / "docs" / "model.md").read_text()
    section = text.split("**The robot's fields**", 1)[1].split("\n\n", 2)[1]
    rows = [line.split(" | ") for line in section.splitlines() if line.startswith("| `")]
    return {row[0].strip("| `"): (row[1].strip(), row[2].strip()) for row in rows}


def _default(name: str):
    value = getattr(sim.Robot.default(), name)
    return value.tolist() if isinstance(value, np.ndarray) else value


def test_the_docs_table_lists_every_field_with_its_default():
    table = _table()
    assert list(table) == [field.name for field in dataclasses.fields(sim.Robot)]
    for name, (_, default) in table.items():
        assert ast.literal_eval(default) == _default(name), name


def test_the_example_robot_sets_every_field_with_its_unit_and_default_in_a_comment():
    table = _table()
    lines = [line for line in EXAMPLE.read_text().splitlines() if re.match(r"^[A-Za-z0-9_]+ = ", line)]
    seen = {}
    for line in lines:
        name, comment = line.split(" = ", 1)[0], line.split("#", 1)[1]
        unit, default = re.match(r"\s*\[([^\]]+)\] .*\(default (.+?)(?::[^)]*)?\)", comment).groups()
        assert unit == table[name][0], name
        assert ast.literal_eval(default) == _default(name), name
        seen[name] = line
    assert len(seen) == len(lines) and sorted(seen) == sorted(table)  # every field once (grouped by kind)
    robot = sim.Robot.load(EXAMPLE)  # and it is a robot: heavier than the default
    assert robot.m_p == 2 * sim.Robot.default().m_p
    assert set(tomllib.loads(EXAMPLE.read_text())["robot"]) == set(table)
