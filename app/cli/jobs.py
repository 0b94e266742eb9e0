"""The commands that drive jobs on a service, over HTTP: submit, watch, status, list, history,
cancel, delete, algorithms and health (`result` is in `results`). They speak the service's JSON
and import nothing of it.

Each command imports its renderers and helpers inside its body, so `--help` loads none of them.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from sim.names import CONTROLLERS, ENGINES, FEEDFORWARD, FIC_FORMS, TRAJECTORIES
from workers.spec.names import AGGREGATES, ALGORITHMS, LAYOUTS, OBJECTIVES
from workers.spec.states import JobStatus

from . import options
from .errors import ClientError, ServiceError, SpecInputError, Unreachable
from .options import (
    DEFAULT_RETRY_SECONDS,
    DEFAULT_URL,
    AsJson,
    JobId,
    RetrySeconds,
    Token,
    Url,
    fail,
    print_json,
    reports_errors,
)
from .path_input import DEFAULT_PATH_UNITS, PathUnits
from .plain import choice, choices_metavar

if TYPE_CHECKING:
    from .client import Client

__all__ = [
    "submit",
    "watch",
    "status",
    "list_jobs",
    "history",
    "cancel",
    "delete",
    "algorithms",
    "health",
    "OBJECTIVES",
    "ALGORITHMS",
]


def _answer(value: Any, *, as_json: bool, show: Callable[[], None]) -> None:
    """Print the service's JSON `value` with --json, else `show()` it for a person."""
    if as_json:
        print_json(value)
    else:
        show()


def _choice(names, help: str, *, metavar: str | None = None) -> Any:
    """An option taking one of `names` in any case; its help lists them."""
    return typer.Option(metavar=metavar or choices_metavar(names), callback=choice(names), help=help)


