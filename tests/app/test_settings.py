"""ApiSettings: the workers' settings plus the service's, from HEXAROT_* variables; the store of
the workers' `get_store`."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from app.api.main import create_app
from app.api.settings import ApiSettings, get_settings
from workers.settings import Settings
from workers.settings import get_settings as get_worker_settings
from workers.store.database import get_store


def test_the_token_is_hidden_an_empty_one_is_none_and_the_port_is_read(monkeypatch):
    monkeypatch.setenv("HEXAROT_API_TOKEN", "hunter2")
    settings = ApiSettings()
    assert settings.api_token.get_secret_value() == "hunter2" and "hunter2" not in repr(settings)
    monkeypatch.setenv("HEXAROT_API_TOKEN", "")
    assert ApiSettings().api_token is None
    monkeypatch.setenv("HEXAROT_PORT", "9001")
    assert ApiSettings().port == 9001 and ApiSettings().host == "127.0.0.1"


def test_they_extend_the_workers_settings(monkeypatch, tmp_path):
    monkeypatch.setenv("HEXAROT_DATABASE_URL", f"sqlite:///{tmp_path / 'x.db'}")
    monkeypatch.setenv("HEXAROT_LEASE_SECONDS", "12")
    settings = get_settings()
    assert isinstance(settings, Settings) and settings.lease_seconds == 12.0
    assert settings.database_url.endswith("x.db")
    assert get_settings() is settings  # read once


@pytest.mark.parametrize("variable", ["HEXAROT_PORT=70000", "HEXAROT_EVENTS_POLL_SECONDS=0"])
def test_bad_values_are_refused(monkeypatch, variable):
    name, value = variable.split("=")
    monkeypatch.setenv(name, value)
    with pytest.raises(ValidationError):
        ApiSettings()


def test_they_are_read_through_the_workers_settings(monkeypatch, tmp_path):
    monkeypatch.setenv("HEXAROT_LEASE_SECONDS", "12")
    workers_settings = get_worker_settings()
    monkeypatch.setenv("HEXAROT_LEASE_SECONDS", "13")  # too late: the workers' settings are read once
    monkeypatch.setenv("HEXAROT_PORT", "9002")
    settings = get_settings()
    assert settings.lease_seconds == workers_settings.lease_seconds == 12.0 and settings.port == 9002


def test_the_apps_store_is_the_workers_store_of_its_url(tmp_path):
    settings = ApiSettings(database_url=f"sqlite:///{tmp_path / 'x.db'}")
    assert create_app(settings, migrate=False).state.store is get_store(settings)
