"""A worker cut off from PostgreSQL by a network partition, or frozen (SIGSTOP) inside a write, for
real: worker processes, the tests' own server, and between each worker and the server a loopback
proxy (`proxy.PgProxy`) that the test turns into a black hole (connections kept open, bytes held)
and heals. Whatever the moment, the job is taken over within the lease and 5 s, it succeeds with
the history and result of an uninterrupted run, each generation is written once, and the cut-off
worker writes nothing to the job it lost; healed, it goes on with other jobs.

Partitioned inside a transaction, the worker's session would hold the job's row lock, which the
claims skip (`FOR UPDATE SKIP LOCKED`), for as long as the server keeps a silent session: that is
what `workers.store.connections.worker_session_options` bounds, and these tests see the server end it.

On SQLite a worker frozen inside a write holds the database's write lock, which no other process
can take over: the other workers wait as store faults, and every job completes once it resumes.

Timeouts guard against a hang; the one bound asserted is the issue's: the takeover within L + 5 s.
"""

from __future__ import annotations

import os
import re
import signal
import time
from pathlib import Path

import pytest
from sqlalchemy import select, text
from sqlalchemy.engine import make_url

import workers
from tests.helpers.faults import assert_as_uninterrupted, assert_no_failure_logged, generations_of, wait_finished
from tests.helpers.jobs import SMALL, log_text, spec_dict, wait_until
from workers.spec.states import JobStatus
from workers.store import migrate
from workers.store.connections import worker_session_options
from workers.store.database import Store
from workers.store.models import CheckpointRow, GenerationRow, JobRow

from .proxy import PgProxy

# slow: network partitions and frozen workers, waited out past leases
pytestmark = [pytest.mark.processes, pytest.mark.slow]

LEASE = 3.0  # [s]
QUEUE = {
    "lease_seconds": LEASE,
    "heartbeat_seconds": 0.5,
    "poll_seconds": 0.1,
    "max_attempts": 3,
    "store_retry_max_seconds": 0.5,
}
TAKEOVER_BOUND = LEASE + 5.0  # [s] from the partition (or freeze) to another worker's claim
IDLE_TIMEOUT = worker_session_options(LEASE)["idle_in_transaction_session_timeout"] / 1000  # [s]
# long enough (a few seconds) to be still running when its worker is cut off after two generations
JOB = spec_dict(population=20, generations=100, duration=0.5)
SEEDS = (11, 12)
# still running after the tries it takes to stop a worker inside one of its (short) SQLite writes
LONG_JOB = spec_dict(population=40, generations=200, duration=0.5)

# the worker's fenced lease renewal, which opens each of its writes of a job (`workers.runtime.queue._fence`),
# followed by the generation's row: the generation writer's transaction, not the heartbeat's
FENCED_UPDATE = r"^UPDATE jobs SET lease_expires_at=.* AND jobs\.attempts = "
GENERATION_INSERT = r"^INSERT INTO generations "
SERVER_ENDED = "terminating connection due to idle-in-transaction timeout"
LEASE_LOST = "no longer holds the lease"  # the `LeaseLost` of a write answered UPDATE 0
TAKEN_OVER = "another worker resumed it meanwhile"  # a store fault, once the store answered: the job was taken


@pytest.fixture(scope="module")
def references():
    """Each seed's job run uninterrupted in this process, no store at all."""
    return {seed: workers.run(workers.validate_spec(_job_spec(seed))) for seed in SEEDS}


def _job_spec(seed: int, job: dict = JOB) -> dict:
    return {**job, "ga": {**job["ga"], "seed": seed}}


class _Worker:
    """A worker process and the proxy it reaches the server through."""

    def __init__(self, process, proxy: PgProxy | None):
        self.process, self.proxy = process, proxy

    def log(self) -> str:
        return log_text(self.process)


@pytest.fixture
def start_workers(spawn_worker, warm_engine):
    """start(url, n, **settings) -> n worker processes, ready to claim; on PostgreSQL (`pg_server`
    given) each behind a proxy of its own. The proxies are closed after the test, before the
    processes are killed (a worker still blocked on its black hole is killed too)."""
    proxies: list[PgProxy] = []

    def start(url: str, count: int, *, pg_server=None, **settings) -> list[_Worker]:
        started = []
        for _ in range(count):
            proxy = None
            if pg_server is not None:
                proxy = PgProxy(pg_server.port)
                proxies.append(proxy)
            worker_url = url if proxy is None else proxy.url(make_url(url).database)
            started.append(_Worker(spawn_worker(worker_url, **{**QUEUE, **settings}), proxy))
        for worker in started:
            wait_until(lambda w=worker: " ready: claiming jobs" in w.log(), timeout=120, what="a worker to start")
        return started

    yield start
    for proxy in proxies:
        proxy.close()


