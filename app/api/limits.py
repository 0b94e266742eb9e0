"""What a request body may be, checked before any route reads it: at most `HEXAROT_MAX_BODY_BYTES`
(413 otherwise) and JSON (415 otherwise).

`BodyGuard` is pure ASGI middleware, so the limit holds however the body arrives: a declared
`Content-Length` over the limit is refused before a byte of the body is read, and a body sent in
chunks (no length declared, or a length that lies) is counted as it streams and refused as soon as
it passes the limit, so the service never holds more than the limit of one body. A body must be
declared JSON (`Content-Type: application/json`, or a `+json` type); no body at all is no body
(`POST /jobs` without one is the default job), whatever its type says. `document_limits` declares
both answers in the OpenAPI document for every operation that takes a body.
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI, status
from starlette.datastructures import Headers
from starlette.exceptions import HTTPException
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

__all__ = ["BodyGuard", "BodyTooLarge", "document_limits", "is_json"]

_BODY_METHODS = frozenset({"POST", "PUT", "PATCH"})
"""The methods whose body a route reads; a body sent with another is ignored, but still limited."""


def _media_type(content_type: str | None) -> str:
    return (content_type or "").split(";", 1)[0].strip().lower()


def is_json(content_type: str | None) -> bool:
    """Whether a `Content-Type` declares JSON: `application/json` or `application/<x>+json`."""
    media = _media_type(content_type)
    return media == "application/json" or (media.startswith("application/") and media.endswith("+json"))


def too_large_detail(limit: int) -> str:
    return f"the request body is larger than {limit} bytes (HEXAROT_MAX_BODY_BYTES)"


def not_json_detail(content_type: str | None) -> str:
    given = _media_type(content_type)[:80] or "none"  # the type alone: its parameters may be long
    return f"the request body must be JSON: send `Content-Type: application/json` (got {given})"


class BodyTooLarge(HTTPException):
    """Raised from `receive` once a streamed body passes the limit; answered 413 by the app's
    handler for HTTP errors (FastAPI lets an HTTPException from reading the body through)."""

    def __init__(self, limit: int) -> None:
        # close the connection: the rest of the body is still on its way and will not be read
        super().__init__(status.HTTP_413_CONTENT_TOO_LARGE, too_large_detail(limit), headers={"Connection": "close"})


class BodyGuard:
    """ASGI middleware: 413 for a body over `max_bytes`, 415 for a body that is not JSON."""

    def __init__(self, app: ASGIApp, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = Headers(scope=scope)
        declared = headers.get("content-length", "").strip()
        length = int(declared) if declared.isdigit() else None
        chunked = "chunked" in headers.get("transfer-encoding", "").lower()
        has_body = chunked or (length is not None and length > 0)
        if has_body and scope["method"] in _BODY_METHODS and not is_json(headers.get("content-type")):
            await _refuse(scope, receive, send, 415, not_json_detail(headers.get("content-type")))
            return
        if length is not None and length > self.max_bytes:
            await _refuse(scope, receive, send, 413, too_large_detail(self.max_bytes))
            return

        received = 0
        started = False

        async def limited() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    raise BodyTooLarge(self.max_bytes)
            return message

        async def watched(message: Message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, limited, watched)
        except BodyTooLarge:  # read outside a route's error handling (none does today)
            if started:
                raise
            await _refuse(scope, receive, send, 413, too_large_detail(self.max_bytes))


async def _refuse(scope: Scope, receive: Receive, send: Send, code: int, detail: str) -> None:
    # the body is not read: close the connection rather than leave it in the stream
    response = JSONResponse({"detail": detail}, status_code=code, headers={"Connection": "close"})
    await response(scope, receive, send)


_LIMIT_RESPONSES: dict[str, str] = {
    "413": "The body is larger than HEXAROT_MAX_BODY_BYTES",
    "415": "The body is not declared JSON (`Content-Type: application/json`)",
}


def document_limits(app: FastAPI) -> None:
    """Declare 413 and 415 (body `ErrorPublic`) on every operation of `app`'s document that takes
    a body, wherever its route is defined."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            document = generate()
            for item in document.get("paths", {}).values():
                for operation in item.values():
                    if isinstance(operation, dict) and "requestBody" in operation:
                        responses = operation.setdefault("responses", {})
                        for code, description in _LIMIT_RESPONSES.items():
                            responses.setdefault(code, _error(description))
        return app.openapi_schema

    app.openapi = openapi


def _error(description: str) -> dict[str, Any]:
    schema = {"$ref": "#/components/schemas/ErrorPublic"}
    return {"description": description, "content": {"application/json": {"schema": schema}}}
