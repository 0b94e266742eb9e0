"""How the service answers what went wrong: the workers' and sim's errors as 4xx, never a 500.

- a request FastAPI rejects, an invalid job spec (`workers.InvalidSpec`) and what sim rejects
  (`sim.SimError`) → 422, all in FastAPI's shape `{"detail": [{"loc", "msg", "type"}]}`, `loc`
  naming the field (`["body", "ga", "population"]`) and `msg` the limit it broke;
- an unknown job (`workers.JobNotFound`) → 404; a job in the wrong state (`workers.JobNotFinished`,
  `workers.JobFinished`), the front of a job that is not a pareto job (`workers.JobNotPareto`)
  and an idempotency key reused with another spec (`workers.IdempotencyConflict`) → 409;
- the store failing (`workers.StoreError`, `workers.SchemaOutdated`) → 503: the request may work
  later, and the log has the detail (the answer does not name the store's address); a fault that
  passes with time (`workers.StoreUnavailable`: the server down or restarting, a dropped
  connection, a full disk, locked) says when to try again (`Retry-After`).
Other errors are `{"detail": "one line"}`; a 405 lists in `Allow` every method of the path; a
body nested deeper than the JSON parser goes → 400. Bodies never hold NaN or infinity (JSON has
neither), and a 422 echoes at most a short excerpt of the input (`workers.spec.jsonable.excerpt`).
"""

from __future__ import annotations

import logging
import re
from typing import Any

from fastapi import FastAPI, Request, Response, status
from fastapi.encoders import jsonable_encoder
from fastapi.exception_handlers import http_exception_handler
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

import sim
from workers import (
    EXCERPT_CHARS,
    IdempotencyConflict,
    InvalidSpec,
    JobFinished,
    JobNotFinished,
    JobNotFound,
    JobNotPareto,
    SchemaOutdated,
    StoreError,
    StoreUnavailable,
    excerpt,
    finite_json,
    spec_field_path,
)

from .schemas import ErrorPublic

__all__ = ["RefusedToListen", "install_handlers", "error_responses"]

log = logging.getLogger(__name__)

RETRY_AFTER_SECONDS = 5
"""What a 503 for a store fault that passes with time tells the client to wait before trying again."""


class RefusedToListen(ValueError):
    """The server refuses to listen on a non-loopback address without a token."""


def _field_loc(field: str) -> list[str]:
    return ["body", *(part for part in field.split(".") if part)]


MSG_CHARS = 300
"""The longest `msg` of a 422 (the checks' own messages are one line, well under it)."""


def _short(value: Any) -> Any:
    """`value` if its JSON is short, else an excerpt of it (a string ending in "…")."""
    if isinstance(value, str):
        return value if len(value) <= EXCERPT_CHARS else value[: EXCERPT_CHARS - 1] + "…"
    text, whole = excerpt(value)
    return value if whole else text


def _bounded(error: dict) -> dict:
    # the echoed input and context are cut to a short excerpt: a body may be a megabyte, or nested
    # a thousand levels deep (an answer must neither repeat the one nor recurse into the other)
    error = dict(error)
    if "input" in error:
        error["input"] = _short(error["input"])
    if isinstance(error.get("ctx"), dict):
        error["ctx"] = {key: _short(value) for key, value in error["ctx"].items()}
    if isinstance(error.get("msg"), str) and len(error["msg"]) > MSG_CHARS:
        error["msg"] = error["msg"][: MSG_CHARS - 1] + "…"
    return error


def _unprocessable(details: list[dict]) -> JSONResponse:
    """422 with `details`, each cut short (`_bounded`)."""
    bounded = [_bounded(error) for error in details]
    return JSONResponse(status_code=status.HTTP_422_UNPROCESSABLE_CONTENT, content={"detail": finite_json(bounded)})


async def _request_invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
    # FastAPI's own answer, except that an echoed NaN (Python's JSON parser accepts `NaN`) is null,
    # that a job spec's error names its field as workers.InvalidSpec does (a check of the whole
    # spec, e.g. a pareto objective with the GA, is about one field, not the body), and that inputs
    # are cut short before they are encoded (the encoder recurses)
    errors = exc.errors()
    if request.url.path == "/jobs":
        errors = [_spec_error(item) for item in errors]
    bounded = jsonable_encoder([_bounded(error) for error in errors])
    return JSONResponse(status_code=status.HTTP_422_UNPROCESSABLE_CONTENT, content={"detail": finite_json(bounded)})


def _spec_error(item: dict) -> dict:
    loc = list(item.get("loc") or ())
    if loc[:1] != ["body"]:
        return item
    return {**item, "loc": ["body", *spec_field_path(loc[1:], item)]}


async def _spec_invalid(_request: Request, exc: InvalidSpec) -> JSONResponse:
    return _unprocessable([{"loc": _field_loc(field), "msg": msg, "type": "value_error"} for field, msg in exc.errors])


