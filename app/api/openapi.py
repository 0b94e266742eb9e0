"""The OpenAPI document, the service's contract: what FastAPI writes, made a valid OpenAPI 3.1
document that a client generator reads without workarounds.

FastAPI's document is taken as it is, then:
- operation ids are the routes' names (`list_jobs`, `submit_job`, `get_events`, …): part of the
  contract, so a generated client's method names are readable and stable;
- security is optional bearer auth, declared once for the whole API (`[{}, {"HTTPBearer": []}]`:
  a client works against a service with or without a token) and none for /healthz;
- a parameter or an optional request body is never `null` (a header cannot be; no body is no
  body): `anyOf [X, null]` is X, and POST /jobs's body is the one `JobSpec` schema, not required;
- the event stream's answer is a `text/event-stream` string (FastAPI's `itemSchema` is OpenAPI
  3.2's), and what each event carries is `JobEvent` (`GenerationEvent`, `FinalEvent`,
  `ErrorEvent`), named in the answer's `x-events`;
- a 422's `ctx` is typed (`ValidationContext`: the keys pydantic and the spec's checks give);
- integer limits are integers (FastAPI's document model writes every limit as a float).

`docs/openapi.json` is the committed copy, checked by the tests against the served one:
`python -m app.api.document > docs/openapi.json` writes it anew.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Iterator
from typing import Any

from fastapi import FastAPI
from fastapi.routing import APIRoute

__all__ = ["REGENERATE", "SECURITY", "operation_id", "install_contract", "contract", "render"]

REGENERATE = "python -m app.api.document > docs/openapi.json"
"""The command that writes the committed document anew."""

SECURITY = [{}, {"HTTPBearer": []}]
"""Every operation but /healthz: no credentials (a service without a token), or the bearer token."""

_REF = "#/components/schemas/{model}"
_METHODS = ("get", "put", "post", "delete", "patch", "head", "options", "trace")
_LIMITS = ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum")


def operation_id(route: APIRoute) -> str:
    """A route's operation id: its function's name (`generate_unique_id_function` of the app)."""
    return route.name


def install_contract(app: FastAPI) -> None:
    """Make `app.openapi()` return the contract: the document `app.openapi` gave so far (FastAPI's,
    or another wrapper's), through `contract`, built once. Installed before or after another
    wrapper of `app.openapi` (one that declares more answers), both apply."""
    generate = app.openapi
    built: list[dict[str, Any]] = []

    def openapi() -> dict[str, Any]:
        if not built:
            built.append(contract(copy.deepcopy(generate())))
        app.openapi_schema = built[0]
        return built[0]

    app.openapi = openapi  # type: ignore[method-assign]


def contract(document: dict[str, Any]) -> dict[str, Any]:
    """`document`, FastAPI's, made the contract (see the module's docstring), in place."""
    schemas = document.setdefault("components", {}).setdefault("schemas", {})
    for operation in _operations(document):
        _optional_security(operation)
        for parameter in operation.get("parameters", []):
            parameter["schema"] = _not_null(parameter["schema"])
        _optional_body(operation)
        _event_stream(operation)
    document["security"] = SECURITY
    _add_event_schemas(schemas)
    _type_validation_errors(schemas)
    _integer_limits(document)
    return document


def _operations(document: dict[str, Any]) -> Iterator[dict[str, Any]]:
    for item in document.get("paths", {}).values():
        for method in _METHODS:
            if method in item:
                yield item[method]


def _optional_security(operation: dict[str, Any]) -> None:
    # FastAPI declares the bearer scheme per operation, as required; the document's own `security`
    # (optional) applies instead, and an operation with no token check (/healthz) needs nothing
    if operation.pop("security", None) is None:
        operation["security"] = []


def _not_null(schema: dict[str, Any]) -> dict[str, Any]:
    """`anyOf [X, null]` as X (with the schema's own keywords but its null default)."""
    options = schema.get("anyOf")
    if not options or len(options) != 2 or {"type": "null"} not in options:
        return schema
    (kept,) = [option for option in options if option != {"type": "null"}]
    rest = {key: value for key, value in schema.items() if key != "anyOf" and not (key == "default" and value is None)}
    return {**kept, **rest}


def _optional_body(operation: dict[str, Any]) -> None:
    body = operation.get("requestBody")
    if body is None or body.get("required"):
        return
    for media in body.get("content", {}).values():
        schema = _not_null(media["schema"])
        if "$ref" in schema:  # a reference with a title or description beside it: the body says it
            body.setdefault("description", schema.get("description", ""))
            schema = {"$ref": schema["$ref"]}
        media["schema"] = schema
    body["required"] = False


EVENTS: dict[str, tuple[str, str]] = {
    "generation": (
        "HistoryRow",
        "one per finished generation (replayed for those recorded already); `id` its number, `data` its history row",
    ),
    "final": ("JobPublic", "the last event once the job has finished: `data` the job"),
    "error": ("ErrorPublic", "the last event if the store fails or the job is deleted meanwhile: `data` the error"),
}
"""The events of a job's stream: SSE event name -> (the schema of its JSON `data`, meaning)."""


def _event_schema(name: str, payload: str, meaning: str) -> dict[str, Any]:
    properties: dict[str, Any] = {
        "event": {"type": "string", "const": name, "description": "the SSE event name"},
        "data": {
            "type": "string",
            "contentMediaType": "application/json",
            "contentSchema": {"$ref": _REF.format(model=payload)},
            "description": f"JSON text of a {payload}",
        },
    }
    required = ["event", "data"]
    if name == "generation":
        properties["id"] = {"type": "string", "description": "the generation's number (the SSE event id)"}
        required.insert(1, "id")
    title = f"{name.capitalize()}Event"
    return {
        "type": "object",
        "title": title,
        "description": f"`event: {name}`, {meaning}.",
        "properties": properties,
        "required": required,
    }


def _event_stream(operation: dict[str, Any]) -> None:
    ok = operation.get("responses", {}).get("200", {})
    content = ok.get("content", {})
    if "text/event-stream" not in content:
        return
    # per OpenAPI 3.1's reading of an event stream, `schema` describes each event; the string is the
    # stream read whole (what a generated client's call returns)
    content["text/event-stream"] = {
        "schema": {
            "anyOf": [
                {"type": "string", "description": "the stream's text, read whole"},
                {"$ref": _REF.format(model="JobEvent")},
            ]
        }
    }
    ok["description"] = "The job's events: generation … generation, then final (or error), as server-sent events"


def _add_event_schemas(schemas: dict[str, Any]) -> None:
    mapping = {}
    for name, (payload, meaning) in EVENTS.items():
        event = _event_schema(name, payload, meaning)
        schemas[event["title"]] = event
        mapping[name] = _REF.format(model=event["title"])
    schemas["JobEvent"] = {
        "title": "JobEvent",
        "description": "An event of GET /jobs/{job_id}/events, told apart by `event`; its `data` is JSON text.",
        "oneOf": [{"$ref": ref} for ref in mapping.values()],
        "discriminator": {"propertyName": "event", "mapping": mapping},
    }


_CONTEXT_KEYS: dict[str, tuple[dict[str, Any], str]] = {
    "gt": ({"type": "number"}, "the exclusive lower limit broken"),
    "ge": ({"type": "number"}, "the lower limit broken"),
    "lt": ({"type": "number"}, "the exclusive upper limit broken"),
    "le": ({"type": "number"}, "the upper limit broken"),
    "multiple_of": ({"type": "number"}, "the step the value must be a multiple of"),
    "min_length": ({"type": "integer"}, "the least number of items or characters"),
    "max_length": ({"type": "integer"}, "the most items or characters"),
    "actual_length": ({"type": ["integer", "null"]}, "the number given"),
    "field_type": ({"type": "string"}, "the kind of value measured (List, Value, …)"),
    "pattern": ({"type": "string"}, "the regular expression a string must match"),
    "expected": ({"type": "string"}, "the values allowed"),
    "discriminator": ({"type": "string"}, "the field that chooses the variant (algorithm: 'name')"),
    "tag": ({"type": "string"}, "the variant given"),
    "expected_tags": ({"type": "string"}, "the variants allowed"),
    "error": ({}, "the check's own error"),
    "key": ({"type": "string"}, "the spec's field the error is about (dotted)"),
    "lo": ({"type": "number"}, "a bound's lower end"),
    "hi": ({"type": "number"}, "a bound's upper end"),
    "controller": ({"type": "string"}, "the spec's controller"),
    "names": ({"type": "string"}, "the gains of that controller"),
    "value": ({}, "the value rejected"),
    "count": ({"type": "integer"}, "how many scenarios the robust set makes"),
    "limit": ({"type": "integer"}, "the most it may make"),
}


def _type_validation_errors(schemas: dict[str, Any]) -> None:
    # FastAPI's ValidationError leaves `ctx` an open object; its keys are the checks' own
    schemas["ValidationContext"] = {
        "type": "object",
        "title": "ValidationContext",
        "description": "What the broken check was: its limit, pattern or allowed values (which keys depend on "
        "`type`); keys of other checks may appear.",
        "properties": {name: {**schema, "description": text} for name, (schema, text) in _CONTEXT_KEYS.items()},
        "additionalProperties": True,
    }
    error = schemas.get("ValidationError")
    if error is not None:
        error["properties"]["ctx"] = {"$ref": _REF.format(model="ValidationContext")}
        error["properties"]["input"] = {"title": "Input", "description": "the value rejected (or an excerpt of it)"}
    validation = schemas.get("HTTPValidationError")
    if validation is not None:
        validation["required"] = ["detail"]


def _integer_limits(node: Any) -> None:
    if isinstance(node, dict):
        if node.get("type") == "integer":
            for key in _LIMITS:
                value = node.get(key)
                if isinstance(value, float) and value.is_integer():
                    node[key] = int(value)
        for value in node.values():
            _integer_limits(value)
    elif isinstance(node, list):
        for value in node:
            _integer_limits(value)


def render(document: dict[str, Any]) -> str:
    """The document as the committed file holds it."""
    return json.dumps(document, indent=2, ensure_ascii=False) + "\n"