def _holder(store: Store, job_id: int, pool: list[_Worker]) -> tuple[_Worker, _Worker]:
    """(the worker holding the job, the other one): the lease's owner is host:pid:random."""
    owner = workers.get(job_id, store=store).lease_owner
    pid = int(owner.split(":")[-2])
    [holder] = [worker for worker in pool if worker.process.pid == pid]
    return holder, next(worker for worker in pool if worker is not holder)


def _sessions(admin, ports: set[int]) -> list:
    """The server's sessions of the connections from `ports` (a proxy's side of them)."""
    with admin.connect() as connection:
        return connection.execute(
            text("SELECT pid, state, query FROM pg_stat_activity WHERE client_port = ANY(:ports)"),
            {"ports": sorted(ports)},
        ).all()


def _busy(admin, ports: set[int]) -> list:
    """The sessions of `_sessions` inside a transaction or running a statement."""
    return [s for s in _sessions(admin, ports) if s.state in ("idle in transaction", "active")]


def claim_counts(store: Store, job_id: int) -> dict[str, int]:
    """The job's claims so far (`attempts`) and how those that ended did, as stored."""
    with store.read() as session:
        row = session.get(JobRow, job_id)
        return {name: getattr(row, name) for name in ("attempts", "releases", "store_faults", "lost_leases")}


def assert_written_once_in_turn(store: Store, job_id: int, *, taken_over_after: int) -> None:
    """Generations 1…n, each written once: up to `taken_over_after` by the first claim, the rest by
    the second; the checkpoint is the last generation's, by the claim that wrote it."""
    with store.read() as session:
        written = session.execute(
            select(GenerationRow.generation, GenerationRow.attempt)
            .where(GenerationRow.job_id == job_id)
            .order_by(GenerationRow.generation)
        ).all()
        checkpoint = session.get(CheckpointRow, job_id)
    total = workers.get(job_id, store=store).spec.ga.generations
    expected = [(g, 1 if g <= taken_over_after else 2) for g in range(1, total + 1)]
    assert [tuple(row) for row in written] == expected
    assert (checkpoint.generation, checkpoint.attempt) == expected[-1]


def _attempts(store: Store, job_id: int) -> int:
    return workers.get(job_id, store=store).attempts


def _wait_takeover(store: Store, job_id: int, since: float) -> float:
    """Wait until another claim holds the job; returns the seconds since `since` (monotonic)."""
    wait_until(lambda: _attempts(store, job_id) >= 2, timeout=TAKEOVER_BOUND + 60, what="the takeover", interval=0.02)
    return time.monotonic() - since


def _assert_server_ended_the_silent_transaction(
    pg_server, admin, ports: set[int], log_before: int, *, last_statement: str = FENCED_UPDATE
):
    """The cut-off worker's session waits inside its transaction, holding the job's row lock, until
    the server ends it after `IDLE_TIMEOUT`. `last_statement`: a pattern of the last statement the
    server had of the transaction; `log_before`: how often the server had logged ending one before."""
    [held] = wait_until(
        lambda: [s for s in _sessions(admin, ports) if s.state == "idle in transaction"],
        timeout=10,
        what="the cut-off worker's session to wait inside its transaction",
        interval=0.02,
    )
    assert re.search(last_statement, held.query), held.query
    wait_until(
        lambda: held.pid not in {s.pid for s in _sessions(admin, ports)},
        timeout=IDLE_TIMEOUT + 5,
        what="the server to end the silent transaction",
        interval=0.02,
    )
    assert pg_server.log_path.read_text(errors="replace").count(SERVER_ENDED) > log_before


def _goes_on_working(store: Store, cut: _Worker, other: _Worker, reference_small) -> None:
    """With the other worker stopped, the healed worker claims and runs a new job."""
    other.process.send_signal(signal.SIGTERM)
    assert other.process.wait(timeout=60) == 0
    job_id = workers.submit(SMALL, store=store)
    wait_finished(store, [job_id])
    assert_as_uninterrupted(store, job_id, reference_small)
    assert f"job {job_id}: claimed (attempt 1)" in cut.log()


