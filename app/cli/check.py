"""The commands that check and show a job's figures by simulating again: verify, plot, compare.

`resimulate` is the one re-simulation of a job's gains, either in this process (`--local`:
`sim.evaluate` through `app.cli.local`) or by the service (`POST /evaluate`): `verify` compares
its cost with the stored one, `plot` draws its tracking errors. `compare` tunes the paper's
campaign (in this process or on the service) and re-simulates the tuned gains in this process.
numpy, the plant, matplotlib and `report` are imported inside the commands that use them.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from . import options
from .errors import CommandError
from .options import DEFAULT_URL, JobId, Token, Url, reports_errors

if TYPE_CHECKING:
    from .client import Client

__all__ = [
    "REPRODUCE_RTOL",
    "Best",
    "Resimulated",
    "best_of",
    "resimulate",
    "relative_difference",
    "verify",
    "plot",
    "compare",
]

REPRODUCE_RTOL = 1e-9
"""`verify` fails when |J_stored - J_resimulated| / |J_stored| exceeds this."""

Local = Annotated[
    bool, typer.Option("--local", help="Re-simulate in this process (sim.evaluate), not through POST /evaluate.")
]


@dataclasses.dataclass(frozen=True)
class Best:
    """A job's best gains (name -> six per-joint SI values), their stored cost J, and the engine
    that computed it (None when only a generation's row holds them: the spec's engine then)."""

    gains: dict[str, list[float]]
    cost: float
    engine: str | None


def best_of(job: Mapping[str, Any], client: Client) -> Best:
    """The best gains of a job: its result's, else its latest generation's (a cancelled or running job)."""
    if job.get("result"):
        best = job["result"]
        return Best(gains=best["gains"], cost=best["cost"], engine=best["engine"])
    progress = job.get("progress") or {}
    if progress.get("best_gains"):
        return Best(gains=progress["best_gains"], cost=progress["best_cost"], engine=None)
    rows = client.history(job["id"])
    if not rows:
        raise CommandError(f"job {job['id']} ({job['status']}) has no generation yet: nothing to verify")
    return Best(gains=rows[-1]["best_gains"], cost=rows[-1]["best_cost"], engine=None)


@dataclasses.dataclass(frozen=True)
class Resimulated:
    """One re-simulation: cost J [SI]; e_ms [deg²] (inf or None if it diverged); the engine that
    ran; where it ran ("in this process", "by URL"); with `series`, the run's time series (T, 1, 6)
    or (T, 6) per field, as `app.cli.plots.tracking_errors` takes them."""

    cost: float
    e_ms: float | None
    engine: str | None
    where: str
    series: Any = None


def resimulate(job: Mapping[str, Any], best: Best, *, client: Client, local: bool, series: bool = False) -> Resimulated:
    """Simulate `best.gains` on the job's stored scenario, on the engine that gave `best.cost`."""
    spec = job["spec"]
    scenario = dict(spec["scenario"], engine=best.engine or spec["scenario"]["engine"])
    if local:
        from .local import simulate

        again = simulate(dict(spec, scenario=scenario), best.gains, series=series)
        return Resimulated(
            cost=float(again.cost[0]),
            e_ms=float(again.e_ms[0]),
            engine=again.engine,
            where="in this process",
            series=again.series,
        )
    answer = client.evaluate(controller=spec["controller"], scenario=scenario, gains=best.gains, series=series)
    return Resimulated(
        cost=answer["cost"],
        e_ms=answer.get("e_ms"),
        engine=answer.get("engine"),
        where=f"by {client.url}",
        series=answer.get("series"),
    )


def relative_difference(stored: float, recomputed: float) -> float:
    """|stored - recomputed| / |stored| (the absolute difference when the stored cost is 0)."""
    if stored == recomputed:
        return 0.0
    if not (math.isfinite(stored) and math.isfinite(recomputed)):
        return math.inf
    return abs(stored - recomputed) / (abs(stored) or 1.0)


@reports_errors
def verify(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None, local: Local = False) -> None:
    """Re-simulate a job's best gains and compare with its stored best cost.

    Exit status 1 if the relative difference exceeds 1e-9; the figures are printed either way.
    """
    with options.connect(url, token) as client:
        job = client.job(job_id)
        best = best_of(job, client)
        again = resimulate(job, best, client=client, local=local)
    engine = best.engine or job["spec"]["scenario"]["engine"]
    difference = relative_difference(best.cost, again.cost)
    reproduced = difference <= REPRODUCE_RTOL
    typer.echo(f"job {job_id} ({job['status']}), {engine} engine")
    typer.echo(f"  stored best J   {best.cost!r}")
    typer.echo(f"  re-simulated J  {again.cost!r}  ({again.engine} engine, {again.where})")
    if again.e_ms is not None and math.isfinite(again.e_ms):
        typer.echo(f"  re-simulated e_MS {again.e_ms!r} deg²")
    verdict = "reproduced" if reproduced else "NOT reproduced"
    typer.echo(f"  relative difference {difference:.3g} (tolerance {REPRODUCE_RTOL:g}): {verdict}")
    if not reproduced:
        raise typer.Exit(1)


