"""The tuned gains of a finished job as a TOML file a controller can load.

Layout (format 1): top-level keys `format`, `job`, `controller`, `layout`, `engine`, `spec_hash`,
`cost` (J, Eq. 12), `e_ms` (Eq. 13, deg²; absent if the best diverged), `effort` (E, absent where
null), `saturation` (the clipped share of samples, absent where null), `diverged`; for a point of
a pareto job's front, `point` (K, as `result` numbers the front) and that point's figures; a `[gains]`
table, each gain name -> its six per-joint values, joints 1…6, in SI units (what `sim.evaluate`
takes); and a `[scenario]` table, the job spec's scenario the gains were tuned on (null fields
and empty tables left out, since TOML has no null). Load it with `tomllib`:

    gains = tomllib.load(open("gains.toml", "rb"))["gains"]   # {"K_P": [6 floats], ...}
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["FORMAT", "gains_document", "gains_toml"]

FORMAT = 1
"""The version of the file's layout."""


def _without_nulls(value: Any) -> Any:
    if isinstance(value, Mapping):
        # TOML has no null; an empty table (no robot overrides) says nothing either
        return {key: _without_nulls(item) for key, item in value.items() if item is not None and item != {}}
    if isinstance(value, list):
        return [_without_nulls(item) for item in value]
    return value


def gains_document(job: Mapping[str, Any], *, point: tuple[int, Mapping[str, Any]] | None = None) -> dict[str, Any]:
    """The file's content as a dict, from a finished job resource (`GET /jobs/{id}` with a result);
    `point`: (K, the front point of `GET /jobs/{id}/front`) to export that point instead of the best."""
    result, spec = job["result"], job["spec"]
    chosen = result if point is None else point[1]
    document: dict[str, Any] = {
        "format": FORMAT,
        "job": job["id"],
        "controller": spec["controller"],
        "layout": spec["layout"],
        "engine": result["engine"],
        "spec_hash": result["spec_hash"],
    }
    if point is not None:
        document["point"] = point[0]
    document["cost"] = chosen["cost"]
    for name in ("e_ms", "effort", "saturation"):
        if chosen.get(name) is not None:
            document[name] = chosen[name]
    # a front point's e_MS is null only if it diverged
    document["diverged"] = bool(result["diverged"]) if point is None else chosen.get("e_ms") is None
    document["gains"] = {name: [float(v) for v in values] for name, values in chosen["gains"].items()}
    document["scenario"] = _without_nulls(spec["scenario"])
    return document


def gains_toml(job: Mapping[str, Any], *, point: tuple[int, Mapping[str, Any]] | None = None) -> str:
    """`gains_document(job, point=point)` as TOML text with a header comment saying what the numbers are."""
    import tomli_w  # only `result --toml` writes TOML

    which = "" if point is None else f", point {point[0]} of its Pareto front"
    header = (
        f"# Gains tuned by hexarot-tune job {job['id']}{which}: {job['spec']['controller']} controller, "
        f"{job['spec']['layout']} layout.\n"
        "# [gains]: per joint (joints 1..6), SI units, as sim.evaluate takes them.\n"
        "# cost: J of Eq. 12; e_ms: Eq. 13 [deg^2]; effort: E; [scenario]: what the gains were tuned on.\n"
    )
    # floats are written with Python's shortest repr, so the file's gains are the stored ones bit for bit
    return header + tomli_w.dumps(gains_document(job, point=point))
