"""Settings: HEXAROT_ variables, defaults, a documented default store, nothing built at import."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from tests.helpers.jobs import loaded_by
from workers.settings import Settings, default_database_path, get_settings
from workers.store.database import get_store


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


class _ServiceSettings(Settings):
    """What a service adds to the workers' settings (as the HTTP service's `ApiSettings` does)."""

    port: int = 8000


def test_a_subclass_of_the_settings_is_read_and_cached_the_same_way(monkeypatch, tmp_path):
    monkeypatch.setenv("HEXAROT_PORT", "9001")
    url = f"sqlite:///{tmp_path / 'service.db'}"
    monkeypatch.setenv("HEXAROT_DATABASE_URL", url)
    get_settings.cache_clear()
    service = get_settings(_ServiceSettings)
    assert isinstance(service, _ServiceSettings) and service.port == 9001 and service.database_url == url
    assert get_settings(_ServiceSettings) is service  # cached per class
    assert type(get_settings()) is Settings and get_settings().database_url == url
    # the store of a subclass's settings is the process's store for that URL
    assert get_store(service) is get_store(get_settings()) is get_store()
    assert get_store(service).url == url


def test_a_heartbeat_must_be_shorter_than_the_lease():
    with pytest.raises(ValidationError, match="heartbeat_seconds"):
        Settings(lease_seconds=5, heartbeat_seconds=5)


def test_importing_the_settings_builds_nothing_heavy():
    assert loaded_by("import workers, workers.settings", of=("pymoo", "sim", "sqlalchemy", "numpy")) == []


def test_the_modules_the_cli_imports_load_no_pydantic_sql_numpy_or_sim():
    assert loaded_by("import workers.spec.states, workers.versions") == []
