"""How the CLI shows jobs, history and results: rich tables and one-line summaries.

Every function takes the JSON the service answered (a job resource, history rows, a result) and
returns text or a `rich` renderable; nothing here talks to the service.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from datetime import datetime
from typing import Any

from rich.table import Table

__all__ = ["cost", "spec_summary", "job_lines", "jobs_table", "history_table", "result_tables", "when"]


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
    """`hexarot-tune history`: one row per generation."""
    table = Table(title=title or None, title_justify="left")
    for name in ["generation", "evaluations", "best J", "mean J", "median J", "diverged", "elapsed [s]"]:
        table.add_column(name, justify="right")
    for row in rows:
        table.add_row(
            str(row["generation"]),
            str(row["evaluations"]),
            cost(row["best_cost"]),
            cost(row.get("mean_cost")),
            cost(row.get("median_cost")),
            str(row["n_diverged"]),
            f"{row['elapsed_s']:.2f}",
        )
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
