"""A worker's PostgreSQL sessions bounded by its lease: the rule (`worker_session_options`), and the
settings as a real server shows them (`SHOW`) on a worker's session and on the service's.

The partitions and freezes these bounds are for are tested in `tests/workers/faults/test_partitions.py`.
"""

from __future__ import annotations

import pytest
from sqlalchemy import text

from workers.settings import Settings
from workers.store.connections import worker_session_options
from workers.store.database import Store, get_store

SERVER_SETTINGS = (
    "idle_in_transaction_session_timeout",
    "tcp_keepalives_idle",
    "tcp_keepalives_interval",
    "tcp_keepalives_count",
    "tcp_user_timeout",
)


@pytest.mark.parametrize(
    ("lease", "expected"),
    [
        # lease [s]: idle-in-transaction [ms], keepalive idle [s], interval [s], count, user timeout [ms]
        (30.0, (10_000, 15, 5, 3, 30_000)),  # the default lease
        (6.0, (2_000, 3, 1, 3, 6_000)),
        (4.0, (1_333, 2, 1, 2, 4_000)),
        (3.0, (1_000, 1, 1, 2, 3_000)),
        (2.0, (1_000, 1, 1, 1, 2_000)),  # the tests' FAST_QUEUE
        (0.5, (1_000, 1, 1, 1, 1_000)),  # under the floor of 1 s
        (86_400.0, (28_800_000, 43_200, 14_400, 3, 86_400_000)),  # the longest lease the settings allow
    ],
)
def test_the_rule_for_several_leases(lease, expected):
    assert tuple(worker_session_options(lease)[name] for name in SERVER_SETTINGS) == expected


@pytest.mark.parametrize("lease", [0.1, 1.0, 1.9, 2.0, 2.5, 3.7, 5.0, 7.9, 10.0, 29.5, 30.0, 61.0, 3600.0])
def test_a_dead_peer_is_given_up_within_the_lease_down_to_the_floor(lease):
    options = worker_session_options(lease)
    keepalive_s = options["tcp_keepalives_idle"] + options["tcp_keepalives_interval"] * options["tcp_keepalives_count"]
    assert keepalive_s <= max(lease, 2.0)  # 1 s idle + one 1 s probe at the least
    assert options["tcp_user_timeout"] <= max(lease, 1.0) * 1000
    # a silent transaction ends well inside the lease, so its row lock is gone before the lease expires
    assert options["idle_in_transaction_session_timeout"] == max(1000, round(lease * 1000 / 3))
    assert all(isinstance(value, int) and value >= 1 for value in options.values())


def _shown(store: Store) -> dict[str, str]:
    with store.read() as session:
        return {name: session.execute(text(f"SHOW {name}")).scalar_one() for name in SERVER_SETTINGS}


def _client_parameters(store: Store) -> dict[str, str]:
    """The libpq parameters the store's connection was opened with."""
    with store.engine.connect() as connection:
        return connection.connection.driver_connection.info.get_parameters()


def _expected_shown(lease: float) -> dict[str, str]:
    options = worker_session_options(lease)
    shown = {name: str(value) for name, value in options.items()}
    # SHOW gives the timeout in the unit that states it exactly
    timeout_ms = options["idle_in_transaction_session_timeout"]
    shown["idle_in_transaction_session_timeout"] = (
        f"{timeout_ms // 1000}s" if timeout_ms % 1000 == 0 else f"{timeout_ms}ms"
    )
    return shown


@pytest.mark.postgres
@pytest.mark.parametrize("lease", [6.0, 30.0])
def test_a_worker_session_shows_the_rule_and_the_service_session_the_server_defaults(pg_url, lease):
    settings = Settings(database_url=pg_url, lease_seconds=lease, heartbeat_seconds=1.0)
    worker_store, service_store = Store.for_worker(settings), get_store(settings)
    try:
        assert _shown(worker_store) == _expected_shown(lease)
        # the client's end by the same rule
        client = _client_parameters(worker_store)
        options = worker_session_options(lease)
        assert int(client["tcp_user_timeout"]) == options["tcp_user_timeout"]
        assert int(client["keepalives_idle"]) == options["tcp_keepalives_idle"]
        assert int(client["keepalives_interval"]) * int(client["keepalives_count"]) <= lease
        service = _shown(service_store)
        assert service["idle_in_transaction_session_timeout"] == "0" and service["tcp_user_timeout"] == "0"
        assert "tcp_user_timeout" not in _client_parameters(service_store)
    finally:
        worker_store.dispose()
        service_store.dispose()


@pytest.mark.postgres
def test_the_urls_own_options_and_parameters_win(pg_url):
    url = f"{pg_url}?options=-c%20tcp_keepalives_idle%3D7%20-c%20application_name%3Dops&keepalives_idle=9"
    store = Store.for_worker(Settings(database_url=url, lease_seconds=6.0, heartbeat_seconds=1.0))
    try:
        shown = _shown(store)
        assert shown["tcp_keepalives_idle"] == "7" and shown["idle_in_transaction_session_timeout"] == "2s"
        with store.read() as session:
            assert session.execute(text("SHOW application_name")).scalar_one() == "ops"
        assert _client_parameters(store)["keepalives_idle"] == "9"
    finally:
        store.dispose()


def test_a_worker_store_on_sqlite_is_the_plain_one(sqlite_url):
    store = Store.for_worker(Settings(database_url=sqlite_url, lease_seconds=6.0, heartbeat_seconds=1.0))
    try:
        with store.read() as session:
            assert session.execute(text("PRAGMA journal_mode")).scalar_one() == "wal"
    finally:
        store.dispose()
