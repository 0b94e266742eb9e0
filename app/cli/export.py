"""The tuned gains of a finished job as a TOML file a controller can load, holding what they were
tuned for, so that `hexarot-tune simulate FILE` reproduces the job's figures.

Layout (format 2): top-level keys `format`, `job`, `spec_hash`, `spec_version`, `controller`,
`layout`, `engine`, `cost` (J, Eq. 12), `e_ms` (Eq. 13, deg²; absent if the best diverged),
`effort` (E, absent where null), `saturation` (the clipped share of samples, absent where null),
`validation_cost` (the mean J on the validation seeds, absent without validation), `feasible`,
`diverged`; for a point of a pareto job's front, `point` (K, as `result` numbers the front) and
that point's figures (a point has no validation cost); a `[gains]` table, each gain name -> its
six per-joint values, joints 1…6, in SI units (what `sim.evaluate` takes); and what the gains were
tuned for, the job spec's tables: `[scenario]` (the path, the noise, the robot's overrides in
`[scenario.robot]`), `[objective]`, `[constraints]`, `[robust]` (the scenario set) and
`[validation]` (its held-out noise seeds), null fields and empty tables left out, since TOML has
no null. A cancelled or failed job's best gains so far (`best_so_far_toml`) have `status`,
`generation` and `generations` (where the job stopped) and the figures its last history row holds
(`cost`, `objective_value`, `validation_cost`, `feasible`), with no `spec_hash`, `e_ms`, `effort`,
`saturation` nor `diverged`. Format 1 (before these tables) had only `[scenario]`. Load it with
`tomllib`:

    gains = tomllib.load(open("gains.toml", "rb"))["gains"]   # {"K_P": [6 floats], ...}
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["FORMAT", "TUNED_FOR", "gains_document", "gains_toml", "best_so_far_document", "best_so_far_toml"]

FORMAT = 2
"""The version of the file's layout (2: with what the gains were tuned for)."""

TUNED_FOR = ("scenario", "objective", "constraints", "robust", "validation")
"""The job spec's tables the file holds: what the gains were tuned for, and what `simulate` runs."""


def _without_nulls(value: Any) -> Any:
    if isinstance(value, Mapping):
        # TOML has no null; an empty table (no robot overrides) says nothing either
        return {key: _without_nulls(item) for key, item in value.items() if item is not None and item != {}}
    if isinstance(value, list):
        return [_without_nulls(item) for item in value]
    return value


def _tuned_for(spec: Mapping[str, Any]) -> dict[str, Any]:
    """The spec's tables of `TUNED_FOR`, without nulls (a table left empty is left out)."""
    return {name: _without_nulls(spec[name]) for name in TUNED_FOR if _without_nulls(spec.get(name) or {})}


def gains_document(job: Mapping[str, Any], *, point: tuple[int, Mapping[str, Any]] | None = None) -> dict[str, Any]:
    """The file's content as a dict, from a finished job resource (`GET /jobs/{id}` with a result);
    `point`: (K, the front point of `GET /jobs/{id}/front`) to export that point instead of the best."""
    result, spec = job["result"], job["spec"]
    chosen = result if point is None else point[1]
    document: dict[str, Any] = {
        "format": FORMAT,
        "job": job["id"],
        "spec_hash": result["spec_hash"],
        "spec_version": spec.get("spec_version", 2),
        "controller": spec["controller"],
        "layout": spec["layout"],
        "engine": result["engine"],
    }
    if point is not None:
        document["point"] = point[0]
    document["cost"] = chosen["cost"]
    for name in ("e_ms", "effort", "saturation"):
        if chosen.get(name) is not None:
            document[name] = chosen[name]
    if point is None:
        if result.get("validation"):
            document["validation_cost"] = result["validation"]["mean"]
        document["feasible"] = bool(result.get("feasible", True))
    # a front point's e_MS is null only if it diverged
    document["diverged"] = bool(result["diverged"]) if point is None else chosen.get("e_ms") is None
    document["gains"] = {name: [float(v) for v in values] for name, values in chosen["gains"].items()}
    return {**document, **_tuned_for(spec)}


def gains_toml(job: Mapping[str, Any], *, point: tuple[int, Mapping[str, Any]] | None = None) -> str:
    """`gains_document(job, point=point)` as TOML text with a header comment saying what the numbers are."""
    import tomli_w  # only `result --toml` writes TOML

    which = "" if point is None else f", point {point[0]} of its Pareto front"
    header = (
        f"# Gains tuned by hexarot-tune job {job['id']}{which}: {job['spec']['controller']} controller, "
        f"{job['spec']['layout']} layout.\n"
        "# [gains]: per joint (joints 1..6), SI units, as sim.evaluate takes them.\n"
        "# cost: J of Eq. 12; e_ms: Eq. 13 [deg^2]; effort: E; [scenario], [objective], [constraints], [robust],\n"
        "# [validation]: what the gains were tuned for (hexarot-tune simulate FILE runs them on it again).\n"
    )
    # floats are written with Python's shortest repr, so the file's gains are the stored ones bit for bit
    return header + tomli_w.dumps(gains_document(job, point=point))


def best_so_far_document(job: Mapping[str, Any], row: Mapping[str, Any]) -> dict[str, Any]:
    """The file's content for a job without a result (cancelled, failed): the best gains of its
    last generation, `row` (a history row of `GET /jobs/{id}/history`)."""
    spec = job["spec"]
    document: dict[str, Any] = {
        "format": FORMAT,
        "job": job["id"],
        "status": job["status"],
        "generation": row["generation"],
        "generations": spec["ga"]["generations"],
        "spec_version": spec.get("spec_version", 2),
        "controller": spec["controller"],
        "layout": spec["layout"],
        "engine": spec["scenario"].get("engine", "compiled"),
        "cost": row["best_cost"],
    }
    for name in ("objective_value", "validation_cost", "feasible"):
        if row.get(name) is not None:
            document[name] = row[name]
    document["gains"] = {name: [float(v) for v in values] for name, values in row["best_gains"].items()}
    return {**document, **_tuned_for(spec)}


def best_so_far_toml(job: Mapping[str, Any], row: Mapping[str, Any]) -> str:
    """`best_so_far_document(job, row)` as TOML text with a header comment."""
    import tomli_w

    header = (
        f"# The best gains hexarot-tune job {job['id']} found before it was {job['status']} at generation "
        f"{row['generation']} of {job['spec']['ga']['generations']}: {job['spec']['controller']} controller, "
        f"{job['spec']['layout']} layout.\n"
        "# [gains]: per joint (joints 1..6), SI units, as sim.evaluate takes them; cost: J of Eq. 12.\n"
        "# [scenario], [objective], [constraints], [robust], [validation]: what the gains were tuned for.\n"
    )
    return header + tomli_w.dumps(best_so_far_document(job, row))
