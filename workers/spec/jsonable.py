"""JSON has no NaN and no infinity: the one conversion of a non-finite float to null; and a short
excerpt of a JSON value, for error messages that must not echo a whole input back.

Pure Python (it imports only `json` and `math`), so the service's answers, the comparison's record
and a light client can all use it. A diverged run's e_MS (inf) and a torque after divergence (NaN)
are the values `finite_json` meets. Both walk values without recursion: a request body may nest
as deep as the JSON parser allows, and an error answer about it must not fail on its depth.
"""

from __future__ import annotations

import json
import math
from typing import Any

__all__ = ["finite_json", "excerpt", "EXCERPT_CHARS"]

EXCERPT_CHARS = 80
"""How much of a value an error message shows by default."""

_CONTAINERS = (dict, list, tuple)


def _leaf(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {}
    if isinstance(value, (list, tuple)):
        return []
    return value


def finite_json(value: Any) -> Any:
    """`value` (JSON-able: numbers, strings, None, dicts, lists, tuples) with every non-finite float
    replaced by None, inside dicts, lists and tuples too (a tuple becomes a list, as in JSON).
    Any depth: past `_RECURSION_DEPTH` levels it goes on with an explicit stack."""
    return _finite(value, 0)


_RECURSION_DEPTH = 64
"""Deeper than any answer the service builds: recursion (fast) above, a stack (any depth) below."""


def _finite(value: Any, depth: int) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if depth >= _RECURSION_DEPTH and isinstance(value, _CONTAINERS):
        return _finite_deep(value)
    if isinstance(value, dict):
        return {key: _finite(item, depth + 1) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(item, depth + 1) for item in value]
    return value


def _finite_deep(value: Any) -> Any:
    top = _leaf(value)
    pending = [(value, top)]
    while pending:
        source, target = pending.pop()
        items = source.items() if isinstance(source, dict) else enumerate(source)
        for key, item in items:
            converted = _leaf(item)
            if isinstance(target, dict):
                target[key] = converted
            else:
                target.append(converted)
            if isinstance(item, _CONTAINERS):
                pending.append((item, converted))
    return top


def _scalar_text(value: Any) -> str:
    if isinstance(value, (str, bool, int, float)) or value is None:
        return json.dumps(value if not isinstance(value, float) or math.isfinite(value) else None)
    return json.dumps(str(value))


def excerpt(value: Any, limit: int = EXCERPT_CHARS) -> tuple[str, bool]:
    """The compact JSON text of `value`, cut to at most `limit` characters (then ending in "…"),
    and whether it is whole. Reads no more of `value` than the excerpt needs, at any depth; objects
    other than JSON's are shown as their `str` (as a string), a non-finite float as null."""
    parts: list[str] = []
    size = 0
    # the containers being written: an iterator over what is left of each, its closing bracket, and
    # whether one of its items is written already (a comma before the next)
    open_: list[list] = []
    item, more = value, True
    while size <= limit:
        if isinstance(item, _CONTAINERS):
            is_dict = isinstance(item, dict)
            text = "{" if is_dict else "["
            open_.append([iter(item.items() if is_dict else item), "}" if is_dict else "]", False, is_dict])
        else:
            text = _scalar_text(item)
        parts.append(text)
        size += len(text)
        more = False
        while open_ and size <= limit:  # the next item to write, closing what is done
            entry = open_[-1]
            following = next(entry[0], _END)
            if following is _END:
                open_.pop()
                parts.append(entry[1])
                size += 1
                continue
            prefix = "," if entry[2] else ""
            entry[2] = True
            if entry[3]:
                key, following = following
                prefix += json.dumps(str(key)) + ":"
            parts.append(prefix)
            size += len(prefix)
            item, more = following, True
            break
        if not more:
            break
    text = "".join(parts)
    if size <= limit and not more and not open_:
        return text, True
    return text[: max(limit - 1, 0)] + "…", False


_END = object()
