"""Fixtures of the workers tests: specs, stores on both backends, worker processes.

Engine: the compiled one (the default of a job spec); HEXAROT_TEST_ENGINE=numpy runs the workers
tests on the numpy reference instead (the physics is the same, only slower). PostgreSQL: the server of
HEXAROT_TEST_POSTGRES_URL (default postgresql+psycopg://postgres@127.0.0.1:5432/test); each test
gets a database of its own, created from that one and dropped afterwards; the tests skip when no
server answers.
"""

from __future__ import annotations

import json
import os
import secrets
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

import sim
import workers
from workers import migrate
from workers.settings import get_settings
from workers.store import Store

ENGINE = os.environ.get("HEXAROT_TEST_ENGINE", "compiled")

REPO = Path(__file__).resolve().parents[2]
PG_URL = os.environ.get("HEXAROT_TEST_POSTGRES_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/test")

# Fast crash detection in tests: a killed worker's job is claimable again after 2 s.
FAST_QUEUE = {"lease_seconds": 2.0, "heartbeat_seconds": 0.4, "poll_seconds": 0.1, "max_attempts": 3}


def spec_dict(*, population=20, generations=4, duration=0.5, seed=11, **top) -> dict:
    """A small job: the default controller and spiral, `duration` s of it, on the test engine."""
    spec = {
        "scenario": {"engine": ENGINE, "duration": duration},
        "ga": {"population": population, "generations": generations, "seed": seed},
    }
    spec.update(top)
    return spec


SMALL = spec_dict()  # population 20, 4 generations, 0.5 s: a job small enough for every test
TINY = spec_dict(population=4, generations=2, duration=0.1)  # for many jobs at once


def without_elapsed(rows) -> list[dict]:
    """History rows as dicts without `elapsed_s`, the one field that may differ between runs."""
    return [row.model_dump(exclude={"elapsed_s"}) for row in rows]


def loaded_by(statement: str, *, of: tuple[str, ...] = ("pydantic", "pymoo", "sim", "sqlalchemy", "numpy")) -> list:
    """Which modules `of` a fresh interpreter has loaded after running `statement` (imports)."""
    code = f"import json, sys; {statement}; print(json.dumps(sorted(m for m in {list(of)!r} if m in sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


def log_text(process) -> str:
    """What a worker process has logged so far."""
    process.log_file.flush()
    return process.log_path.read_text(errors="replace")


def wait_until(predicate, *, timeout: float, what: str, interval: float = 0.05):
    """Poll `predicate` until it returns a true value; a deadlock guard, not a timing assertion."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(interval)


# ----------------------------------------------------------------------------- reference runs
@pytest.fixture(scope="session")
def reference_small():
    """History and result of SMALL, run uninterrupted in this process."""
    return workers.run(workers.validate_spec(SMALL))


@pytest.fixture(scope="session")
def reference_tiny():
    return workers.run(workers.validate_spec(TINY))


# ----------------------------------------------------------------------------- stores
@pytest.fixture(autouse=True)
def _fresh_settings(monkeypatch, tmp_path):
    """No test reads the developer's store or settings: a temporary default, the cache cleared."""
    monkeypatch.setenv("HEXAROT_DATABASE_URL", f"sqlite:///{tmp_path / 'default.db'}")
    get_settings.cache_clear()
    yield
    get_settings.cache_clear()


@pytest.fixture
def sqlite_url(tmp_path) -> str:
    return f"sqlite:///{tmp_path / 'jobs.db'}"


def _pg_admin():
    engine = create_engine(PG_URL, isolation_level="AUTOCOMMIT", connect_args={"connect_timeout": 3})
    try:
        with engine.connect() as connection:
            connection.execute(text("SELECT 1"))
    except Exception as exc:  # noqa: BLE001 - any failure to connect means "no server here"
        engine.dispose()
        pytest.skip(f"no PostgreSQL server answers at {make_url(PG_URL).render_as_string(hide_password=True)}: {exc}")
    return engine


@pytest.fixture(scope="session")
def pg_admin():
    engine = _pg_admin()
    yield engine
    engine.dispose()


@pytest.fixture
def pg_url(pg_admin) -> str:
    """The URL of a new, empty PostgreSQL database, dropped after the test."""
    name = f"hexarot_test_{os.getpid()}_{secrets.token_hex(4)}"
    with pg_admin.connect() as connection:
        connection.execute(text(f'CREATE DATABASE "{name}"'))
    yield make_url(PG_URL).set(database=name).render_as_string(hide_password=False)
    with pg_admin.connect() as connection:
        connection.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def store_url(request) -> str:
    """An empty database on each backend."""
    return request.getfixturevalue("sqlite_url" if request.param == "sqlite" else "pg_url")


def _migrated(url: str):
    store = Store(url)
    migrate.upgrade(store)
    yield store
    store.dispose()


@pytest.fixture
def store(store_url):
    """A migrated store on each backend."""
    yield from _migrated(store_url)


@pytest.fixture
def sqlite_store(sqlite_url):
    yield from _migrated(sqlite_url)


# ----------------------------------------------------------------------------- processes
@pytest.fixture(scope="session")
def warm_engine():
    """Compile (or load) the compiled engine in this process before worker processes start.

    Worker processes inherit this environment, so they share this process's numba cache: the
    `NUMBA_CACHE_DIR` of the environment (CI warms it), or numba's default beside the kernel.
    A cold compile takes seconds; each worker then only loads the cache. Two samples of one
    individual compile it: the kernel has one signature for every controller and option.
    """
    if ENGINE == "compiled":
        scenario = sim.Scenario(controller="observer_pd", duration=0.002, noise_std=0.0, engine="compiled")
        sim.evaluate(scenario, {name: np.full((1, 6), 1e3) for name in sim.gain_names("observer_pd")})


@pytest.fixture
def spawn_worker(tmp_path, warm_engine):
    """start(url, *args) -> Popen of `python -m app.cli worker *args` on `url`, with FAST_QUEUE
    settings; its stderr goes to a log file (`.log_path`). Processes still alive at the end are killed.
    `prefix`: a command that runs it (as `ip netns exec NAME` does, which then execs it: the same pid)."""
    started = []

    def start(url: str, *args: str, prefix: tuple[str, ...] = (), **settings) -> subprocess.Popen:
        env = dict(os.environ)
        env.update({f"HEXAROT_{name.upper()}": str(value) for name, value in {**FAST_QUEUE, **settings}.items()})
        env["HEXAROT_DATABASE_URL"] = url
        env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        log_path = tmp_path / f"worker-{len(started) + 1}.log"
        log = open(log_path, "wb")  # noqa: SIM115 - closed with the process below
        process = subprocess.Popen(
            [*prefix, sys.executable, "-m", "app.cli", "worker", *args],
            cwd=REPO,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        process.log_path = log_path
        process.log_file = log
        started.append(process)
        return process

    yield start
    for process in started:
        if process.poll() is None:
            process.send_signal(signal.SIGKILL)
        process.wait()
        process.log_file.close()
