"""Settings: HEXAROT_ variables, defaults, a documented default store, nothing built at import."""

from __future__ import annotations

import subprocess
import sys

import pytest
from pydantic import ValidationError

from workers.settings import Settings, default_database_path, get_settings

from .conftest import REPO


def test_defaults(monkeypatch, tmp_path):
    monkeypatch.delenv("HEXAROT_DATABASE_URL")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))
    settings = Settings()
    assert settings.lease_seconds == 30 and settings.heartbeat_seconds == 5
    assert settings.max_attempts == 3
    assert settings.database_url == f"sqlite:///{tmp_path / 'hexarot-tune' / 'jobs.db'}"
    assert default_database_path() == tmp_path / "hexarot-tune" / "jobs.db"


def test_environment_variables_use_the_prefix(monkeypatch):
    monkeypatch.setenv("HEXAROT_LEASE_SECONDS", "2.5")
    monkeypatch.setenv("HEXAROT_HEARTBEAT_SECONDS", "0.5")
    monkeypatch.setenv("HEXAROT_DATABASE_URL", "postgresql+psycopg://u@h/db")
    monkeypatch.setenv("LEASE_SECONDS", "99")  # without the prefix: ignored
    get_settings.cache_clear()
    settings = get_settings()
    assert (settings.lease_seconds, settings.heartbeat_seconds) == (2.5, 0.5)
    assert settings.database_url == "postgresql+psycopg://u@h/db"
    assert get_settings() is settings  # cached


def test_a_heartbeat_must_be_shorter_than_the_lease():
    with pytest.raises(ValidationError, match="heartbeat_seconds"):
        Settings(lease_seconds=5, heartbeat_seconds=5)


def test_importing_the_settings_builds_nothing_heavy():
    code = (
        "import sys, workers, workers.settings; "
        "print(sorted(m for m in ('pymoo', 'sim', 'sqlalchemy', 'numpy') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
