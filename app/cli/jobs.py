"""The commands that drive jobs on a service, over HTTP: submit, watch, status, list, history,
result, cancel, delete, algorithms and health. They speak the service's JSON and import nothing of it.

Each command imports its renderers and helpers inside its body, so `--help` loads none of them.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from sim.names import CONTROLLERS, ENGINES, FEEDFORWARD, FIC_FORMS, TRAJECTORIES
from workers.states import JobStatus

from . import options
from .errors import ClientError, CommandError, Unreachable
from .options import DEFAULT_URL, AsJson, JobId, Token, Url, fail, print_json, reports_errors

if TYPE_CHECKING:
    from .client import Client

__all__ = [
    "submit",
    "watch",
    "status",
    "list_jobs",
    "history",
    "result",
    "cancel",
    "delete",
    "algorithms",
    "health",
    "finished_job",
    "OBJECTIVES",
    "ALGORITHMS",
]

OBJECTIVES = ("eq12", "weighted", "pareto")
"""The spec's `objective.kind`s, for the help of `submit --objective` (the client commands load no
pydantic: a test checks this against `workers.goals.OBJECTIVES`)."""

ALGORITHMS = ("ga", "de", "cmaes", "pso", "nsga2")
"""The spec's `algorithm.name`s, for the help of `submit --algorithm` (checked against
`workers.algorithms.ALGORITHMS` by a test; `hexarot-tune algorithms` lists them from the service)."""


def _answer(value: Any, *, as_json: bool, show: Callable[[], None]) -> None:
    """Print the service's JSON `value` with --json, else `show()` it for a person."""
    if as_json:
        print_json(value)
    else:
        show()


def _one_of(names) -> str:
    """`a, b or c`."""
    return f"{', '.join(names[:-1])} or {names[-1]}" if len(names) > 1 else names[0]


