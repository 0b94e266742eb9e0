"""The fault tests' own PostgreSQL server (`ThrowawayPostgres`), a filled disk, and the checks of a
job that rode out a fault.

The server: `initdb` in a temporary folder, `postgres` on a free port of 127.0.0.1 (as the
`postgres` user when the tests run as root, which initdb needs), SIGKILLed and restarted by the
tests at will. The machine's own server is never touched. A server may also run in a network
namespace of a test's (`namespace=`), on an address of it, reached by the tests through its Unix
socket.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import os
import pwd
import re
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import psycopg
import pytest
from sqlalchemy import create_engine, select
from sqlalchemy.pool import NullPool

import workers
from tests.helpers.jobs import FAST_QUEUE, spec_dict, wait_until, without_elapsed
from tests.helpers.processes import free_port
from workers.settings import Settings
from workers.spec.states import JobStatus
from workers.store.database import Store
from workers.store.models import CheckpointRow, GenerationRow

# Fault tests' workers: FAST_QUEUE's short lease, and back again within half a second of the store
FAULT_QUEUE = {**FAST_QUEUE, "store_retry_max_seconds": 0.5}


# The defaults of every setting FAST_QUEUE changes: a worker as an operator runs it
DEFAULT_QUEUE = {name: Settings.model_fields[name].default for name in FAULT_QUEUE}


# A job that runs long enough (a second or so) to be interrupted in its middle
LONG = spec_dict(population=20, generations=60, duration=0.5)


FAILED_LINE = re.compile(r"job \d+: failed|Traceback| ERROR ")


def _children(pid: int) -> list[int]:
    """The processes whose parent is `pid` (the server's backends and helpers)."""
    found = []
    for stat in glob.glob("/proc/[0-9]*/stat"):
        with contextlib.suppress(OSError):
            fields = Path(stat).read_text().rsplit(")", 1)[1].split()
            if int(fields[1]) == pid:
                found.append(int(Path(stat).parent.name))
    return found


def _gone(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return True
    return state in ("Z", "X")


class ThrowawayPostgres:
    """A PostgreSQL server of the tests' own; `kill()` SIGKILLs it, `start()` starts it again.

    `namespace`: a network namespace to run it in (as root), listening on `listen_address` there;
    `url()` is then its Unix socket's, which the namespace does not fence."""

    def __init__(self, bindir: Path, *, namespace: str | None = None, listen_address: str = "127.0.0.1"):
        self.bindir, self.namespace, self.listen_address = bindir, namespace, listen_address
        self.root = Path(tempfile.mkdtemp(prefix="hexarot-pg-"))
        self.data, self.log_path = self.root / "data", self.root / "server.log"
        self.user = None
        if os.geteuid() == 0:  # initdb refuses root: the server runs as the postgres user
            try:
                self.user = pwd.getpwnam("postgres")
            except KeyError:
                pytest.skip("the tests run as root and there is no postgres user to run a server as")
            os.chown(self.root, self.user.pw_uid, self.user.pw_gid)
        self.port = free_port()
        self.process: subprocess.Popen | None = None
        self._run([self.bindir / "initdb", "-D", self.data, "-A", "trust", "-U", "postgres", "--no-sync", "-E", "UTF8"])

    def _run(self, command: list) -> None:
        subprocess.run(
            [str(part) for part in command],
            user=None if self.user is None else self.user.pw_uid,
            group=None if self.user is None else self.user.pw_gid,
            check=True,
            capture_output=True,
            cwd=self.root,
        )

    def url(self, database: str = "postgres") -> str:
        if self.namespace is not None:
            return f"postgresql+psycopg://postgres@/{database}?host={self.root}&port={self.port}"
        return self.address_url(database)

    def address_url(self, database: str = "postgres") -> str:
        """The URL of `database` at the server's TCP address."""
        return f"postgresql+psycopg://postgres@{self.listen_address}:{self.port}/{database}"

    def start(self, *, timeout: float = 60.0) -> None:
        """Start the server (after a kill: its crash recovery) and wait until it answers."""
        options = {
            "listen_addresses": self.listen_address,
            "unix_socket_directories": str(self.root),
            "fsync": "off",  # a throwaway cluster: a killed server loses nothing the OS has
            "full_page_writes": "off",
            "max_connections": "60",
            "shared_buffers": "16MB",
        }
        command = [str(self.bindir / "postgres"), "-D", str(self.data), "-p", str(self.port)]
        for name, value in options.items():
            command += ["-c", f"{name}={value}"]
        user = self.user
        if self.namespace is not None:  # entering it needs root: the server's user is taken after
            ids = [f"--reuid={user.pw_uid}", f"--regid={user.pw_gid}", "--init-groups"]
            command, user = ["ip", "netns", "exec", self.namespace, "setpriv", *ids, *command], None
        deadline = time.monotonic() + timeout
        while True:
            with open(self.log_path, "ab") as log:
                self.process = subprocess.Popen(
                    command,
                    user=None if user is None else user.pw_uid,
                    group=None if user is None else user.pw_gid,
                    stdin=subprocess.DEVNULL,
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    cwd=self.root,
                )
            if self._answers(deadline):
                return
            # a restart too soon after a kill finds the old shared memory still attached: try again
            self.process.wait()
            if time.monotonic() > deadline:
                raise AssertionError(f"the test's PostgreSQL did not start: {self.log_path.read_text()[-2000:]}")
            time.sleep(0.1)

    def _answers(self, deadline: float) -> bool:
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                return False
            host = "127.0.0.1" if self.namespace is None else str(self.root)
            try:
                with psycopg.connect(host=host, port=self.port, user="postgres", dbname="postgres"):
                    return True
            except psycopg.OperationalError:
                time.sleep(0.05)
        return False

    def kill(self) -> None:
        """SIGKILL the server: its postmaster, then every backend, and wait until all are gone."""
        backends = _children(self.process.pid)
        self.process.send_signal(signal.SIGKILL)
        for pid in backends:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        self.process.wait()
        wait_until(lambda: all(_gone(pid) for pid in backends), timeout=30, what="the server's backends to exit")

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGQUIT)  # immediate shutdown: a throwaway cluster
            try:
                self.process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.kill()
        shutil.rmtree(self.root, ignore_errors=True)

    def admin(self, database: str = "postgres"):
        """An AUTOCOMMIT engine on one of the server's databases, for the tests' own statements."""
        # no pool: a connection kept across a kill would be dead
        return create_engine(
            self.url(database), isolation_level="AUTOCOMMIT", poolclass=NullPool, connect_args={"connect_timeout": 5}
        )


def fill(folder: Path) -> Path:
    """Write a file in `folder` until its file system is full; returns the file."""
    filler = folder / "filler"
    chunk = b"\0" * 4096
    with open(filler, "wb", buffering=0) as out:  # unbuffered: nothing left to flush at close
        try:
            while out.write(chunk):
                pass
        except OSError as exc:
            if exc.errno != errno.ENOSPC:
                raise
    return filler


# ----------------------------------------------------------------------------- checks
def assert_consistent(store: Store, job_id: int) -> None:
    """What a reader may see of a job at any time, faults or not: generations 1…n, each once; the
    checkpoint after the last of them (never a generation without its checkpoint); a result only
    with every generation of the spec."""
    with store.read() as session:
        generations = session.scalars(
            select(GenerationRow.generation).where(GenerationRow.job_id == job_id).order_by(GenerationRow.generation)
        ).all()
        checkpoint = session.get(CheckpointRow, job_id)
    job = workers.get(job_id, store=store)
    assert list(generations) == list(range(1, len(generations) + 1))
    assert (checkpoint is None and not generations) or checkpoint.generation == len(generations)
    if job.result is not None:
        assert job.status is JobStatus.SUCCEEDED and len(generations) == job.spec.ga.generations


def assert_as_uninterrupted(store: Store, job_id: int, reference) -> None:
    """The job succeeded with the history and result of an uninterrupted run, and is consistent."""
    job = workers.get(job_id, store=store)
    assert job.status is JobStatus.SUCCEEDED, job.error
    assert without_elapsed(workers.history(job_id, store=store)) == without_elapsed(reference[0])
    assert job.result == reference[1]
    assert_consistent(store, job_id)


def assert_no_failure_logged(log: str) -> None:
    """No job logged as failed, no error, no traceback in a worker's log."""
    assert not FAILED_LINE.search(log), log[-3000:]


def outage_lines(log: str) -> tuple[int, int]:
    """How often a worker's log says the store went away, and that it answers again."""
    return log.count("the job store is unavailable"), log.count("the job store answers again")


def wait_finished(store: Store, job_ids, *, timeout: float = 120.0) -> None:
    wait_until(
        lambda: all(workers.get(job_id, store=store).status.finished for job_id in job_ids),
        timeout=timeout,
        what="every job to finish",
        interval=0.1,
    )


def generations_of(store: Store, job_id: int) -> int:
    try:
        return workers.get(job_id, store=store).generations
    except workers.StoreError:
        return 0


def postgres_bindir() -> Path | None:
    """The folder of the newest installed PostgreSQL server's binaries, or None."""
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin"), key=lambda p: int(Path(p).parent.name))
    if found:
        return Path(found[-1])
    initdb = shutil.which("initdb")
    return None if initdb is None else Path(initdb).parent
