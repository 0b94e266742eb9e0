"""Fixtures of the fault tests: a PostgreSQL server of their own, a small tmpfs, and the checks.

The PostgreSQL server is the tests' own (`ThrowawayPostgres`): `initdb` in a temporary folder,
`postgres` on a free port of 127.0.0.1 (as the `postgres` user when the tests run as root, which
initdb needs), SIGKILLed and restarted by the tests at will. The machine's own server is never
touched. The tests skip where no PostgreSQL binaries are installed. A server may also run in a
network namespace of a test's (`namespace=`), on an address of it, reached by the tests through
its Unix socket. A server may also run in a
network namespace of a test's (`namespace=`), on an address of it, reached by the tests through
its Unix socket.
"""

from __future__ import annotations

import logging
import os
import secrets
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path

import pytest
from sqlalchemy import text

from tests.helpers.faults import ThrowawayPostgres, postgres_bindir
from workers.runtime.worker import Worker
from workers.settings import Settings
from workers.store import migrate
from workers.store.database import Store


@pytest.fixture(scope="session")
def pg_server():
    """The tests' own PostgreSQL server, running (a test that kills it starts it again)."""
    bindir = postgres_bindir()
    if bindir is None or not (bindir / "initdb").exists():
        pytest.skip("no PostgreSQL server binaries (initdb, postgres) are installed")
    server = ThrowawayPostgres(bindir)
    try:
        server.start()
        yield server
    finally:
        server.stop()


@pytest.fixture
def own_pg_url(pg_server):
    """A new database on the tests' own server (running again after the test), migrated."""
    if pg_server.process.poll() is not None:
        pg_server.start()
    name = f"faults_{secrets.token_hex(4)}"
    admin = pg_server.admin()
    with admin.connect() as connection:
        connection.execute(text(f'CREATE DATABASE "{name}"'))
    url = pg_server.url(name)
    store = Store(url)
    migrate.upgrade(store)
    store.dispose()
    yield url
    if pg_server.process.poll() is not None:
        pg_server.start()
    with admin.connect() as connection:
        connection.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
    admin.dispose()


@pytest.fixture
def worker_thread(caplog, warm_engine):
    """start(url, **settings) -> a `Worker` on its own store, running in a thread of this process
    (the compiled kernel is loaded already); stopped after the test. `log()` is what the workers
    logged, in the format of a worker process's log."""
    caplog.set_level(logging.INFO, logger="workers")
    caplog.handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(threadName)s %(name)s: %(message)s"))
    started = []

    def start(url: str, **settings) -> Worker:
        worker_settings = Settings(database_url=url, **settings)
        worker = Worker(Store.for_worker(worker_settings), settings=worker_settings)
        thread = threading.Thread(target=worker.run, name=f"worker-{len(started) + 1}", daemon=True)
        thread.start()
        started.append((worker, thread))
        return worker

    start.log = lambda: caplog.text
    yield start
    for worker, _thread in started:
        worker.stop.set()
    for worker, thread in started:
        thread.join(timeout=120)
        worker.store.dispose()


@pytest.fixture
def small_tmpfs():
    """A 1 MiB tmpfs, mounted for the test (as root), unmounted after it."""
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    folder = Path(tempfile.mkdtemp(prefix="hexarot-tmpfs-"))
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1M", "tmpfs", str(folder)], capture_output=True)
    if mounted.returncode != 0:
        folder.rmdir()
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.decode(errors='replace').strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], check=False)
        shutil.rmtree(folder, ignore_errors=True)
