"""Schemathesis against the OpenAPI document: no input makes the service answer 500, and every
answer conforms to the document (status codes, content types, headers and bodies).

Each operation is tested on a store of its own, copied from a template holding a succeeded job
(id 1) and a cancelled one (id 2), so the generated ids reach real jobs too. Generation is
bounded (`max-examples` per operation, and every phase: explicit examples, coverage, fuzzing) and
so is the work of one request: /evaluate simulates at most 300 samples here.

One check is tuned, not excluded: `positive_data_acceptance` expects a schema-valid request to be
accepted, but a job spec or a scenario can be valid JSON and still ask for a path out of the
robot's reach, or a duration that is not a whole number of samples; those are the workers' checks
past the schema, and 422 is their documented answer (and a re-evaluation of a job's gains past
the bounded work, or with gains of another controller). So for POST /jobs, POST /evaluate and
POST /jobs/{id}/reevaluate, 422 counts as an expected answer to valid-looking data; every other
operation keeps the default.
"""

from __future__ import annotations

import os
import shutil

import pytest
import schemathesis
from hypothesis import HealthCheck, settings

from app.api.main import create_app
from app.api.settings import ApiSettings
from tests.helpers.service import SPEC, TEST_SETTINGS, make_client, run_jobs
from workers.store.database import Store
from workers.store.migrate import upgrade

# slow: schemathesis generates hundreds of requests
pytestmark = pytest.mark.slow

MAX_EXAMPLES = int(os.environ.get("HEXAROT_TEST_MAX_EXAMPLES", "30"))  # more for a deeper search by hand
TOKEN = "schemathesis-token"

CONFIG = schemathesis.Config.from_dict(
    {
        "generation": {"max-examples": MAX_EXAMPLES},
        # the service runs with a token and schemathesis knows it: its auth checks then send
        # requests without it, or with a wrong one, and expect the documented 401
        "auth": {"openapi": {"HTTPBearer": {"bearer": TOKEN}}},
        "operations": [
            {
                "include-path-regex": "^/(jobs|evaluate|jobs/\\{job_id\\}/reevaluate)$",
                "include-method": "POST",
                "checks": {
                    "positive_data_acceptance": {
                        "expected-statuses": ["2xx", "3xx", "401", "403", "404", "409", "422", "429", "5xx"]
                    }
                },
            }
        ],
    }
)


@pytest.fixture(scope="session")
def template_store(tmp_path_factory):
    """An SQLite file with job 1 succeeded and job 2 cancelled."""
    folder = tmp_path_factory.mktemp("template")
    with make_client(f"sqlite:///{folder / 'jobs.db'}") as client:
        client.post("/jobs", json=SPEC)
        run_jobs(client)
        client.post(f"/jobs/{client.post('/jobs', json=SPEC).json()['id']}/cancel")
    return folder  # the app's store was disposed at its end: the WAL is checkpointed into the file


# One app for the document and the requests; each test gives it a store and settings of its own
# (the routes read both from `app.state`). Building it connects to nothing: its own store is never
# opened. (schemathesis.pytest.from_fixture would build the app per test, but its lazy schemas
# break on pytest 9.2: they set `node._nodeid`, which pytest no longer has.)
APP = create_app(ApiSettings(database_url="postgresql+psycopg://unused@127.0.0.1:1/unused"), migrate=False)
schema = schemathesis.openapi.from_asgi("/openapi.json", APP, config=CONFIG)


@pytest.fixture
def api(template_store, tmp_path):
    """APP on a copy of the template store, shared by the examples of one operation."""
    for item in template_store.iterdir():
        shutil.copy(item, tmp_path / item.name)
    settings = ApiSettings(
        database_url=f"sqlite:///{tmp_path / 'jobs.db'}",
        **{**TEST_SETTINGS, "api_token": TOKEN, "evaluate_max_samples": 300, "evaluate_max_series_samples": 300},
    )
    store = Store.from_settings(settings)
    upgrade(store)  # what the lifespan does, which schemathesis's ASGI client does not run
    before = APP.state.settings, APP.state.store
    APP.state.settings, APP.state.store = settings, store
    yield APP
    APP.state.settings, APP.state.store = before
    store.dispose()


@schema.parametrize()
@settings(
    deadline=None,
    # one store per operation, shared by its examples, is the point of the `api` fixture
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.function_scoped_fixture],
)
def test_no_500_and_every_answer_conforms(case, api):
    case.call_and_validate()
