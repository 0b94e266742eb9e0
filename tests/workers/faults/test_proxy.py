"""The partition tests' proxy (`proxy.PgProxy`) against the tests' own server: it forwards, it cuts
where it is armed to, it holds everything while cut, and a heal delivers what it held, in order."""

from __future__ import annotations

import threading

import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.pool import NullPool

from tests.helpers.jobs import wait_until

from .proxy import PgProxy


@pytest.fixture
def through(pg_server):
    """(proxy, engine through it, admin engine on the server)."""
    proxy = PgProxy(pg_server.port)
    engine = create_engine(proxy.url("postgres"), poolclass=NullPool, connect_args={"connect_timeout": 30})
    admin = pg_server.admin()
    yield proxy, engine, admin
    proxy.close()
    engine.dispose()
    admin.dispose()


def _states(admin, proxy: PgProxy) -> list[tuple[str, str]]:
    with admin.connect() as connection:
        rows = connection.execute(
            text("SELECT state, query FROM pg_stat_activity WHERE client_port = ANY(:ports)"),
            {"ports": sorted(proxy.server_ports())},
        )
        return [(row.state, row.query) for row in rows]


def _in_thread(function) -> tuple[threading.Thread, dict]:
    outcome: dict = {}

    def run():
        try:
            outcome["value"] = function()
        except Exception as exc:  # noqa: BLE001 - handed to the test
            outcome["error"] = exc

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread, outcome


def test_a_partition_after_a_statement_leaves_the_server_inside_the_transaction(through):
    proxy, engine, admin = through

    def transaction():
        with engine.begin() as connection:
            connection.execute(text("SELECT 41 + :x"), {"x": 1})
            return connection.execute(text("SELECT 'after'")).scalar_one()

    proxy.partition_after(r"^SELECT 41", followed_by=r"^SELECT 'after'")
    thread, outcome = _in_thread(transaction)
    assert proxy.partitioned.wait(30)
    # the server ran the first statement and waits for the next, which the proxy holds
    wait_until(
        lambda: _states(admin, proxy) == [("idle in transaction", "SELECT 41 + $1")],
        timeout=10,
        what="the server to wait in it",
    )
    thread.join(timeout=0.5)
    assert thread.is_alive() and not outcome
    proxy.heal()
    thread.join(timeout=30)
    assert outcome == {"value": "after"}


def test_a_partition_between_transactions_holds_the_next_request_whole(through):
    proxy, engine, admin = through
    with engine.connect() as idle, engine.connect() as busy:  # two connections, neither in a transaction
        idle.execute(text("SELECT 1"))
        idle.commit()
        proxy.partition_between_transactions()
        thread, outcome = _in_thread(lambda: busy.execute(text("SELECT 2")).scalar_one())
        assert proxy.partitioned.wait(30)
        assert {state for state, _ in _states(admin, proxy)} == {"idle"}  # nothing of the request arrived
        thread.join(timeout=0.5)
        assert thread.is_alive() and not outcome
        # a connection opened meanwhile reaches the server only after the heal
        opened, opened_outcome = _in_thread(lambda: engine.connect().close())
        opened.join(timeout=0.5)
        assert opened.is_alive()
        proxy.heal()
        thread.join(timeout=30)
        opened.join(timeout=30)
        assert outcome == {"value": 2} and opened_outcome == {"value": None}
        busy.rollback()
