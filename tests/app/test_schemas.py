"""The names the API's document offers are sim's lists: a controller, trajectory, engine, FIC form
or feedforward added to `sim.names` reaches every schema that names one, and no schema keeps a
list of its own."""

from __future__ import annotations

import pytest

from app.api.main import create_app
from app.api.settings import ApiSettings
from sim.names import CONTROLLERS, ENGINES, FEEDFORWARD, FIC_FORMS, TRAJECTORIES
from tests.helpers.service import UNREACHABLE_URL


@pytest.fixture(scope="module")
def schemas() -> dict:
    return create_app(ApiSettings(database_url=UNREACHABLE_URL), migrate=False).openapi()["components"]["schemas"]


@pytest.mark.parametrize(
    ("schema", "field", "names"),
    [
        ("EvaluateRequest", "controller", CONTROLLERS),
        ("JobSpec", "controller", CONTROLLERS),
        ("ScenarioSpec", "trajectory", TRAJECTORIES),
        ("ScenarioSpec", "engine", ENGINES),
        ("ScenarioSpec", "fic_form", FIC_FORMS),
        ("ScenarioSpec", "feedforward", FEEDFORWARD),
    ],
)
def test_every_enum_is_sims_list(schemas, schema, field, names):
    named = schemas[schema]["properties"][field]["$ref"].rsplit("/", 1)[1]  # one schema per enum
    assert tuple(schemas[named]["enum"]) == names
