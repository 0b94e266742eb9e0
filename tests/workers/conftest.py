"""Fixtures of the workers tests: reference runs, migrated stores on both backends, worker processes.

The empty stores (`sqlite_url`, `pg_url`, `store_url`) and fresh settings are tests/conftest.py's;
the specs and the queue settings are `tests.helpers.jobs`'.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import numpy as np
import pytest

import sim
import workers
from tests.helpers.jobs import ENGINE, FAST_QUEUE, REPO, SMALL, TINY
from workers.store import migrate
from workers.store.database import Store


# ----------------------------------------------------------------------------- reference runs
@pytest.fixture(scope="session")
def reference_small():
    """History and result of SMALL, run uninterrupted in this process."""
    return workers.run(workers.validate_spec(SMALL))


@pytest.fixture(scope="session")
def reference_tiny():
    return workers.run(workers.validate_spec(TINY))


# ----------------------------------------------------------------------------- stores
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
    `NUMBA_CACHE_DIR` of the environment (CI warms it), or the project's default place
    (`sim.engines.cache`: `$XDG_CACHE_HOME/hexarot-tune/numba`), which every process shares.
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
