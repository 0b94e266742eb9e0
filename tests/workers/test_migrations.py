"""Migrations: up, down and up again on both backends; the result is exactly the models' schema."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import inspect, text

import workers
from tests.helpers.jobs import REPO, TINY
from workers.errors import SchemaOutdated, StoreError
from workers.store import migrate
from workers.store.database import Store
from workers.store.models import Base

TABLES = {"jobs", "generations", "checkpoints", "idempotency_keys", "workers", "fronts", "alembic_version"}


def _tables(store) -> set[str]:
    return set(inspect(store.engine).get_table_names())


def _schema_diff(store) -> list:
    with store.engine.connect() as connection:
        context = MigrationContext.configure(connection, opts={"compare_type": True, "compare_server_default": True})
        return compare_metadata(context, Base.metadata)


def test_upgrade_downgrade_upgrade(store_url):
    store = Store(store_url)
    assert migrate.current_revision(store) is None and _tables(store) == set()
    migrate.upgrade(store)
    assert migrate.current_revision(store) == migrate.head_revision()
    assert _tables(store) == TABLES
    assert _schema_diff(store) == []  # the migrations build exactly the models
    workers.submit(TINY, store=store)

    migrate.downgrade(store, "base")
    assert migrate.current_revision(store) is None
    assert _tables(store) <= {"alembic_version"}

    migrate.upgrade(store)
    assert _tables(store) == TABLES and _schema_diff(store) == []
    store.dispose()
    again = Store(store_url)
    assert workers.get(workers.submit(TINY, store=again), store=again).id == 1  # an empty store again
    again.dispose()


def test_upgrading_twice_changes_nothing(store_url):
    store = Store(store_url)
    migrate.upgrade(store)
    migrate.upgrade(store)
    assert migrate.current_revision(store) == migrate.head_revision()
    store.dispose()


@pytest.mark.slow
def test_workers_starting_together_apply_the_migrations_once(store_url, tmp_path):
    """Several `hexarot-tune db upgrade` at once on an empty database (as workers starting together)."""
    env = {**os.environ, "HEXAROT_DATABASE_URL": store_url, "PYTHONPATH": str(REPO)}
    processes = [
        subprocess.Popen(
            [sys.executable, "-m", "app.cli", "db", "upgrade"],
            cwd=REPO,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
        )
        for _ in range(3)
    ]
    outputs = [p.communicate(timeout=120)[0].decode() for p in processes]
    assert [p.returncode for p in processes] == [0, 0, 0], outputs
    assert all(f"is at revision {migrate.head_revision()}" in out for out in outputs)
    store = Store(store_url)
    assert migrate.current_revision(store) == migrate.head_revision() and _schema_diff(store) == []
    store.dispose()


def test_the_migrations_ship_with_the_package():
    import migrations

    folder = migrations.__path__[0]
    assert os.path.isfile(os.path.join(folder, "env.py"))
    assert os.path.isfile(os.path.join(folder, "script.py.mako"))
    assert migrate.head_revision() == "0006"


def test_upgrading_a_0001_store_keeps_its_jobs(store_url):
    """A store made by the first release gains the service's tables and keeps its jobs and history."""
    store = Store(store_url)
    migrate.upgrade(store, "0001")
    assert migrate.current_revision(store) == "0001" and "workers" not in _tables(store)
    with store.write() as session:  # the 0001 schema: only the columns it had
        session.execute(
            text(
                "INSERT INTO jobs (id, spec, spec_hash, status, priority, attempts, releases, cancel_requested, "
                "created_at) VALUES (1, :spec, :hash, 'succeeded', 0, 1, 0, false, '2026-12-13 12:00:00')"
            ),
            {"spec": json.dumps(workers.validate_spec(TINY).model_dump(mode="json")), "hash": "x" * 64},
        )
    migrate.upgrade(store)
    assert _tables(store) == TABLES and _schema_diff(store) == []
    assert workers.get(1, store=store).status is workers.JobStatus.SUCCEEDED
    migrate.downgrade(store, "0001")  # and back: the service's tables go, the jobs stay
    assert "workers" not in _tables(store)
    with store.read() as session:
        assert session.execute(text("SELECT count(*) FROM jobs")).scalar() == 1
    store.dispose()


def test_history_rows_written_before_0006_have_no_feasibility(store_url):
    """Rows written before revision 0006 were never told whether their best was feasible: null, not a guess."""
    store = Store(store_url)
    migrate.upgrade(store, "0005")
    with store.write() as session:  # a job and a generation as the 0005 schema held them
        session.execute(
            text(
                "INSERT INTO jobs (id, spec, spec_hash, status, priority, attempts, releases, cancel_requested, "
                "created_at) VALUES (1, :spec, :hash, 'running', 0, 1, 0, false, '2026-12-13 12:00:00')"
            ),
            {"spec": json.dumps(workers.validate_spec(TINY).model_dump(mode="json")), "hash": "x" * 64},
        )
        session.execute(
            text(
                "INSERT INTO generations (job_id, generation, attempt, evaluations, best_cost, mean_cost, "
                "median_cost, n_diverged, best_gains, elapsed_s, created_at, objective_value, validation_cost) "
                "VALUES (1, 1, 1, 4, 0.5, 0.7, 0.6, 0, :gains, 0.1, '2026-12-13 12:00:01', 0.5, NULL)"
            ),
            {"gains": json.dumps({"K_P": [1e5] * 6})},
        )
    migrate.upgrade(store)
    assert _schema_diff(store) == []
    (row,) = workers.history(1, store=store)
    assert row.feasible is None and row.best_cost == 0.5
    store.dispose()


@pytest.mark.parametrize("revision", ["head"])
def test_offline_sql_renders(revision, sqlite_url, capsys):
    from alembic import command

    config = migrate.alembic_config(Store(sqlite_url))
    config.set_main_option("sqlalchemy.url", sqlite_url)
    command.upgrade(config, revision, sql=True)
    assert "CREATE TABLE jobs" in capsys.readouterr().out


def test_a_store_migrated_by_newer_code_is_refused_clearly(sqlite_url):
    store = Store(sqlite_url)
    migrate.upgrade(store)
    with store.write() as session:
        session.execute(text("UPDATE alembic_version SET version_num = '9999'"))
    with pytest.raises(SchemaOutdated, match="newer hexarot-tune"):
        migrate.check_schema(store)
    with pytest.raises(StoreError, match="9999"):
        migrate.upgrade(store)
    store.dispose()
