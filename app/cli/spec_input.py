"""A job spec from the command line: a TOML or JSON file, with `submit`'s flags set on top.

This only assembles the JSON the service will validate; the service names a bad field and its
limit. Mistakes in the command line itself (an unreadable file, a malformed `--bound`) are
`SpecInputError`s, one line each.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .errors import SpecInputError

__all__ = ["SpecInputError", "read_spec_file", "build_spec"]


def read_spec_file(path: Path, *, what: str = "spec file") -> dict:
    """A job spec (or, `what`, another document) from a TOML or JSON file (by suffix; otherwise
    JSON, then TOML)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SpecInputError(f"cannot read the {what} {path}: {exc.strerror or exc}") from exc
    readers = {".toml": ["toml"], ".json": ["json"]}.get(path.suffix.lower(), ["json", "toml"])
    errors = []
    for kind in readers:
        try:
            import tomllib  # deferred for start-up speed: only a TOML file needs it

            value = json.loads(text) if kind == "json" else tomllib.loads(text)
        except ValueError as exc:  # json.JSONDecodeError and tomllib.TOMLDecodeError are ValueErrors
            errors.append(f"{kind.upper()}: {exc}")
            continue
        if not isinstance(value, dict):
            raise SpecInputError(f"the {what} {path} must hold an object (a table), not {type(value).__name__}")
        return value
    raise SpecInputError(f"the {what} {path} is not valid {' or '.join(readers).upper()} ({'; '.join(errors)})")


def _parse_bound(text: str) -> tuple[str, list[float]]:
    name, sep, box = text.partition("=")
    lo, sep2, hi = box.partition(":")
    try:
        if not (sep and sep2 and name):
            raise ValueError
        return name.strip(), [float(lo), float(hi)]
    except ValueError:
        example = "e.g. K_P=4.5:5.8"
        raise SpecInputError(f"--bound {text!r} must read NAME=LO:HI (log10 of the SI gain), {example}") from None


def _parse_param(text: str) -> tuple[str, Any]:
    name, sep, value = text.partition("=")
    if not (sep and name.strip()):
        raise SpecInputError(f"--param {text!r} must read NAME=VALUE, e.g. radius=0.05 or centre=[0,0,0.4]")
    try:
        return name.strip(), json.loads(value)  # numbers and lists, as JSON writes them
    except ValueError:
        return name.strip(), value


def build_spec(*, spec_file: Path | None, flags: dict[str, Any], bounds: list[str], params: list[str]) -> dict:
    """The job spec to submit: the file's (or `{}`), with the flags set on top.

    flags: dotted spec fields (`ga.population`, `scenario.noise_std`, `controller`, …) -> value,
    None for a flag not given (a whole table, e.g. `scenario.robot`, replaces the file's). The
    service validates the result; this only assembles it.
    """
    spec = read_spec_file(spec_file) if spec_file else {}
    for dotted, value in flags.items():
        if value is None:
            continue
        *parents, leaf = dotted.split(".")
        node = spec
        for parent in parents:
            node = node.setdefault(parent, {})
            if not isinstance(node, dict):
                raise SpecInputError(f"the spec's {parent!r} must be an object, to set {dotted}")
        node[leaf] = value
    for text in bounds:
        name, box = _parse_bound(text)
        spec.setdefault("bounds", {})[name] = box
    for text in params:
        name, value = _parse_param(text)
        spec.setdefault("scenario", {}).setdefault("trajectory_params", {})[name] = value
    return spec
