"""Dependencies of the routes: the settings, the store, the token check, a job id.

There is a `StoreDep` and no `SessionDep`: the store distinguishes read transactions from write
transactions (`BEGIN IMMEDIATE` on SQLite), so a route passes the store to the `workers` library
functions and each opens the kind of transaction it needs. The settings and the store live on
`app.state`, set by `create_app`; nothing here is built at import time.
"""

from __future__ import annotations

import hmac
from typing import Annotated

from fastapi import Depends, HTTPException, Path, Request, status
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from workers import Store

from .settings import ApiSettings

__all__ = ["get_api_settings", "get_store", "require_token", "SettingsDep", "StoreDep", "JobId", "MAX_ID"]

MAX_ID = 2**31 - 1
"""Largest job id: the store's ids are 32-bit integers, so a larger one is a 422, not a driver error."""


# The dependencies are `async def`: they compute nothing that blocks, and a plain `def` would be run
# in the threadpool, a thread hop each and a wait for a free thread behind the routes' work.
async def get_api_settings(request: Request) -> ApiSettings:
    """The settings the app was created with."""
    return request.app.state.settings


async def get_store(request: Request) -> Store:
    """The app's job store: the workers' store of its settings (`workers.store.database.get_store`, taken by
    `create_app`), read from the app so that a test may give an app a store of its own."""
    return request.app.state.store


SettingsDep = Annotated[ApiSettings, Depends(get_api_settings)]
StoreDep = Annotated[Store, Depends(get_store)]
JobId = Annotated[int, Path(ge=1, le=MAX_ID, description="the job's id")]

_bearer = HTTPBearer(
    auto_error=False,  # no token configured: no header needed; the check below decides
    description="`Authorization: Bearer <HEXAROT_API_TOKEN>`, needed when the service has a token",
)


async def require_token(
    settings: SettingsDep,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
) -> None:
    """Refuse the request with 401 unless the service has no token or the request bears it."""
    expected = settings.api_token
    if expected is None:
        return
    given = b"" if credentials is None else credentials.credentials.encode()
    # constant time: how long the comparison takes must not tell how much of a guess was right
    if not hmac.compare_digest(given, expected.get_secret_value().encode()):
        raise HTTPException(
            status_code=status.HTTP_401_UNAUTHORIZED,
            detail="missing or wrong token: send `Authorization: Bearer <token>`",
            headers={"WWW-Authenticate": "Bearer"},
        )
