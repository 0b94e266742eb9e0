"""The `hexarot-tune` command line: the console script, `db upgrade`, `worker` options."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from app.cli import app
from tests.helpers.jobs import REPO
from workers.settings import get_settings
from workers.store import migrate
from workers.store.database import Store

runner = CliRunner()


def test_help_lists_the_commands():
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0
    assert "worker" in result.output and "db" in result.output
    result = runner.invoke(app, ["worker", "--help"])
    assert "--concurrency" in result.output and "--once" in result.output
    assert "upgrade" in runner.invoke(app, ["db", "--help"]).output


def test_db_upgrade_creates_the_schema(sqlite_url, monkeypatch):
    monkeypatch.setenv("HEXAROT_DATABASE_URL", sqlite_url)
    get_settings.cache_clear()
    result = runner.invoke(app, ["db", "upgrade"])
    assert result.exit_code == 0, result.output
    assert f"is at revision {migrate.head_revision()}" in result.output
    assert migrate.current_revision(Store(sqlite_url)) == migrate.head_revision()


def test_db_upgrade_reports_an_unreachable_store(monkeypatch):
    monkeypatch.setenv("HEXAROT_DATABASE_URL", "postgresql+psycopg://nobody:hunter2@127.0.0.1:1/none?connect_timeout=1")
    get_settings.cache_clear()
    result = runner.invoke(app, ["db", "upgrade"])
    assert result.exit_code == 1
    assert "127.0.0.1" in result.output and "hunter2" not in result.output


def test_the_worker_refuses_a_bad_concurrency():
    result = runner.invoke(app, ["worker", "--concurrency", "0"])
    assert result.exit_code != 0


@pytest.mark.slow
def test_the_console_script_is_installed(sqlite_url):
    script = Path(sys.executable).with_name("hexarot-tune")
    if not script.exists():
        pytest.skip("the package is not installed in this environment (pip install -e .)")
    env = {**os.environ, "HEXAROT_DATABASE_URL": sqlite_url}
    done = subprocess.run(
        [str(script), "db", "upgrade"], env=env, cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert f"is at revision {migrate.head_revision()}" in done.stdout


def test_the_worker_reports_an_unreachable_store(monkeypatch):
    monkeypatch.setenv("HEXAROT_DATABASE_URL", "postgresql+psycopg://nobody@127.0.0.1:1/none?connect_timeout=1")
    get_settings.cache_clear()
    result = runner.invoke(app, ["worker", "--once"])
    assert result.exit_code == 1
    assert "error: migrating the job store" in result.output