@reports_errors
def plot(
    job_id: JobId,
    url: Url = DEFAULT_URL,
    token: Token = None,
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="PNG to write (default: job-ID.png).", show_default=False)
    ] = None,
    local: Annotated[bool, typer.Option("--local", help="Simulate the tracking in this process.")] = False,
    tracking: Annotated[bool, typer.Option(help="Add the best gains' tracking errors (simulates them once).")] = True,
) -> None:
    """Plot a job's convergence (cf. the paper's Fig. 3) and its best gains' tracking errors to a PNG.

    Convergence: the best and the mean cost per generation (log scale). Tracking: the joint
    errors [deg] and the end effector's position error [mm] along the path, simulated once for
    the best gains by POST /evaluate (or in this process with --local).
    """
    from .plots import save_report, tracking_errors

    path = output or Path(f"job-{job_id}.png")
    with options.connect(url, token) as client:
        job = client.job(job_id)
        rows = client.history(job_id)
        if not rows:
            raise CommandError(f"job {job_id} ({job['status']}) has no generation yet: nothing to plot")
        errors = None
        if tracking:
            again = resimulate(job, best_of(job, client), client=client, local=local, series=True)
            errors = tracking_errors(again.series)
    spec = job["spec"]
    title = (
        f"job {job_id}: {spec['controller']} on the {spec['scenario']['trajectory']}, {spec['layout']} gains, "
        f"population {spec['ga']['population']} × {spec['ga']['generations']}"
    )
    try:
        save_report(path, history=rows, tracking=errors, title=title)
    except OSError as exc:
        raise CommandError(f"cannot write {path}: {exc.strerror or exc}") from exc
    typer.echo(f"wrote {path}")


@reports_errors
def compare(
    url: Url = DEFAULT_URL,
    token: Token = None,
    local: Annotated[bool, typer.Option("--local", help="Tune in this process instead of on the service.")] = False,
    sweep: Annotated[
        bool, typer.Option("--sweep", help="Also tune under σ ∈ {1e-4, 1e-3, 1e-2} rad × b ∈ {0, 100} N·m·s/rad.")
    ] = False,
    out: Annotated[Path, typer.Option("--out", "-o", help="Directory of the report.")] = Path("out/compare"),
    population: Annotated[int, typer.Option(min=2, help="GA population per job.")] = 100,
    generations: Annotated[int, typer.Option(min=1, help="GA generations per job.")] = 20,
    seed: Annotated[int, typer.Option(min=0, help="The GA's seed of every job.")] = 1,
    noise_std: Annotated[float, typer.Option(min=0.0, help="[rad] sensor noise when tuning and evaluating.")] = 1e-3,
    noise_seeds: Annotated[int, typer.Option(min=1, help="Noise realisations per evaluation.")] = 10,
    duration: Annotated[
        float | None, typer.Option(help="[s] simulate only every path's first seconds (quick runs).")
    ] = None,
) -> None:
    """Reproduce the paper's comparison: tune every controller, evaluate it on every path, write a report.

    Tunes pid, fic (positional and incremental, with and without friction), observer_pd and
    model_based on the spiral, then re-simulates each job's stored best gains on the spiral, square,
    sine and random paths with and without noise and on plants the feedforward does not know, and
    writes tables (CSV, Markdown), figures (PNG), report.md and campaign.json into --out. Without
    --local the jobs run on the service, side by side on its workers.
    """
    import shlex

    import report

    from .compare import run_compare

    campaign = report.Campaign(
        population=population,
        generations=generations,
        seed=seed,
        noise_std=noise_std,
        noise_seeds=noise_seeds,
        duration=duration,
    )
    command = shlex.join(["hexarot-tune", *sys.argv[1:]]) if sys.argv[1:2] == ["compare"] else "hexarot-tune compare"
    log = options.stderr().print
    if local:
        _, tables = run_compare(out=out, local=True, sweep=sweep, campaign=campaign, command=command, log=log)
    else:
        with options.connect(url, token) as client:
            _, tables = run_compare(
                out=out, local=False, sweep=sweep, campaign=campaign, client=client, command=command, log=log
            )
    for table in tables:  # the files hold full precision; the terminal gets the Markdown
        typer.echo(report.tables.to_markdown(table))