@pytest.mark.postgres
@pytest.mark.parametrize("where", ["between transactions", "inside a transaction", "inside, never healed"])
def test_a_partitioned_worker_loses_its_job_to_another_and_writes_nothing_to_it(
    where, pg_server, own_pg_url, start_workers, references, reference_small
):
    store = Store(own_pg_url)
    admin = pg_server.admin(make_url(own_pg_url).database)
    log_before = pg_server.log_path.read_text(errors="replace").count(SERVER_ENDED)
    pool = start_workers(own_pg_url, 2, pg_server=pg_server)
    job_id = workers.submit(_job_spec(SEEDS[0]), store=store)
    wait_until(lambda: generations_of(store, job_id) >= 2, timeout=120, what="two generations")
    cut, other = _holder(store, job_id, pool)
    if where == "between transactions":
        cut.proxy.partition_between_transactions()
    else:
        cut.proxy.partition_after(FENCED_UPDATE, followed_by=GENERATION_INSERT)
    wait_until(cut.proxy.partitioned.is_set, timeout=30, what="the partition")
    since, ports = cut.proxy.partitioned_at, cut.proxy.server_ports()
    # all the cut-off worker wrote: nothing of its writer was in flight, or it is held, rolled back after
    written_before = generations_of(store, job_id)
    assert workers.get(job_id, store=store).status is JobStatus.RUNNING, "the job ended first: make JOB longer"
    if where == "between transactions":
        assert not _busy(admin, ports)  # nothing of the cut-off worker open on the server
    else:
        _assert_server_ended_the_silent_transaction(pg_server, admin, ports, log_before)

    assert _wait_takeover(store, job_id, since) <= TAKEOVER_BOUND
    if where != "inside, never healed":
        cut.proxy.heal()  # its held writes reach the server while the other worker runs the job
    wait_finished(store, [job_id])
    assert_as_uninterrupted(store, job_id, references[SEEDS[0]])
    assert_written_once_in_turn(store, job_id, taken_over_after=written_before)

    if where == "between transactions":
        # the held writes were answered UPDATE 0: the worker found its lease lost, and said so
        wait_until(lambda: f"job {job_id}: attempt 1 {LEASE_LOST}" in cut.log(), timeout=60, what="the lost lease")
        expected = {"attempts": 2, "releases": 0, "store_faults": 0, "lost_leases": 1}
    elif where == "inside a transaction":
        # the server had ended its session: a store fault, counted once the store answered
        wait_until(lambda: f"job {job_id}: {TAKEN_OVER}" in cut.log(), timeout=60, what="the fault to be counted")
        expected = {"attempts": 2, "releases": 0, "store_faults": 1, "lost_leases": 0}
    else:
        assert cut.process.poll() is None and f"job {job_id}: attempt 1" not in cut.log()  # still cut off
        expected = {"attempts": 2, "releases": 0, "store_faults": 0, "lost_leases": 1}
    assert claim_counts(store, job_id) == expected
    if where != "inside, never healed":
        _goes_on_working(store, cut, other, reference_small)
    for worker in pool:
        assert_no_failure_logged(worker.log())
    admin.dispose()
    store.dispose()


def _stopped(process) -> None:
    """Wait until `process`, a child sent SIGSTOP, has stopped (the signal takes effect asynchronously)."""
    _, status = os.waitpid(process.pid, os.WUNTRACED)  # reports the stop; the child is not reaped
    assert os.WIFSTOPPED(status), status


@pytest.mark.postgres
def test_a_worker_frozen_inside_a_write_on_postgres_loses_its_job_and_writes_nothing_after(
    pg_server, own_pg_url, start_workers, references
):
    """The proxy only picks the moment (just after the fenced UPDATE reached the server): it heals
    as soon as the worker is frozen, so that the worker is stopped, not cut off."""
    store = Store(own_pg_url)
    admin = pg_server.admin(make_url(own_pg_url).database)
    log_before = pg_server.log_path.read_text(errors="replace").count(SERVER_ENDED)
    pool = start_workers(own_pg_url, 2, pg_server=pg_server)
    job_id = workers.submit(_job_spec(SEEDS[0]), store=store)
    wait_until(lambda: generations_of(store, job_id) >= 2, timeout=120, what="two generations")
    frozen, other = _holder(store, job_id, pool)
    frozen.proxy.partition_after(FENCED_UPDATE, followed_by=GENERATION_INSERT)
    wait_until(frozen.proxy.partitioned.is_set, timeout=30, what="the worker's next write")
    written_before = generations_of(store, job_id)  # the write it is frozen in is rolled back
    frozen.process.send_signal(signal.SIGSTOP)
    try:
        _stopped(frozen.process)
        since, ports = frozen.proxy.partitioned_at, frozen.proxy.server_ports()
        frozen.proxy.heal()  # the held generation row reaches the server too, inside the same transaction
        _assert_server_ended_the_silent_transaction(
            pg_server, admin, ports, log_before, last_statement=f"{FENCED_UPDATE}|{GENERATION_INSERT}"
        )
        assert _wait_takeover(store, job_id, since) <= TAKEOVER_BOUND
    finally:
        frozen.process.send_signal(signal.SIGCONT)
    wait_until(lambda: f"job {job_id}: {TAKEN_OVER}" in frozen.log(), timeout=60, what="the frozen worker to notice")
    wait_finished(store, [job_id])
    assert_as_uninterrupted(store, job_id, references[SEEDS[0]])
    assert_written_once_in_turn(store, job_id, taken_over_after=written_before)
    assert claim_counts(store, job_id) == {"attempts": 2, "releases": 0, "store_faults": 1, "lost_leases": 0}
    for worker in pool:
        assert_no_failure_logged(worker.log())
    admin.dispose()
    store.dispose()


