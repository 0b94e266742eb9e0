"""The API's description and its documentation pages, which work without internet.

- `GET /openapi.json`: the OpenAPI document;
- `GET /docs`: Swagger UI; `GET /redoc`: Redoc; `GET /licences`: the vendored assets and their licences;
- `GET /static/vendor/<name>-<version>/<file>`: the assets, vendored into the package verbatim from
  their npm tarballs (`scripts/vendor-docs.sh` fetches them again). The version in the path is the
  cache-buster, so they are served with a year's `Cache-Control` and `immutable`.

None of these hold data (the API's shape is no secret), so they are public even when the service has
a token. The pages answer with a content-security policy that allows only the service's own origin:
FastAPI's page templates hold one inline script (Swagger UI's start) or style (Redoc's margins),
allowed by their SHA-256 digest rather than by `'unsafe-inline'`; Redoc's own styles are inserted
by its script (styled-components), which CSP allows only as `'unsafe-inline'` styles; images may be
`data:` URIs (Swagger UI's stylesheet draws its icons so), and Redoc's search runs in a `blob:` worker.
"""

from __future__ import annotations

import base64
import hashlib
import html
import re
from dataclasses import dataclass
from importlib import resources

from fastapi import FastAPI
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.responses import HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles

__all__ = ["Vendored", "VENDORED", "SWAGGER_UI", "REDOC", "STATIC_PREFIX", "PUBLIC_PATHS", "install_docs"]

STATIC_PREFIX = "/static"
PUBLIC_PATHS = ("/openapi.json", "/docs", "/redoc", "/licences")
"""The pages of this module (and everything under STATIC_PREFIX): no token needed."""

LONG_CACHE = "public, max-age=31536000, immutable"


@dataclass(frozen=True)
class Vendored:
    """A front-end package copied into `app/api/static/vendor/<name>-<version>/`: the `files` the
    pages load and the `licence_files` that come with them, as they are in its npm tarball."""

    name: str
    version: str
    licence: str
    """SPDX identifier, as the package's `package.json` declares it."""
    homepage: str
    files: tuple[str, ...]
    licence_files: tuple[str, ...]

    @property
    def folder(self) -> str:
        return f"{self.name}-{self.version}"

    def url(self, file: str) -> str:
        return f"{STATIC_PREFIX}/vendor/{self.folder}/{file}"

    def resource(self, file: str) -> resources.abc.Traversable:
        """The packaged file (works from a wheel as from a checkout)."""
        return resources.files("app.api").joinpath("static", "vendor", self.folder, file)


SWAGGER_UI = Vendored(
    name="swagger-ui-dist",
    version="5.36.0",
    licence="Apache-2.0",
    homepage="https://github.com/swagger-api/swagger-ui",
    files=("swagger-ui-bundle.js", "swagger-ui.css", "favicon-32x32.png"),
    licence_files=("LICENSE", "NOTICE", "swagger-ui-bundle.js.LICENSE.txt"),
)
REDOC = Vendored(
    name="redoc",
    version="2.5.4",
    licence="MIT",
    homepage="https://github.com/Redocly/redoc",
    files=("redoc.standalone.js",),
    licence_files=("LICENSE", "redoc.standalone.js.LICENSE.txt"),
)
VENDORED = (SWAGGER_UI, REDOC)

TITLE = "hexarot-tune API"


class _VersionedFiles(StaticFiles):
    """Static files whose path holds their version: cached for a year, never sniffed."""

    def file_response(self, *args, **kwargs):
        response = super().file_response(*args, **kwargs)
        response.headers["Cache-Control"] = LONG_CACHE
        response.headers["X-Content-Type-Options"] = "nosniff"
        return response


def _digests(page: str, tag: str) -> str:
    found = re.findall(rf"<{tag}>(.*?)</{tag}>", page, flags=re.DOTALL)
    return "".join(f" 'sha256-{base64.b64encode(hashlib.sha256(body.encode()).digest()).decode()}'" for body in found)


def content_security_policy(page: str, *, inserted_styles: bool = False) -> str:
    """The policy of `page`: only this origin, plus the page's own inline scripts and styles by
    digest; `inserted_styles` for a script that inserts `<style>` elements (Redoc)."""
    styles = " 'unsafe-inline'" if inserted_styles else _digests(page, "style")
    return (
        "default-src 'self'; "
        f"script-src 'self'{_digests(page, 'script')}; "
        f"style-src 'self'{styles}; "
        "img-src 'self' data:; font-src 'self'; connect-src 'self'; worker-src 'self' blob:; "
        "object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'"
    )


def _page(page: str, **policy) -> HTMLResponse:
    headers = {"Content-Security-Policy": content_security_policy(page, **policy), "X-Content-Type-Options": "nosniff"}
    return HTMLResponse(page, headers=headers)


def _licences_page() -> str:
    rows = []
    for package in VENDORED:
        links = ", ".join(
            f'<a href="{html.escape(package.url(name))}">{html.escape(name)}</a>' for name in package.licence_files
        )
        rows.append(
            f'<tr><td><a href="{html.escape(package.homepage)}">{html.escape(package.name)}</a></td>'
            f"<td>{html.escape(package.version)}</td><td>{html.escape(package.licence)}</td>"
            f"<td>{html.escape(', '.join(package.files))}</td><td>{links}</td></tr>"
        )
    return (
        f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{TITLE}: licences</title>'
        f'<link rel="icon" href="{SWAGGER_UI.url("favicon-32x32.png")}"></head><body>'
        "<h1>Vendored front-end assets and their licences</h1>"
        '<p>The documentation pages <a href="/docs">/docs</a> and <a href="/redoc">/redoc</a> load '
        "only these files, served by the service itself, copied unchanged from their npm packages.</p>"
        "<table><thead><tr><th>package</th><th>version</th><th>licence</th><th>files served</th>"
        f"<th>licence texts</th></tr></thead><tbody>{''.join(rows)}</tbody></table></body></html>"
    )


def install_docs(app: FastAPI) -> None:
    """Serve the document, the pages and the assets of the module docstring on `app`, public."""
    swagger = get_swagger_ui_html(
        openapi_url="/openapi.json",
        title=TITLE,
        swagger_js_url=SWAGGER_UI.url("swagger-ui-bundle.js"),
        swagger_css_url=SWAGGER_UI.url("swagger-ui.css"),
        swagger_favicon_url=SWAGGER_UI.url("favicon-32x32.png"),
        # Swagger UI would send the document to validator.swagger.io for its badge
        swagger_ui_parameters={"validatorUrl": None},
    ).body.decode()
    redoc = get_redoc_html(
        openapi_url="/openapi.json",
        title=TITLE,
        redoc_js_url=REDOC.url("redoc.standalone.js"),
        redoc_favicon_url=SWAGGER_UI.url("favicon-32x32.png"),
        with_google_fonts=False,
    ).body.decode()
    licences = _licences_page()

    @app.get("/openapi.json", include_in_schema=False)
    def openapi_document() -> JSONResponse:
        return JSONResponse(app.openapi())

    @app.get("/docs", include_in_schema=False)
    def docs_page() -> HTMLResponse:
        return _page(swagger)

    @app.get("/redoc", include_in_schema=False)
    def redoc_page() -> HTMLResponse:
        return _page(redoc, inserted_styles=True)

    @app.get("/licences", include_in_schema=False)
    def licences_page() -> HTMLResponse:
        return _page(licences)

    app.mount(STATIC_PREFIX, _VersionedFiles(packages=[("app.api", "static")]), name="static")
