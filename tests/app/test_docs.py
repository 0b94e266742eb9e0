"""The API's documentation pages work offline: every asset they load is the package's own, served
with a long cache and a content-security policy of this origin only; they and the document are
public with a token too; the vendored files and their licences are package data."""

from __future__ import annotations

import base64
import hashlib
import re
import tomllib
from fnmatch import fnmatch
from pathlib import Path

import pytest

from app.api.docs import PUBLIC_PATHS, REDOC, SWAGGER_UI, VENDORED
from tests.helpers.service import make_client

TOKEN = "docs-token"
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def guarded(tmp_path_factory):
    url = f"sqlite:///{tmp_path_factory.mktemp('docs') / 'jobs.db'}"
    with make_client(url, api_token=TOKEN) as client:
        yield client


def _loaded(page: str) -> list[str]:
    return re.findall(r'(?:src|href)="([^"]+)"', page)


@pytest.mark.parametrize("path", PUBLIC_PATHS)
def test_the_pages_and_the_document_are_public_with_a_token(guarded, path):
    response = guarded.get(path)
    assert response.status_code == 200, path
    assert guarded.get("/jobs").status_code == 401  # what holds data still needs it


def test_the_document_is_the_apps(guarded):
    document = guarded.get("/openapi.json").json()
    assert document == guarded.app.openapi() and "/jobs" in document["paths"]


@pytest.mark.parametrize(("path", "package"), [("/docs", SWAGGER_UI), ("/redoc", REDOC)])
def test_a_page_loads_only_the_packages_own_assets(guarded, path, package):
    page = guarded.get(path).text
    loaded = _loaded(page)
    assert any(url == package.url(package.files[0]) for url in loaded)
    for url in loaded:
        assert url.startswith("/") and not url.startswith("//"), url
        asset = guarded.get(url)
        assert asset.status_code == 200, url
        assert asset.headers["cache-control"] == "public, max-age=31536000, immutable"
        assert asset.headers["x-content-type-options"] == "nosniff"
    assert "googleapis" not in page and "cdn." not in page and "https://" not in page


def test_assets_have_their_types_and_a_versioned_path(guarded):
    types = {"swagger-ui-bundle.js": "text/javascript", "swagger-ui.css": "text/css", "favicon-32x32.png": "image/png"}
    for file, media_type in types.items():
        url = SWAGGER_UI.url(file)
        assert f"/{SWAGGER_UI.name}-{SWAGGER_UI.version}/" in url
        assert guarded.get(url).headers["content-type"].split(";")[0] == media_type
    assert guarded.get(REDOC.url("nothing.js")).status_code == 404


def _digest(body: str) -> str:
    return "'sha256-" + base64.b64encode(hashlib.sha256(body.encode()).digest()).decode() + "'"


@pytest.mark.parametrize("path", ["/docs", "/redoc", "/licences"])
def test_the_pages_allow_only_this_origin(guarded, path):
    response = guarded.get(path)
    policy = dict(part.strip().split(" ", 1) for part in response.headers["content-security-policy"].split(";"))
    assert policy["default-src"] == "'self'" and policy["object-src"] == "'none'"
    assert policy["connect-src"] == "'self'" and policy["font-src"] == "'self'"
    assert "http" not in response.headers["content-security-policy"]
    assert "'unsafe-inline'" not in policy["script-src"] and "'unsafe-eval'" not in policy["script-src"]
    # an inline script is allowed by its digest: the policy names exactly the page's own
    inline = re.findall(r"<script>(.*?)</script>", response.text, flags=re.DOTALL)
    assert policy["script-src"] == " ".join(["'self'", *map(_digest, inline)])


def test_swagger_ui_asks_no_validator(guarded):
    assert '"validatorUrl": null' in guarded.get("/docs").text


def test_the_licences_page_links_every_licence(guarded):
    page = guarded.get("/licences").text
    for package in VENDORED:
        assert package.name in page and package.version in page and package.licence in page
        for file in package.licence_files:
            assert package.url(file) in _loaded(page)
            text = guarded.get(package.url(file)).text
            assert "copyright" in text.lower() or "licen" in text.lower(), (package.name, file)


def test_every_vendored_file_is_package_data():
    # what a wheel holds of app.api is what these patterns match (setuptools' package-data)
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = config["tool"]["setuptools"]["package-data"]["app.api"]
    folder = ROOT / "app" / "api" / "static" / "vendor"
    on_disk = {str(path.relative_to(ROOT / "app" / "api")) for path in folder.rglob("*") if path.is_file()}
    listed = {f"static/vendor/{p.folder}/{file}" for p in VENDORED for file in (*p.files, *p.licence_files)}
    assert on_disk == listed  # nothing vendored that the licences page does not list
    for name in listed:
        assert any(fnmatch(name, pattern) for pattern in patterns), name
    for package in VENDORED:
        for file in (*package.files, *package.licence_files):
            assert package.resource(file).is_file() and package.resource(file).read_bytes()