# SQLite's WAL locks are POSIX locks on bytes of the -shm file; the write lock is byte 120
# (WALINDEX_LOCK_OFFSET + WAL_WRITE_LOCK in SQLite's wal.c), held from BEGIN IMMEDIATE to the commit
_WAL_WRITE_LOCK_BYTE = 120


def _holds_write_lock(pid: int, database: str) -> bool:
    """Whether process `pid` holds the WAL write lock of the SQLite file `database` (/proc/locks)."""
    shm = os.stat(f"{database}-shm")
    for line in Path("/proc/locks").read_text().splitlines():
        fields = line.split()
        if "->" in fields:  # a waiter, not a holder
            continue
        kind, holder, file_id, start, end = fields[1], fields[4], fields[5], fields[6], fields[7]
        if kind != "POSIX" or fields[3] != "WRITE" or int(holder) != pid:
            continue
        if int(file_id.split(":")[-1]) == shm.st_ino and int(start) <= _WAL_WRITE_LOCK_BYTE <= int(end):
            return True
    return False


def _freeze_inside_a_write(process, database: str) -> bool:
    """SIGSTOP `process`; True if it holds the write lock of `database` (frozen inside a write), else
    SIGCONT it and False."""
    process.send_signal(signal.SIGSTOP)
    _stopped(process)
    if _holds_write_lock(process.pid, database):
        return True
    process.send_signal(signal.SIGCONT)
    return False


def test_a_worker_frozen_inside_a_write_on_sqlite_stalls_the_others_and_loses_no_job(sqlite_url, start_workers):
    """SQLite has one write lock, and the frozen worker holds it: nobody can take its job over, and
    every other writer waits (as store faults) until it resumes."""
    references = {seed: workers.run(workers.validate_spec(_job_spec(seed, LONG_JOB))) for seed in SEEDS}
    store = Store(sqlite_url)
    migrate.upgrade(store)
    database = make_url(sqlite_url).database
    pool = start_workers(sqlite_url, 2, sqlite_busy_timeout_seconds=0.5)
    jobs = {workers.submit(_job_spec(seed, LONG_JOB), store=store): seed for seed in SEEDS}
    wait_until(
        lambda: all(generations_of(store, job_id) >= 2 for job_id in jobs), timeout=120, what="both jobs running"
    )
    frozen = pool[0]
    wait_until(lambda: _freeze_inside_a_write(frozen.process, database), timeout=60, what="a freeze inside a write")
    try:
        frozen_at = time.monotonic()
        assert all(workers.get(job_id, store=store).status is JobStatus.RUNNING for job_id in jobs)
        # the other worker's writes wait out their busy timeout and fail: store faults, its job interrupted
        wait_until(lambda: "database is locked" in pool[1].log(), timeout=30, what="the other worker to wait")
        # past a lease: every lease has expired, and no claim could take a job over
        time.sleep(max(0.0, LEASE + 1.0 - (time.monotonic() - frozen_at)))
        assert _holds_write_lock(frozen.process.pid, database)
        assert all(_attempts(store, job_id) == 1 for job_id in jobs)
    finally:
        frozen.process.send_signal(signal.SIGCONT)
    wait_finished(store, jobs, timeout=180)
    for job_id, seed in jobs.items():
        assert_as_uninterrupted(store, job_id, references[seed])
        counts = claim_counts(store, job_id)
        assert counts["lost_leases"] == 0 and counts["attempts"] == 1 + counts["store_faults"], counts
    assert sum(claim_counts(store, job_id)["store_faults"] for job_id in jobs) >= 1
    for worker in pool:
        assert_no_failure_logged(worker.log())
    store.dispose()