@reports_errors
def submit(
    url: Url = DEFAULT_URL,
    token: Token = None,
    spec_file: Annotated[
        Path | None, typer.Option("--spec", help="A job spec in TOML or JSON; the flags below override its fields.")
    ] = None,
    controller: Annotated[str | None, typer.Option(help=f"{_one_of(CONTROLLERS)}.")] = None,
    layout: Annotated[str | None, typer.Option(help="shared, paper ([a,b,c,c,b,a]) or per_joint.")] = None,
    trajectory: Annotated[str | None, typer.Option(help=f"{_one_of(TRAJECTORIES)}.")] = None,
    duration: Annotated[float | None, typer.Option(help="[s] simulate the path's first seconds only.")] = None,
    sample_time: Annotated[float | None, typer.Option(help="[s] control period and integration step.")] = None,
    noise_std: Annotated[float | None, typer.Option(help="[rad] sensor noise on the joint angles.")] = None,
    noise_seed: Annotated[int | None, typer.Option(help="Seed of the sensor noise.")] = None,
    feedforward: Annotated[str | None, typer.Option(help=f"{_one_of(FEEDFORWARD)} (model_based).")] = None,
    fic_form: Annotated[str | None, typer.Option(help=f"{_one_of(FIC_FORMS)} (fic).")] = None,
    engine: Annotated[str | None, typer.Option(help=f"{_one_of(ENGINES)} (compiled: the numba kernel).")] = None,
    population: Annotated[int | None, typer.Option(help="GA population size.")] = None,
    generations: Annotated[
        int | None, typer.Option(help="GA generations (the initial population is the first).")
    ] = None,
    crossover_prob: Annotated[float | None, typer.Option(help="SBX crossover probability.")] = None,
    seed: Annotated[int | None, typer.Option(help="The GA's seed (default: drawn at submission).")] = None,
    priority: Annotated[int | None, typer.Option(help="Higher runs first.")] = None,
    objective: Annotated[
        str | None,
        typer.Option(
            help=f"{_one_of(OBJECTIVES)}: J of Eq. 12 (the paper's), J + w·E with the effort E, or J and E "
            "together (a Pareto front)."
        ),
    ] = None,
    torque_weight: Annotated[float | None, typer.Option(help="w of a weighted objective J + w·E.")] = None,
    torque_rms_max: Annotated[
        float | None, typer.Option(help="[N·m] constraint: the worst joint's RMS torque at most this.")
    ] = None,
    noise_seed_count: Annotated[
        int | None, typer.Option(help="Tune over this many noise seeds (the noise seed and the next ones).")
    ] = None,
    algorithm: Annotated[
        str | None,
        typer.Option(help=f"The optimiser: {_one_of(ALGORITHMS)} (`hexarot-tune algorithms` lists their options)."),
    ] = None,
    bound: Annotated[
        list[str] | None, typer.Option(help="NAME=LO:HI, a gain's box in log10 SI (repeatable).", show_default=False)
    ] = None,
    param: Annotated[
        list[str] | None, typer.Option(help="NAME=VALUE, a trajectory parameter (repeatable).", show_default=False)
    ] = None,
    idempotency_key: Annotated[
        str | None, typer.Option(help="Submitting again with the same key returns the same job.")
    ] = None,
    wait: Annotated[
        bool, typer.Option("--wait", help="Watch the job until it ends; exit 1 unless it succeeds.")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print only the job's id.")] = False,
    as_json: AsJson = False,
) -> None:
    """Submit a tuning job; with no options the default job (model_based on the spiral, 100 × 20).

    The flags set the common fields of the job spec; --spec FILE gives a whole spec (TOML or
    JSON), which the flags then override. The service validates the spec and names a bad field.
    """
    from .render import spec_summary
    from .spec_input import build_spec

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
            "constraints.torque_rms_max": torque_rms_max,
            "robust.noise_seed_count": noise_seed_count,
            "algorithm.name": algorithm,
        },
        bounds=bound or [],
        params=param or [],
    )

    with options.connect(url, token) as client:
        job = client.submit(spec, idempotency_key=idempotency_key)
        if quiet:
            typer.echo(job["id"])
        elif not (as_json and wait):
            if as_json:
                print_json(job)
            else:
                typer.echo(f"job {job['id']} {job['status']}: {spec_summary(job['spec'])}")
        if wait:
            _finish_watch(client, job["id"], as_json=as_json, quiet=quiet)


def _finish_watch(client: Client, job_id: int, *, as_json: bool, quiet: bool = False) -> None:
    from .render import cost
    from .watch import watch as follow

    job = follow(client, job_id, console=options.stderr())
    if as_json:
        print_json(job)
    elif not quiet:
        if job["status"] == JobStatus.SUCCEEDED:
            result = job["result"]
            typer.echo(
                f"job {job_id} succeeded: best J {cost(result['cost'], digits=10)}, "
                f"e_MS {cost(result.get('e_ms'))} deg² (hexarot-tune result {job_id} shows the gains)"
            )
    if job["status"] != JobStatus.SUCCEEDED:
        reason = f": {job['error']}" if job.get("error") else ""
        raise fail(f"job {job_id} {job['status']}{reason}")


@reports_errors
def watch(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None, as_json: AsJson = False) -> None:
    """Follow a job to its end: a progress bar of generations, best cost and ETA; exit 1 unless it succeeds."""
    with options.connect(url, token) as client:
        _finish_watch(client, job_id, as_json=as_json)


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
    status: Annotated[str | None, typer.Option(help=f"Only jobs in this state ({', '.join(JobStatus)}).")] = None,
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
    """Show every generation of a job: evaluations, best / mean / median cost, divergences, time."""
    from .render import history_table

    with options.connect(url, token) as client:
        rows = client.history(job_id)

    def show() -> None:
        if rows:
            options.stdout().print(history_table(rows, title=f"job {job_id}: {len(rows)} generation(s)"))
        else:
            typer.echo(f"job {job_id} has no generation yet")

    _answer(rows, as_json=as_json, show=show)


