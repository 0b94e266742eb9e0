"""A client generated from the live document works without workarounds: openapi-python-client
(pinned, configured by openapi-client-config.yaml) writes a package into a temporary folder, mypy
type-checks generated_client_flow.py against it (strict), and the flow runs through it alone
against the service served by uvicorn, with a worker thread on the same store."""

from __future__ import annotations

import importlib
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import uvicorn
from mypy import api as mypy_api

from app.api.main import create_app
from app.api.settings import ApiSettings
from tests.helpers.jobs import ENGINE, FAST_QUEUE
from tests.helpers.service import TEST_SETTINGS
from workers.runtime.worker import Worker
from workers.settings import Settings

# slow: a client generated and type-checked with mypy
pytestmark = pytest.mark.slow

HERE = Path(__file__).resolve().parent
CONFIG = HERE / "openapi-client-config.yaml"
FLOW = HERE / "generated_client_flow.py"
TOKEN = "generated-client-token"


class Served:
    """The app under uvicorn on a free loopback port, in a thread."""

    def __init__(self, settings: ApiSettings):
        self.app = create_app(settings)
        self.socket = socket.socket()
        self.socket.bind(("127.0.0.1", 0))
        self.url = f"http://127.0.0.1:{self.socket.getsockname()[1]}"
        config = uvicorn.Config(self.app, log_level="warning", lifespan="on", ws="none")
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(target=self.server.run, kwargs={"sockets": [self.socket]}, daemon=True)

    def __enter__(self) -> Served:
        self.thread.start()
        deadline = time.monotonic() + 20
        while not self.server.started:
            assert time.monotonic() < deadline and self.thread.is_alive(), "uvicorn did not start"
            time.sleep(0.01)
        return self

    def __exit__(self, *_exc) -> None:
        self.server.should_exit = True
        self.thread.join(10)
        self.socket.close()


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    url = f"sqlite:///{tmp_path_factory.mktemp('generated') / 'jobs.db'}"
    with Served(ApiSettings(database_url=url, **TEST_SETTINGS)) as served:
        yield served


@pytest.fixture(scope="module")
def flow(service, tmp_path_factory):
    """The generated package `hexarot_client` and the flow module beside it, imported."""
    folder = tmp_path_factory.mktemp("client")
    document = folder / "openapi.json"
    import httpx

    document.write_bytes(httpx.get(f"{service.url}/openapi.json").content)
    generator = Path(sys.executable).with_name("openapi-python-client")
    run = subprocess.run(
        [str(generator), "generate", "--path", str(document), "--config", str(CONFIG), "--meta", "none"]
        + ["--output-path", str(folder / "hexarot_client")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert "Warning" not in run.stdout + run.stderr, run.stdout + run.stderr  # every part of the document read
    shutil.copy(FLOW, folder / FLOW.name)
    sys.path.insert(0, str(folder))
    try:
        yield folder, importlib.import_module(FLOW.stem)
    finally:
        sys.path.remove(str(folder))
        for name in [name for name in sys.modules if name.startswith(("hexarot_client", FLOW.stem))]:
            del sys.modules[name]


def test_the_flow_type_checks_with_mypy(flow):
    folder, _ = flow
    out, err, status = mypy_api.run(
        [str(folder / FLOW.name), "--strict", "--follow-imports=silent", "--cache-dir", str(folder / ".mypy")]
    )
    assert status == 0, out + err


def test_a_generated_client_runs_a_job_end_to_end(service, flow):
    _, calls = flow
    hexarot_client = sys.modules["hexarot_client"]
    with hexarot_client.Client(base_url=service.url, raise_on_unexpected_status=True) as client:
        _run_job(client, calls, service)


def _run_job(client, calls, service) -> None:
    # the default job, with no body; cancelled before the worker starts (it is 100 × 20)
    code, default = calls.submit_default(client)
    assert code == 201 and default.spec.ga.population == 100 and default.spec.controller == "model_based"
    assert calls.cancel(client, default.id).status == "cancelled"

    spec = calls.small_spec(ENGINE)
    code, plain = calls.submit(client, spec)
    assert code == 201
    code, keyed = calls.submit(client, spec, key="generated-1")
    assert code == 201 and keyed.id != plain.id
    code, again = calls.submit(client, spec, key="generated-1")
    assert code == 200 and again.id == keyed.id

    stop = threading.Event()
    store = service.app.state.store
    worker = Worker(store, settings=Settings(database_url=store.url, **FAST_QUEUE), name="generated", stop=stop)
    thread = threading.Thread(target=worker.run, daemon=True)
    thread.start()
    try:
        job = calls.wait(client, keyed.id)
        assert job.status == "succeeded", job.error
        rows = calls.history(client, job.id)
        assert rows.count == 3 == len(rows.data) and [row.generation for row in rows.data] == [1, 2, 3]
        result = calls.result_of(job)
        assert rows.data[-1].best_gains.to_dict() == result.gains.to_dict()
        assert job.progress.best_gains is not None and job.progress.best_gains.to_dict() == result.gains.to_dict()

        evaluated = calls.evaluate_result(client, job)
        assert evaluated.cost == result.cost and evaluated.engine == result.engine == ENGINE

        streamed = calls.events(client, job.id)
        assert [type(event).__name__ for event, _ in streamed] == ["GenerationEvent"] * 3 + ["FinalEvent"]
        assert streamed[0][1].to_dict() == rows.data[0].to_dict() and streamed[-1][1].id == job.id

        # the stored spec, posted back as it came, is the same job again (its seeds included)
        code, resubmitted = calls.submit(client, job.spec)
        assert code == 201 and resubmitted.spec.to_dict() == job.spec.to_dict()
        rerun = calls.wait(client, resubmitted.id)
        assert calls.result_of(rerun).to_dict() == result.to_dict()
        calls.wait(client, plain.id)
    finally:
        stop.set()
        thread.join(30)

    first, second = calls.page(client, limit=2, offset=0), calls.page(client, limit=2, offset=2)
    assert first.count == second.count == 4
    ids = [job.id for job in first.data + second.data]
    assert ids == sorted(ids, reverse=True) and len(set(ids)) == 4  # newest first, no job twice

    error = calls.invalid(client)
    (item,) = error.detail
    assert item.loc == ["body", "ga", "population"] and item.ctx.ge == 4


def test_a_generated_client_speaks_to_a_service_with_a_token(flow, tmp_path):
    _, calls = flow
    settings = ApiSettings(database_url=f"sqlite:///{tmp_path / 'jobs.db'}", api_token=TOKEN, **TEST_SETTINGS)
    with Served(settings) as served:
        allowed, refused, error = calls.with_and_without_token(served.url, TOKEN)
    assert (allowed, refused) == (200, 401) and "token" in error.detail
