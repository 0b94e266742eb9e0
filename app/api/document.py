"""Print the service's OpenAPI document as docs/openapi.json holds it:
`python -m app.api.document > docs/openapi.json` (app.api.openapi.REGENERATE). The app opens no store."""

from __future__ import annotations

import sys

from .main import create_app
from .openapi import render
from .settings import ApiSettings

__all__ = ["main"]


def main() -> None:
    app = create_app(ApiSettings(database_url="postgresql+psycopg://unused@127.0.0.1:1/unused"), migrate=False)
    sys.stdout.write(render(app.openapi()))


if __name__ == "__main__":
    main()
