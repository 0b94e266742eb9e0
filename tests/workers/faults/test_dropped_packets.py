"""A partition by dropped packets between a worker and PostgreSQL, each in a network namespace of the
test's (`netns.Link`): what only the TCP timers of `workers.store.connections.worker_session_options`
can see, since no byte and no probe is answered across it (the loopback proxy of
`test_partitions.py` answers them all).

Both ends give the other up within the lease L: the server ends every session of the cut-off
worker, its idle ones too (the server's keepalives and `tcp_user_timeout`; with the kernel's
defaults that takes 2 h 11 min), and the worker notices the server gone (libpq's keepalives and
`tcp_user_timeout`; without them, up to the 15 min of TCP's retransmissions). Healed, the worker
resumes the job from its last checkpoint, bit for bit.

Skipped where the tests are not root or `ip netns` does not work. The bounds asserted are the
issue's: within the lease, plus 5 s for the polling and the machine's load.
"""

from __future__ import annotations

import secrets

import pytest
from sqlalchemy import text

import workers
from tests.helpers.faults import (
    ThrowawayPostgres,
    assert_as_uninterrupted,
    generations_of,
    postgres_bindir,
    wait_finished,
)
from tests.helpers.jobs import log_text, wait_until
from workers.store import migrate
from workers.store.database import Store

from . import netns
from .test_partitions import JOB, LEASE, QUEUE, claim_counts

# slow: a server of its own in a network namespace, partitioned and waited out past leases
pytestmark = [pytest.mark.processes, pytest.mark.postgres, pytest.mark.slow]

DETECTION_BOUND = LEASE + 5.0  # [s] from the partition to each end giving the other up


@pytest.fixture(scope="module")
def reference():
    return workers.run(workers.validate_spec(JOB))


@pytest.fixture
def link():
    reason = netns.unavailable()
    if reason is not None:
        pytest.skip(reason)
    with netns.Link() as created:
        yield created


@pytest.fixture
def server_across(link):
    """A PostgreSQL server of the test's own in the link's server namespace: the worker's side
    reaches it at `netns.SERVER_ADDRESS`, the test through its Unix socket."""
    bindir = postgres_bindir()
    if bindir is None or not (bindir / "initdb").exists():
        pytest.skip("no PostgreSQL server binaries (initdb, postgres) are installed")
    server = ThrowawayPostgres(bindir, namespace=link.server, listen_address=netns.SERVER_ADDRESS)
    with open(server.data / "pg_hba.conf", "a") as hba:  # initdb trusts only local connections
        hba.write(f"host all all {netns.WORKER_ADDRESS}/32 trust\n")
    try:
        server.start()
        yield server
    finally:
        server.stop()


def _worker_sessions(admin, *, listening: bool = False) -> int:
    """The worker's sessions on the server (`listening`: only the idle one it LISTENs on)."""
    query = "SELECT count(*) FROM pg_stat_activity WHERE client_addr = :address"
    if listening:
        query += " AND query LIKE 'LISTEN%'"
    with admin.connect() as connection:
        return connection.execute(text(query), {"address": netns.WORKER_ADDRESS}).scalar_one()


def test_dropped_packets_are_noticed_by_both_ends_within_the_lease(link, server_across, spawn_worker, reference):
    database = f"dropped_{secrets.token_hex(3)}"
    admin = server_across.admin()
    with admin.connect() as connection:
        connection.execute(text(f'CREATE DATABASE "{database}"'))
    store = Store(server_across.url(database))
    on_server = server_across.admin(database)
    try:  # disposed on a failure too: a connection left to the garbage collector fails a later test
        _partition_and_heal(link, store, on_server, spawn_worker, server_across.address_url(database), reference)
    finally:
        for engine in (on_server, admin):
            engine.dispose()
        store.dispose()


def _partition_and_heal(link, store, on_server, spawn_worker, worker_url, reference):
    migrate.upgrade(store)
    cut = spawn_worker(worker_url, prefix=tuple(link.run_in(link.worker)), **QUEUE)
    # an idle worker listens on a connection of its own, opened at its first wait: submitted only
    # then, the job runs beside an idle session, which the server must end too
    wait_until(lambda: _worker_sessions(on_server, listening=True) == 1, timeout=120, what="the worker to listen")
    job_id = workers.submit(JOB, store=store)
    wait_until(lambda: generations_of(store, job_id) >= 2, timeout=120, what="two generations")
    assert _worker_sessions(on_server) >= 2  # a pooled connection or two, and the one that listens

    link.drop()
    try:
        # the server's end: every session of the worker ended, the idle ones too
        wait_until(lambda: _worker_sessions(on_server) == 0, timeout=DETECTION_BOUND, what="the server to end them")
        # the worker's end: it gave the server up
        wait_until(
            lambda: "the job store is unavailable" in log_text(cut),
            timeout=DETECTION_BOUND,
            what="the worker to notice",
        )
        assert workers.get(job_id, store=store).status.finished is False
    finally:
        link.restore()
    wait_finished(store, [job_id])
    assert_as_uninterrupted(store, job_id, reference)
    counts = claim_counts(store, job_id)
    # no lease lost: the only worker resumed the job itself, once the server answered; whether the
    # job's own writes met the fault (a store fault counted) or only its idle and heartbeat sessions
    # did depends on where in a generation the partition fell
    assert counts["lost_leases"] == 0
    assert counts["attempts"] == 1 + counts["store_faults"], counts
    assert "the job store answers again" in log_text(cut)