@reports_errors
def submit(
    url: Url = DEFAULT_URL,
    token: Token = None,
    spec_file: Annotated[
        Path | None,
        typer.Option("--spec", metavar="FILE", help="A job spec in TOML or JSON; the flags below override its fields."),
    ] = None,
    robot_file: Annotated[
        Path | None,
        typer.Option(
            "--robot",
            metavar="FILE",
            help="A robot in TOML or JSON (sim.Robot.load's fields, e.g. tau_max, b, m_p, at the top or under "
            "[robot]); it replaces the spec's scenario.robot.",
        ),
    ] = None,
    controller: Annotated[str | None, _choice(CONTROLLERS, "The controller.")] = None,
    layout: Annotated[str | None, _choice(LAYOUTS, "Shared gains, the paper's [a,b,c,c,b,a], or per joint.")] = None,
    trajectory: Annotated[str | None, _choice(TRAJECTORIES, "The reference path.")] = None,
    duration: Annotated[float | None, typer.Option(help="[s] simulate the path's first seconds only.")] = None,
    sample_time: Annotated[float | None, typer.Option(help="[s] control period and integration step.")] = None,
    noise_std: Annotated[float | None, typer.Option(help="[rad] sensor noise on the joint angles.")] = None,
    noise_seed: Annotated[int | None, typer.Option(help="Seed of the sensor noise.")] = None,
    feedforward: Annotated[str | None, _choice(FEEDFORWARD, "The model_based controller's feedforward.")] = None,
    fic_form: Annotated[str | None, _choice(FIC_FORMS, "The fic controller's form.")] = None,
    engine: Annotated[str | None, _choice(ENGINES, "compiled: the numba kernel; numpy: the readable one.")] = None,
    population: Annotated[int | None, typer.Option(help="GA population size.")] = None,
    generations: Annotated[
        int | None, typer.Option(help="GA generations (the initial population is the first).")
    ] = None,
    crossover_prob: Annotated[float | None, typer.Option(help="SBX crossover probability.")] = None,
    seed: Annotated[int | None, typer.Option(help="The GA's seed (default: drawn at submission).")] = None,
    priority: Annotated[int | None, typer.Option(help="Higher runs first.")] = None,
    objective: Annotated[
        str | None,
        _choice(
            OBJECTIVES,
            "J of Eq. 12 (the paper's), J + w·E with the effort E, or J and E together (a Pareto front).",
        ),
    ] = None,
    torque_weight: Annotated[float | None, typer.Option(help="w of a weighted objective J + w·E.")] = None,
    torque_peak_max: Annotated[
        float | None, typer.Option(help="[N·m] constraint: the worst joint's peak torque at most this.")
    ] = None,
    torque_rms_max: Annotated[
        float | None, typer.Option(help="[N·m] constraint: the worst joint's RMS torque at most this.")
    ] = None,
    saturation_max: Annotated[
        float | None, typer.Option(help="Constraint: at most this share (0…1) of samples clipped at τ_max.")
    ] = None,
    noise_seed_count: Annotated[
        int | None, typer.Option(help="Tune over this many noise seeds (the noise seed and the next ones).")
    ] = None,
    payload_scale: Annotated[
        list[float] | None,
        typer.Option(
            metavar="FACTOR",
            help="A factor on the platform's mass and inertia to tune over (repeatable: each one a scenario; "
            "default 1 alone).",
            show_default=False,
        ),
    ] = None,
    viscous_friction: Annotated[
        list[float] | None,
        typer.Option(
            metavar="B",
            help="[N·m·s/rad] a viscous friction b of the plant to tune over (repeatable: each one a scenario; "
            "default the robot's own).",
            show_default=False,
        ),
    ] = None,
    aggregate: Annotated[
        str | None, _choice(AGGREGATES, "How the scenarios' costs combine: their mean, max, or CVaR.")
    ] = None,
    cvar_alpha: Annotated[float | None, typer.Option(help="The worst share the cvar aggregate averages.")] = None,
    algorithm: Annotated[
        str | None, _choice(ALGORITHMS, "The optimiser (`hexarot-tune algorithms` lists their options).")
    ] = None,
    bound: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME=LO:HI", help="A gain's box in log10 SI (repeatable), e.g. K_P=4.5:5.8.", show_default=False
        ),
    ] = None,
    param: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME=VALUE", help="A trajectory parameter (repeatable), e.g. radius=0.05.", show_default=False
        ),
    ] = None,
    path_file: Annotated[
        Path | None,
        typer.Option(
            "--path",
            metavar="FILE.csv",
            help="Tune on your own path: waypoints, a header t,x,y,z,roll,pitch,yaw and one a line "
            "(hexarot-tune path check FILE checks it first).",
        ),
    ] = None,
    path_units: PathUnits = DEFAULT_PATH_UNITS,
    idempotency_key: Annotated[
        str | None, typer.Option(metavar="KEY", help="Submitting again with the same key returns the same job.")
    ] = None,
    wait: Annotated[
        bool, typer.Option("--wait", help="Watch the job until it ends; exit 1 unless it succeeds.")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print only the job's id.")] = False,
    as_json: AsJson = False,
    retry_seconds: RetrySeconds = DEFAULT_RETRY_SECONDS,
) -> None:
    """Submit a tuning job (no options: the default job).

    The default job: model_based on the spiral, population 100 × 20 generations. The flags set the
    common fields of the job spec; --spec FILE gives a whole spec (TOML or JSON), which the flags
    then override. The service validates the spec and names a bad field.
    """
    from .render import spec_summary
    from .spec_input import build_spec

    robot = None
    if robot_file is not None:
        from .robot_input import read_robot_file

        robot = read_robot_file(robot_file)
    spec = build_spec(
        spec_file=spec_file,
        flags={
            "controller": controller,
            "layout": layout,
            "priority": priority,
            "scenario.trajectory": trajectory,
            "scenario.duration": duration,
            "scenario.sample_time": sample_time,
            "scenario.noise_std": noise_std,
            "scenario.seed": noise_seed,
            "scenario.feedforward": feedforward,
            "scenario.fic_form": fic_form,
            "scenario.engine": engine,
            "ga.population": population,
            "ga.generations": generations,
            "ga.crossover_prob": crossover_prob,
            "ga.seed": seed,
            "objective.kind": objective,
            "objective.torque_weight": torque_weight,
            "constraints.torque_peak_max": torque_peak_max,
            "constraints.torque_rms_max": torque_rms_max,
            "constraints.saturation_max": saturation_max,
            "robust.noise_seed_count": noise_seed_count,
            "robust.payload_scale": payload_scale or None,
            "robust.viscous_friction": viscous_friction or None,
            "robust.aggregate": aggregate,
            "robust.cvar_alpha": cvar_alpha,
            "algorithm.name": algorithm,
            "scenario.robot": robot,
        },
        bounds=bound or [],
        params=param or [],
    )
    if path_file is not None:
        from .path_input import with_path

        spec = with_path(spec, path_file, units=path_units)

    with options.connect(url, token) as client:
        try:
            job = client.submit(spec, idempotency_key=idempotency_key)
        except ServiceError as exc:
            if path_file is None or exc.status_code != 413:
                raise
            rows = len(spec["scenario"]["trajectory_params"]["waypoints"])
            too_large = f"the path file {path_file} ({rows:,} waypoints) makes the spec too large"
            raise SpecInputError(f"{too_large}: {exc}") from exc
        if quiet:
            typer.echo(job["id"])
        elif not (as_json and wait):
            if as_json:
                print_json(job)
            else:
                typer.echo(f"job {job['id']} {job['status']}: {spec_summary(job['spec'])}")
        if wait:
            _finish_watch(client, job["id"], as_json=as_json, quiet=quiet, retry_seconds=retry_seconds)


