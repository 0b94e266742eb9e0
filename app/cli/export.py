"""The tuned gains of a finished job as a TOML file a controller can load.

Layout (format 1): top-level keys `format`, `job`, `controller`, `layout`, `engine`, `spec_hash`,
`cost` (J, Eq. 12), `e_ms` (Eq. 13, deg²; absent if the best diverged), `diverged`; a `[gains]`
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


def gains_document(job: Mapping[str, Any]) -> dict[str, Any]:
    """The file's content as a dict, from a finished job resource (`GET /jobs/{id}` with a result)."""
    result, spec = job["result"], job["spec"]
    document: dict[str, Any] = {
        "format": FORMAT,
        "job": job["id"],
        "controller": spec["controller"],
        "layout": spec["layout"],
        "engine": result["engine"],
        "spec_hash": result["spec_hash"],
        "cost": result["cost"],
    }
    if result.get("e_ms") is not None:
        document["e_ms"] = result["e_ms"]
    document["diverged"] = bool(result["diverged"])
    document["gains"] = {name: [float(v) for v in values] for name, values in result["gains"].items()}
    document["scenario"] = _without_nulls(spec["scenario"])
    return document


def gains_toml(job: Mapping[str, Any]) -> str:
    """`gains_document(job)` as TOML text with a header comment saying what the numbers are."""
    import tomli_w  # only `result --toml` writes TOML

    header = (
        f"# Gains tuned by hexarot-tune job {job['id']}: {job['spec']['controller']} controller, "
        f"{job['spec']['layout']} layout.\n"
        "# [gains]: per joint (joints 1..6), SI units, as sim.evaluate takes them.\n"
        "# cost: J of Eq. 12; e_ms: Eq. 13 [deg^2]; [scenario]: what the gains were tuned on.\n"
    )
    # floats are written with Python's shortest repr, so the file's gains are the stored ones bit for bit
    return header + tomli_w.dumps(gains_document(job))