def finished_job(client: Client, job_id: int) -> dict:
    """The job resource of `job_id`; `CommandError` if it has no result yet."""
    job = client.job(job_id)
    if not job.get("result"):
        progress = job.get("progress") or {}
        raise CommandError(
            f"job {job_id} has no result ({job['status']}, generation {progress.get('generation') or 0}/"
            f"{progress.get('generations', '?')}); `hexarot-tune watch {job_id}` waits for it"
        )
    return job


def _write_toml(path: Path, text: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise CommandError(f"cannot write {path}: {exc.strerror or exc}") from exc


@reports_errors
def result(
    job_id: JobId,
    url: Url = DEFAULT_URL,
    token: Token = None,
    as_json: AsJson = False,
    toml: Annotated[
        Path | None, typer.Option("--toml", help="Write the tuned gains to this TOML file.", show_default=False)
    ] = None,
    point: Annotated[
        int | None,
        typer.Option(
            "--point",
            min=1,
            help="With --toml, a pareto job's front point K (as numbered in the front's table).",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Show a finished job's best gains per joint [SI], its cost J and e_MS, the torque effort, what
    it optimised (feasibility, constraint violations, validation gap) and a pareto job's front."""
    from .export import gains_toml
    from .front import knee_index
    from .render import cost, front_table, goal_lines, result_tables

    if point is not None and toml is None:
        raise CommandError("--point K exports front point K: give the file with --toml FILE")
    with options.connect(url, token) as client:
        job = finished_job(client, job_id)
        spec = job["spec"]
        pareto = (spec.get("objective") or {}).get("kind") == "pareto"
        if point is not None and not pareto:
            raise CommandError(f"job {job_id} is not a pareto job: it has no front to take point {point} of")
        front = client.front(job_id) if pareto else []
    best = job["result"]
    if toml is not None:
        if point is not None and point > len(front):
            raise CommandError(f"job {job_id}'s front has {len(front)} point(s), not {point}")
        _write_toml(toml, gains_toml(job, point=None if point is None else (point, front[point - 1])))
    if as_json:
        print_json(best)
    else:
        console = options.stdout()
        console.print(
            f"job {job_id}: {spec['controller']} on the {spec['scenario']['trajectory']}, {spec['layout']} gains, "
            f"{best['engine']} engine"
        )
        console.print(
            f"best J {cost(best['cost'], digits=10)}   e_MS {cost(best.get('e_ms'))} deg²   "
            f"diverged {'yes' if best['diverged'] else 'no'}"
        )
        for line in goal_lines(best, spec):
            console.print(line)
        for table in result_tables(best):
            console.print(table)
        if front:
            title = f"Pareto front: {len(front)} point(s), by J (--toml FILE --point K exports point K)"
            console.print(front_table(front, knee=knee_index(front), title=title))
        if best.get("at_bound"):
            console.print(f"at a bound of its box (widen it?): {', '.join(best['at_bound'])}")
        console.print(f"spec hash {best['spec_hash']}")
    if toml is not None:
        what = "the tuned gains" if point is None else f"front point {point}'s gains"
        typer.echo(f"wrote {what} to {toml}", err=True)


@reports_errors
def cancel(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None, as_json: AsJson = False) -> None:
    """Cancel a job: a queued one at once, a running one at its next generation boundary."""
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
    """Delete a finished job and its history (a running job cannot be deleted: cancel it first)."""
    with options.connect(url, token) as client:
        client.delete(job_id)
    typer.echo(f"job {job_id} deleted")


@reports_errors
def algorithms(url: Url = DEFAULT_URL, token: Token = None, as_json: AsJson = False) -> None:
    """List the optimisers a job may choose (`--algorithm`, the spec's algorithm.name) and their options."""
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
    """Check that the service answers and its store is reachable and migrated."""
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