def _finish_watch(
    client: Client, job_id: int, *, as_json: bool, quiet: bool = False, retry_seconds: float = DEFAULT_RETRY_SECONDS
) -> None:
    import sys

    from .render import cost, feasibility_text, saturation_text, status_text, warning_lines
    from .results import stopped_at
    from .robot_input import tau_max
    from .watch import watch as follow

    job = follow(client, job_id, console=options.stderr(), retry_seconds=retry_seconds)
    sys.stderr.flush()  # the progress before the outcome, where both go to one pipe
    if as_json:
        print_json(job)
    elif not quiet and job["status"] == JobStatus.SUCCEEDED:
        result, spec = job["result"], job["spec"]
        saturated = saturation_text(result, tau_max(spec))
        feasibility = feasibility_text(result, spec)
        typer.echo(
            f"job {job_id} {status_text(job)}: best J {cost(result['cost'], digits=10)}, "
            f"e_MS {cost(result.get('e_ms'))} deg²"
            + (f"; {feasibility}" if feasibility else "")
            + (f"; torque SATURATED: {saturated}" if saturated else "")
            + f" (hexarot-tune result {job_id} shows the gains)"
        )
        for line in warning_lines(job):
            typer.echo(line)
    if job["status"] != JobStatus.SUCCEEDED:
        reason = f": {job['error']}" if job.get("error") else ""
        ran = (job.get("progress") or {}).get("generation")
        hint = f" (hexarot-tune result {job_id} shows the best gains it found)" if ran else ""
        raise fail(f"job {job_id} {stopped_at(job) if ran else job['status']}{reason}{hint}")


@reports_errors
def watch(
    job_id: JobId,
    url: Url = DEFAULT_URL,
    token: Token = None,
    as_json: AsJson = False,
    retry_seconds: RetrySeconds = DEFAULT_RETRY_SECONDS,
) -> None:
    """Follow a job to its end, with its progress, best J and ETA.

    A progress bar on a terminal, else a line per generation (on stderr); the outcome on stdout,
    with the torque flagged where it saturates. A service that stops answering meanwhile (a
    restart) is waited for up to --retry-seconds, then followed from where it was. Exit 1 unless
    the job succeeds.
    """
    with options.connect(url, token) as client:
        _finish_watch(client, job_id, as_json=as_json, retry_seconds=retry_seconds)


@reports_errors
def status(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None, as_json: AsJson = False) -> None:
    """Show a job: its state, spec, progress, times and error."""
    from .render import job_lines

    with options.connect(url, token) as client:
        job = client.job(job_id)
    _answer(job, as_json=as_json, show=lambda: typer.echo("\n".join(job_lines(job))))