async def _sim_invalid(_request: Request, exc: sim.SimError) -> JSONResponse:
    if isinstance(exc, sim.InvalidParameter):
        loc, msg = _field_loc(exc.field), exc.message
    elif isinstance(exc, sim.OutOfReach):
        loc, msg = _field_loc("scenario.trajectory"), str(exc)
    else:
        loc, msg = ["body"], str(exc)
    return _unprocessable([{"loc": loc, "msg": msg, "type": "value_error"}])


def _detail(code: int):
    async def handler(_request: Request, exc: Exception) -> JSONResponse:
        return JSONResponse(status_code=code, content={"detail": str(exc)})

    return handler


async def _store_failed(request: Request, exc: StoreError) -> JSONResponse:
    log.error("%s %s: %s", request.method, request.url.path, exc)
    if isinstance(exc, SchemaOutdated):
        detail = "the job store's schema is not this service's: run `hexarot-tune db upgrade`, then retry"
    else:
        detail = "the job store is unavailable; retry later (the service's log says why)"
    headers = {"Retry-After": str(RETRY_AFTER_SECONDS)} if isinstance(exc, StoreUnavailable) else None
    return JSONResponse(status_code=status.HTTP_503_SERVICE_UNAVAILABLE, content={"detail": detail}, headers=headers)


def _path_pattern(template: str) -> re.Pattern:
    return re.compile("^" + re.sub(r"\\{[^/]+?\\}", "[^/]+", re.escape(template)) + "$")


TOO_DEEP = "the JSON body is nested too deeply to be read"


async def _http_error(request: Request, exc: StarletteHTTPException) -> Response:
    if exc.status_code == status.HTTP_400_BAD_REQUEST and isinstance(exc.__cause__, RecursionError):
        # FastAPI's "There was an error parsing the body": say which error (JSON deeper than the parser goes)
        return JSONResponse(status_code=exc.status_code, content={"detail": TOO_DEEP})
    if exc.status_code != status.HTTP_405_METHOD_NOT_ALLOWED:
        return await http_exception_handler(request, exc)
    # Starlette's `Allow` names the methods of the first route on the path only (GET /jobs hides
    # POST /jobs); RFC 9110 wants every method of the resource: take them from the API's document
    methods: set[str] = set()
    for template, operations in request.app.openapi()["paths"].items():
        if _path_pattern(template).match(request.url.path):
            methods |= {method.upper() for method in operations}
    headers = {**(exc.headers or {}), "Allow": ", ".join(sorted(methods))} if methods else exc.headers
    return JSONResponse(status_code=exc.status_code, content={"detail": exc.detail}, headers=headers)


def install_handlers(app: FastAPI) -> None:
    """Map the errors of the module docstring to their answers on `app`."""
    app.add_exception_handler(StarletteHTTPException, _http_error)
    app.add_exception_handler(RequestValidationError, _request_invalid)
    app.add_exception_handler(InvalidSpec, _spec_invalid)
    app.add_exception_handler(sim.SimError, _sim_invalid)
    app.add_exception_handler(JobNotFound, _detail(status.HTTP_404_NOT_FOUND))
    app.add_exception_handler(JobNotFinished, _detail(status.HTTP_409_CONFLICT))
    app.add_exception_handler(JobFinished, _detail(status.HTTP_409_CONFLICT))
    app.add_exception_handler(JobNotPareto, _detail(status.HTTP_409_CONFLICT))
    app.add_exception_handler(IdempotencyConflict, _detail(status.HTTP_409_CONFLICT))
    app.add_exception_handler(StoreError, _store_failed)  # SchemaOutdated too: it is a StoreError


_DESCRIPTIONS = {
    400: "The body cannot be read (not UTF-8 text, or JSON nested too deeply)",
    401: "The token is missing or wrong (only when the service has one: HEXAROT_API_TOKEN)",
    404: "No job with this id",
    409: "The job's state does not allow this",
    503: "The job store is unavailable, or its schema is not current",
}


def error_responses(*codes: int, streaming: bool = False, **descriptions: str) -> dict[int | str, dict[str, Any]]:
    """OpenAPI `responses` for these error codes, each with the `ErrorPublic` body; `descriptions`
    (keyed `c409=...`) say what a code means for one route. `streaming`: for a route whose own
    media type is not JSON (an event stream), whose errors FastAPI would document as that type."""
    if streaming:  # a reference, not `model`: `model` takes the route's media type
        schema = {"$ref": "#/components/schemas/ErrorPublic"}
        body: dict[str, Any] = {"content": {"application/json": {"schema": schema}}}
    else:
        body = {"model": ErrorPublic}
    return {code: {**body, "description": descriptions.get(f"c{code}", _DESCRIPTIONS[code])} for code in codes}
