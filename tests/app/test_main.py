"""create_app and run_server: the app's routes as documented, the rule on listening without a
token, and what run_server hands uvicorn."""

from __future__ import annotations

import re

import pytest
import uvicorn

import app.api.main as main
from app.api.main import RefusedToListen, check_listen, create_app, run_server
from app.api.settings import ApiSettings, get_settings
from tests.helpers.service import UNREACHABLE_URL
from workers.store import migrate
from workers.store.database import Store


@pytest.mark.parametrize("host", ["127.0.0.1", "127.0.0.2", "::1", "[::1]", "localhost", "LOCALHOST"])
def test_loopback_needs_no_token(host):
    check_listen(ApiSettings(host=host))


@pytest.mark.parametrize("host", ["0.0.0.0", "::", "192.168.1.20", "example.org"])
def test_another_address_needs_a_token(host):
    with pytest.raises(RefusedToListen) as caught:
        check_listen(ApiSettings(host=host))
    message = str(caught.value)
    assert "\n" not in message and host in message
    assert "HEXAROT_API_TOKEN" in message and "HEXAROT_ALLOW_NO_TOKEN=1" in message
    check_listen(ApiSettings(host=host, api_token="t"))
    check_listen(ApiSettings(host=host, allow_no_token=True))


def test_the_rule_reads_the_environment(monkeypatch):
    monkeypatch.setenv("HEXAROT_HOST", "0.0.0.0")
    with pytest.raises(RefusedToListen):
        check_listen(get_settings())
    monkeypatch.setenv("HEXAROT_ALLOW_NO_TOKEN", "1")
    get_settings.cache_clear()
    check_listen(get_settings())


def test_run_server_refuses_before_it_touches_anything(monkeypatch):
    monkeypatch.setattr(uvicorn, "run", lambda *a, **k: pytest.fail("uvicorn must not start"))
    with pytest.raises(RefusedToListen):
        run_server(ApiSettings(host="0.0.0.0", database_url=UNREACHABLE_URL))


def test_run_server_migrates_then_runs_uvicorn(monkeypatch, sqlite_url):
    calls = []
    monkeypatch.setattr(uvicorn, "run", lambda app, **kwargs: calls.append((app, kwargs)))
    run_server(ApiSettings(database_url=sqlite_url, port=8123, api_token="t", host="0.0.0.0"))
    [(app, kwargs)] = calls
    assert kwargs["host"] == "0.0.0.0" and kwargs["port"] == 8123 and kwargs["lifespan"] == "on"
    assert app.state.settings.port == 8123
    assert migrate.current_revision(Store(sqlite_url)) == migrate.head_revision()


def test_creating_the_app_connects_to_nothing():
    app = create_app(ApiSettings(database_url=UNREACHABLE_URL))  # would fail if it connected
    assert app.state.store.url == UNREACHABLE_URL


def test_the_module_docstring_names_every_route():
    documented = set(re.findall(r"`(?:GET|POST|DELETE) (/[^ `?]*)", main.__doc__))
    app = create_app(ApiSettings())
    served = set(app.openapi()["paths"])
    pages = {"/openapi.json", "/docs", "/redoc", "/licences", "/static/…"}  # app.api.docs: not in the document
    assert pages <= documented
    assert served == {path.replace("{id}", "{job_id}") for path in documented} - pages
