"""Fixtures of the workers tests: specs, stores on both backends, worker processes.

Engine: the compiled engine when `import sim.engines.compiled` works, else the numpy engine (the
physics is the same; the compiled one is faster); HEXAROT_TEST_ENGINE overrides the choice. PostgreSQL: the server of
HEXAROT_TEST_POSTGRES_URL (default postgresql+psycopg://postgres@127.0.0.1:5432/test); each test
gets a database of its own, created from that one and dropped afterwards; the tests skip when no
server answers.
"""

from __future__ import annotations

import os
import secrets
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

import sim
import workers
from workers.settings import get_settings
from workers.store import Store

try:
    import sim.engines.compiled

    ENGINE = "compiled"
except Exception:  # noqa: BLE001 - being written in parallel: any failure to import means "not yet"
    ENGINE = "numpy"
ENGINE = os.environ.get("HEXAROT_TEST_ENGINE", ENGINE)  # e.g. HEXAROT_TEST_ENGINE=numpy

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


SMALL = spec_dict()  # population 20, 4 generations, 0.5 s: the small spec
TINY = spec_dict(population=4, generations=2, duration=0.1)  # for many jobs at once


def without_elapsed(rows) -> list[dict]:
    """History rows as dicts without `elapsed_s`, the one field that may differ between runs."""
    return [row.model_dump(exclude={"elapsed_s"}) for row in rows]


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


@pytest.fixture
def store(store_url):
    """A migrated store on each backend."""
    store = Store(store_url)
    store.upgrade()
    yield store
    store.dispose()


@pytest.fixture
def sqlite_store(sqlite_url):
    store = Store(sqlite_url)
    store.upgrade()
    yield store
    store.dispose()


# ----------------------------------------------------------------------------- processes
@pytest.fixture(scope="session")
def warm_engine():
    """Compile (or load) the compiled engine in this process before worker processes start.

    Worker processes inherit this environment, so they share this process's numba cache: the
    `NUMBA_CACHE_DIR` of the environment (CI warms it), or numba's default beside the kernel.
    A cold compile takes seconds; each worker then only loads the cache.
    """
    if ENGINE == "compiled":
        sim.engines.compiled.warm_up()


@pytest.fixture
def spawn_worker(tmp_path, warm_engine):
    """start(url, *args) -> Popen of `python -m app.cli worker *args` on `url`, with FAST_QUEUE
    settings; its stderr goes to a log file (`.log_path`). Processes still alive at the end are killed."""
    started = []

    def start(url: str, *args: str, **settings) -> subprocess.Popen:
        env = dict(os.environ)
        env.update({f"HEXAROT_{name.upper()}": str(value) for name, value in {**FAST_QUEUE, **settings}.items()})
        env["HEXAROT_DATABASE_URL"] = url
        env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        log_path = tmp_path / f"worker-{len(started) + 1}.log"
        log = open(log_path, "wb")  # noqa: SIM115 - closed with the process below
        process = subprocess.Popen(
            [sys.executable, "-m", "app.cli", "worker", *args],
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
