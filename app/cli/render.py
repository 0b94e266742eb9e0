"""How the CLI shows jobs, history and results: rich tables and one-line summaries.

Every function takes the JSON the service answered (a job resource, history rows, a result) and
returns text or a `rich` renderable; nothing here talks to the service.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from datetime import datetime
from typing import Any

from rich.table import Table

__all__ = [
    "cost",
    "spec_summary",
    "job_lines",
    "jobs_table",
    "history_table",
    "result_tables",
    "goal_lines",
    "front_table",
    "algorithms_table",
    "when",
]


def cost(value: float | None, *, digits: int = 6) -> str:
    """A cost or a figure with `digits` significant digits; `–` for null."""
    return "–" if value is None else f"{value:.{digits}g}"


def when(stamp: str | None) -> str:
    """An ISO-8601 time as `YYYY-MM-DD HH:MM:SS` (the service's times are UTC); `–` for null."""
    if not stamp:
        return "–"
    try:
        return datetime.fromisoformat(stamp).strftime("%Y-%m-%d %H:%M:%S")
    except ValueError:
        return stamp


def _seconds_between(start: str | None, end: str | None) -> float | None:
    try:
        return (datetime.fromisoformat(end) - datetime.fromisoformat(start)).total_seconds()
    except (TypeError, ValueError):
        return None


def spec_summary(spec: Mapping[str, Any]) -> str:
    """`model_based on the spiral (0.5 s), shared gains, population 20 × 4 generations, seed 11, compiled engine`."""
    scenario, ga = spec.get("scenario", {}), spec.get("ga", {})
    duration = scenario.get("duration")
    path = f"the {scenario.get('trajectory', 'spiral')}" + (f" ({duration:g} s)" if duration else "")
    seed = ga.get("seed")
    return (
        f"{spec.get('controller', 'model_based')} on {path}, {spec.get('layout', 'shared')} gains, "
        f"population {ga.get('population', 100)} × {ga.get('generations', 20)} generations"
        + (f", seed {seed}" if seed is not None else "")
        + f", {scenario.get('engine', 'compiled')} engine"
    )


def job_lines(job: Mapping[str, Any]) -> list[str]:
    """The lines of `hexarot-tune status`: state, spec, progress, times, error."""
    progress = job.get("progress") or {}
    lines = [
        f"job {job['id']}: {job['status']}",
        f"  spec      {spec_summary(job['spec'])}",
        f"  progress  generation {progress.get('generation') or 0}/{progress.get('generations', '?')}, "
        f"best J {cost(progress.get('best_cost'))}",
    ]
    result = job.get("result")
    if result:
        lines.append(f"  result    J {cost(result['cost'])}, e_MS {cost(result.get('e_ms'))} deg²")
    took = _seconds_between(job.get("started_at"), job.get("finished_at"))
    lines.append(
        f"  times     created {when(job.get('created_at'))}, started {when(job.get('started_at'))}, "
        f"finished {when(job.get('finished_at'))}" + (f" ({took:.1f} s)" if took is not None else "") + " UTC"
    )
    lines.append(f"  attempts  {job.get('attempts', 0)}")
    if job.get("error"):
        lines.append(f"  error     {job['error']}")
    return lines


def jobs_table(jobs: Sequence[Mapping[str, Any]], *, title: str = "") -> Table:
    """`hexarot-tune list`: one row per job, newest first as the service lists them."""
    table = Table(title=title or None, title_justify="left")
    for name, justify in [
        ("id", "right"),
        ("status", "left"),
        ("controller", "left"),
        ("path", "left"),
        ("layout", "left"),
        ("pop × gen", "right"),
        ("gen", "right"),
        ("best J", "right"),
        ("created (UTC)", "left"),
    ]:
        table.add_column(name, justify=justify, no_wrap=True)
    for job in jobs:
        spec, progress = job["spec"], job.get("progress") or {}
        ga = spec.get("ga", {})
        table.add_row(
            str(job["id"]),
            job["status"],
            spec.get("controller", ""),
            spec.get("scenario", {}).get("trajectory", ""),
            spec.get("layout", ""),
            f"{ga.get('population')} × {ga.get('generations')}",
            str(progress.get("generation") or 0),
            cost(progress.get("best_cost")),
            when(job.get("created_at")),
        )
    return table


def history_table(rows: Sequence[Mapping[str, Any]], *, title: str = "") -> Table:
    """`hexarot-tune history`: one row per generation; the best's validation J where the job
    validates, and a pareto job's front size, hypervolume and lowest E."""
    validated = any(row.get("validation_cost") is not None for row in rows)
    pareto = any(row.get("front_size") is not None for row in rows)
    table = Table(title=title or None, title_justify="left")
    names = ["generation", "evaluations", "best J", "mean J", "median J", "diverged"]
    names += ["validation J"] * validated + ["front", "hypervolume", "lowest E"] * pareto + ["elapsed [s]"]
    for name in names:
        table.add_column(name, justify="right")
    for row in rows:
        cells = [
            str(row["generation"]),
            str(row["evaluations"]),
            cost(row["best_cost"]),
            cost(row.get("mean_cost")),
            cost(row.get("median_cost")),
            str(row["n_diverged"]),
        ]
        if validated:
            cells.append(cost(row.get("validation_cost")))
        if pareto:
            cells += [str(row.get("front_size")), cost(row.get("hypervolume")), cost(row.get("best_effort"))]
        table.add_row(*cells, f"{row['elapsed_s']:.2f}")
    return table


def result_tables(result: Mapping[str, Any]) -> tuple[Table, Table]:
    """`hexarot-tune result`: the best gains per joint [SI], and the torque effort per joint [N·m]."""
    joints = [f"joint {j}" for j in range(1, 7)]
    gains = Table(title="best gains [SI] per joint", title_justify="left")
    gains.add_column("gain")
    for joint in joints:
        gains.add_column(joint, justify="right")
    for name, values in result["gains"].items():
        gains.add_row(name, *(f"{v:.6g}" for v in values))
    torque = Table(title="torque of the best gains [N·m]", title_justify="left")
    torque.add_column("")
    for joint in joints:
        torque.add_column(joint, justify="right")
    torque.add_row("peak", *(f"{v:.4g}" for v in result["torque_peak"]))
    torque.add_row("rms", *(f"{v:.4g}" for v in result["torque_rms"]))
    return gains, torque


def _share(value: float | None) -> str:
    return "–" if value is None else f"{100.0 * value:.3g} %"


def goal_lines(result: Mapping[str, Any], spec: Mapping[str, Any]) -> list[str]:
    """`hexarot-tune result`'s lines on what the job optimised: the objective and its value, the
    effort and saturation, feasibility with each constraint's violation, the robust scenarios'
    costs, and the validation on held-out noise seeds with its gap to the tuning cost."""
    objective = spec.get("objective") or {}
    kind = objective.get("kind", "eq12")
    algorithm = (spec.get("algorithm") or {}).get("name", "ga")
    lines = [
        f"objective {kind}"
        + (f" (J + {objective['torque_weight']:g}·E)" if kind == "weighted" else "")
        + f", optimiser {algorithm}: value {cost(result.get('objective_value'), digits=10)}",
        f"effort E {cost(result.get('effort'))}   saturated samples {_share(result.get('saturation'))}",
    ]
    violation = result.get("constraint_violation") or {}
    limits = spec.get("constraints") or {}
    if violation:
        parts = [
            f"{name} {cost(limits.get(name), digits=4)}: "
            + ("met" if amount == 0 else f"missed by {cost(amount, digits=4)}")
            for name, amount in violation.items()
        ]
        lines.append(f"{'feasible' if result.get('feasible') else 'NOT feasible'}: " + "; ".join(parts))
    else:
        lines.append("feasible (no constraints)")
    scenario_costs = result.get("scenario_costs") or []
    if len(scenario_costs) > 1:
        aggregate = (spec.get("robust") or {}).get("aggregate", "mean")
        lines.append(
            f"J over {len(scenario_costs)} scenarios ({aggregate}): "
            + ", ".join(cost(c, digits=4) for c in scenario_costs)
        )
    validation = result.get("validation")
    if validation:
        seeds = ", ".join(str(seed) for seed in validation["noise_seeds"])
        lines.append(
            f"validation on noise seeds {seeds}: mean J {cost(validation['mean'])}, "
            f"gap {validation['gap']:+.4g} ({100.0 * validation['gap'] / result['cost']:+.3g} % of the tuning J)"
        )
    else:
        lines.append("validation off")
    return lines


def front_table(points: Sequence[Mapping[str, Any]], *, knee: int | None = None, title: str = "") -> Table:
    """A pareto job's front, one row per point as `GET /jobs/{id}/front` sorts them (by J), numbered
    from 1 (what `result --point K` exports); the knee marked."""
    table = Table(title=title or None, title_justify="left")
    for name in ["point", "J", "E", "e_MS [deg²]", "peak τ [N·m]", "rms τ [N·m]", "saturated", ""]:
        table.add_column(name, justify="left" if name == "" else "right")
    for k, point in enumerate(points):
        table.add_row(
            str(k + 1),
            cost(point["cost"]),
            cost(point["effort"]),
            cost(point.get("e_ms")),
            f"{max(point['torque_peak']):.4g}",
            f"{max(point['torque_rms']):.4g}",
            _share(point.get("saturation")),
            "knee" if k == knee else "",
        )
    return table


def algorithms_table(listed: Sequence[Mapping[str, Any]]) -> Table:
    """`hexarot-tune algorithms`: each optimiser, the objectives it takes and its options with
    their defaults (`name=default`, a choice's values after a colon)."""
    table = Table(title="optimisers (the spec's algorithm.name; options are fields beside it)", title_justify="left")
    for name in ["name", "objectives", "what", "options (default)"]:
        table.add_column(name)
    for algorithm in listed:
        options = []
        for option in algorithm["options"]:
            text = f"{option['name']}={option['default']}"
            choices = option.get("choices") or []
            if 1 < len(choices) <= 4:
                text += f" ({' | '.join(choices)})"
            elif choices:
                text += f" (one of {len(choices)}, e.g. {choices[0]})"
            options.append(text)
        table.add_row(algorithm["name"], algorithm["objectives"], algorithm["title"], ", ".join(options) or "–")
    return table