@reports_errors
def list_jobs(
    url: Url = DEFAULT_URL,
    token: Token = None,
    status: Annotated[str | None, _choice(tuple(JobStatus), "Only jobs in this state.")] = None,
    limit: Annotated[int, typer.Option(min=1, help="Jobs per page.")] = 20,
    offset: Annotated[int, typer.Option(min=0, help="Jobs to skip (newest first).")] = 0,
    as_json: AsJson = False,
) -> None:
    """List jobs, newest first."""
    from .render import jobs_table

    with options.connect(url, token) as client:
        page = client.jobs(status=status, limit=limit, offset=offset)
    if as_json:
        print_json(page)
        return
    jobs, count = page["data"], page["count"]
    if not jobs:
        typer.echo("no jobs" + (f" {status}" if status else "") + (f" past {offset}" if offset and count else ""))
        return
    title = f"jobs {offset + 1}–{offset + len(jobs)} of {count}"
    options.stdout().print(jobs_table(jobs, title=title))


@reports_errors
def history(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None, as_json: AsJson = False) -> None:
    """Show every generation of a job and its costs.

    Evaluations, best / mean / median cost, divergences and compute time per generation; for a job
    with constraints, whether each generation's best meets them (its best J may rise when the
    best first becomes feasible).
    """
    from .render import has_constraints, history_table

    with options.connect(url, token) as client:
        rows = client.history(job_id)
        constrained = not as_json and has_constraints(client.job(job_id)["spec"])

    def show() -> None:
        if rows:
            title = f"job {job_id}: {len(rows)} generation(s)"
            if constrained:
                first = next((row["generation"] for row in rows if row.get("feasible")), None)
                title += f", first feasible best at generation {first}" if first else ", no feasible best yet"
            options.stdout().print(history_table(rows, title=title, constrained=constrained))
        else:
            typer.echo(f"job {job_id} has no generation yet")

    _answer(rows, as_json=as_json, show=show)


@reports_errors
def cancel(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None, as_json: AsJson = False) -> None:
    """Cancel a job (a running one at its next generation).

    A queued job is cancelled at once, a running one at its next generation boundary; `result`
    then shows the best gains it found.
    """
    with options.connect(url, token) as client:
        job = client.cancel(job_id)
    if as_json:
        print_json(job)
    elif job["status"] == JobStatus.CANCELLED:
        typer.echo(f"job {job_id} cancelled")
    else:
        typer.echo(f"job {job_id} {job['status']}: cancel requested; it stops at the next generation boundary")


@reports_errors
def delete(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None) -> None:
    """Delete a finished job and its history.

    A running job cannot be deleted: cancel it first.
    """
    with options.connect(url, token) as client:
        client.delete(job_id)
    typer.echo(f"job {job_id} deleted")


@reports_errors
def algorithms(url: Url = DEFAULT_URL, token: Token = None, as_json: AsJson = False) -> None:
    """List the optimisers a job may choose, with their options.

    What `submit --algorithm` (the spec's algorithm.name) takes, and each one's options.
    """
    from .render import algorithms_table

    with options.connect(url, token) as client:
        listed = client.algorithms()
    _answer(listed, as_json=as_json, show=lambda: options.stdout().print(algorithms_table(listed)))


@reports_errors
def health(
    url: Url = DEFAULT_URL,
    token: Token = None,
    wait: Annotated[float, typer.Option(min=0.0, help="[s] keep trying this long while the service is not up.")] = 0.0,
) -> None:
    """Check that the service and its store are up.

    The service answers, and its store is reachable and migrated.
    """
    deadline = time.monotonic() + wait
    with options.connect(url, token) as client:
        while True:
            try:
                answer = client.health()
                break
            except ClientError as exc:
                # a starting service refuses connections or answers 503 until its store is ready
                retry = isinstance(exc, Unreachable) or getattr(exc, "status_code", 0) == 503
                if not retry or time.monotonic() >= deadline:
                    raise
                time.sleep(0.2)
    typer.echo(f"{client.url}: " + ", ".join(f"{key} {value}" for key, value in answer.items() if value is not None))
