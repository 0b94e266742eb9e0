"""The `hexarot-tune` command line: run the service and the workers, and drive them as a client.

Server side: `serve` (the REST service), `worker` (tuning workers), `db upgrade` (the job store's
migrations). Client side, over HTTP (`--url`/HEXAROT_URL, `--token`/HEXAROT_API_TOKEN): `submit`,
`watch`, `status`, `list`, `history`, `result`, `cancel`, `delete`, `verify`, `plot`, `health`.

Errors, whether the service's (a 4xx detail), the network's (connection refused) or the user's
(an unreadable spec file), are one line on stderr and a non-zero exit status, never a traceback.
Exit status: 0 done; 1 an error, a job that did not succeed, or a cost that did not reproduce;
2 a usage error. Heavy imports live inside the commands, so `--help` stays fast and a client
command loads numpy, the plant or matplotlib only when it simulates or plots.
"""

from __future__ import annotations

import functools
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from .client import DEFAULT_URL, Client, ClientError, Unreachable

__all__ = ["app", "db_app", "main", "REPRODUCE_RTOL"]

REPRODUCE_RTOL = 1e-9
"""`verify` fails when |J_stored - J_resimulated| / |J_stored| exceeds this."""

app = typer.Typer(
    name="hexarot-tune",
    help="Tune the controller gains of a hexarot parallel manipulator by genetic algorithm.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # plain help text: units are written [s], [rad], which rich markup would swallow as tags
    rich_markup_mode=None,
)
db_app = typer.Typer(
    help="The job store (HEXAROT_DATABASE_URL; default an SQLite file).", no_args_is_help=True, rich_markup_mode=None
)
app.add_typer(db_app, name="db")

# ----------------------------------------------------------------------------- shared options
Url = Annotated[
    str,
    typer.Option("--url", envvar="HEXAROT_URL", help="Base URL of the hexarot-tune service.", show_envvar=True),
]
Token = Annotated[
    str | None,
    typer.Option(
        "--token", envvar="HEXAROT_API_TOKEN", help="Bearer token of the service.", show_envvar=True, show_default=False
    ),
]
JobId = Annotated[int, typer.Argument(min=1, help="The job's id.", show_default=False)]
AsJson = Annotated[bool, typer.Option("--json", help="Print the service's JSON instead of a table.")]


class CommandError(RuntimeError):
    """A client command could not run (a bad spec file, a job without a result); one line says why."""


def _fail(message: str, *, status: int = 1) -> typer.Exit:
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(status)


def _reports_errors(command):
    """Turn the failures a user can meet into one line on stderr and exit status 1."""
    from .local import LocalError
    from .spec_input import SpecInputError

    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        try:
            return command(*args, **kwargs)
        except (ClientError, CommandError, LocalError, SpecInputError) as exc:
            raise _fail(str(exc)) from None
        except KeyboardInterrupt:
            typer.echo("interrupted", err=True)
            raise typer.Exit(130) from None

    return wrapper


def _client(url: str, token: str | None) -> Client:
    """The client the commands use (tests replace this to talk to an in-process app)."""
    return Client(url=url, token=token)


def _stdout():
    from rich.console import Console

    # markup off: the tables' units read [s], [SI], which rich would take for style tags
    console = Console(highlight=False, markup=False)
    if not console.is_terminal and "COLUMNS" not in os.environ:
        # a pipe or a file has no width; rich's 80 columns would fold the tables' columns
        console.width = 160
    return console


def _stderr():
    from rich.console import Console

    return Console(stderr=True, highlight=False, markup=False)


def _print_json(value: Any) -> None:
    typer.echo(json.dumps(value, indent=2, allow_nan=False))


# ----------------------------------------------------------------------------- server side
@app.command()
def serve(
    host: Annotated[str | None, typer.Option(help="Address to listen on (HEXAROT_HOST; default 127.0.0.1).")] = None,
    port: Annotated[int | None, typer.Option(min=0, max=65535, help="Port (HEXAROT_PORT; default 8000).")] = None,
) -> None:
    """Run the REST service (FastAPI under uvicorn) on the job store of HEXAROT_DATABASE_URL.

    Migrates the store first. A non-loopback --host needs HEXAROT_API_TOKEN, unless
    HEXAROT_ALLOW_NO_TOKEN=1 declares the network trusted. SIGTERM or Ctrl-C stops it.
    """
    import pydantic

    from workers.errors import StoreError

    from . import main as service
    from .settings import ApiSettings, get_settings

    overrides = {name: value for name, value in {"host": host, "port": port}.items() if value is not None}
    try:
        # explicit options win over HEXAROT_HOST / HEXAROT_PORT; the rest still comes from the environment
        settings = ApiSettings(**overrides) if overrides else get_settings()
        service.serve(settings)
    except pydantic.ValidationError as exc:
        problems = "; ".join(f"HEXAROT_{'.'.join(map(str, e['loc'])).upper()}: {e['msg']}" for e in exc.errors())
        raise _fail(f"invalid settings: {problems}") from None
    except (service.RefusedToListen, StoreError) as exc:
        raise _fail(str(exc)) from None


@app.command()
def worker(
    concurrency: int = typer.Option(1, "--concurrency", "-c", min=1, max=64, help="Worker processes to run."),
    once: bool = typer.Option(False, "--once", help="Run jobs until none is ready to claim, then exit."),
) -> None:
    """Run tuning workers: claim queued jobs, run their GA, write every generation back.

    SIGTERM finishes the current generation, hands the job back to the queue and exits.
    Settings come from HEXAROT_* variables (HEXAROT_DATABASE_URL, HEXAROT_LEASE_SECONDS, …).
    """
    from workers.errors import StoreError
    from workers.process import serve as serve_workers

    try:
        status = serve_workers(concurrency=concurrency, once=once)
    except StoreError as exc:
        raise _fail(str(exc)) from exc
    raise typer.Exit(status)


@db_app.command("upgrade")
def db_upgrade(
    revision: str = typer.Argument("head", help="Revision to migrate to."),
) -> None:
    """Apply the job store's migrations (creates the schema in an empty database)."""
    from workers import migrate
    from workers.errors import StoreError
    from workers.store import Store

    try:
        store = Store.from_settings()
        migrate.upgrade(store, revision)
        current = migrate.current_revision(store)
    except StoreError as exc:
        raise _fail(str(exc)) from exc
    typer.echo(f"job store {store.display_url} is at revision {current}")


# ----------------------------------------------------------------------------- submitting
@app.command()
@_reports_errors
def submit(
    url: Url = DEFAULT_URL,
    token: Token = None,
    spec_file: Annotated[
        Path | None, typer.Option("--spec", help="A job spec in TOML or JSON; the flags below override its fields.")
    ] = None,
    controller: Annotated[str | None, typer.Option(help="pid, fic, observer_pd or model_based.")] = None,
    layout: Annotated[str | None, typer.Option(help="shared, paper ([a,b,c,c,b,a]) or per_joint.")] = None,
    trajectory: Annotated[str | None, typer.Option(help="spiral, sine, square or random.")] = None,
    duration: Annotated[float | None, typer.Option(help="[s] simulate the path's first seconds only.")] = None,
    sample_time: Annotated[float | None, typer.Option(help="[s] control period and integration step.")] = None,
    noise_std: Annotated[float | None, typer.Option(help="[rad] sensor noise on the joint angles.")] = None,
    noise_seed: Annotated[int | None, typer.Option(help="Seed of the sensor noise.")] = None,
    feedforward: Annotated[str | None, typer.Option(help="gravity or full (model_based).")] = None,
    fic_form: Annotated[str | None, typer.Option(help="positional or incremental (fic).")] = None,
    engine: Annotated[str | None, typer.Option(help="compiled (numba) or numpy.")] = None,
    population: Annotated[int | None, typer.Option(help="GA population size.")] = None,
    generations: Annotated[
        int | None, typer.Option(help="GA generations (the initial population is the first).")
    ] = None,
    crossover_prob: Annotated[float | None, typer.Option(help="SBX crossover probability.")] = None,
    seed: Annotated[int | None, typer.Option(help="The GA's seed (default: drawn at submission).")] = None,
    priority: Annotated[int | None, typer.Option(help="Higher runs first.")] = None,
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
        },
        bounds=bound or [],
        params=param or [],
    )

    with _client(url, token) as client:
        job = client.submit(spec, idempotency_key=idempotency_key)
        if quiet:
            typer.echo(job["id"])
        elif not (as_json and wait):
            if as_json:
                _print_json(job)
            else:
                typer.echo(f"job {job['id']} {job['status']}: {spec_summary(job['spec'])}")
        if wait:
            _finish_watch(client, job["id"], as_json=as_json, quiet=quiet)


def _finish_watch(client: Client, job_id: int, *, as_json: bool, quiet: bool = False) -> None:
    from .render import cost
    from .watch import watch as follow

    job = follow(client, job_id, console=_stderr())
    if as_json:
        _print_json(job)
    elif not quiet:
        if job["status"] == "succeeded":
            result = job["result"]
            typer.echo(
                f"job {job_id} succeeded: best J {cost(result['cost'], digits=10)}, "
                f"e_MS {cost(result.get('e_ms'))} deg² (hexarot-tune result {job_id} shows the gains)"
            )
    if job["status"] != "succeeded":
        reason = f": {job['error']}" if job.get("error") else ""
        raise _fail(f"job {job_id} {job['status']}{reason}")


@app.command()
@_reports_errors
def watch(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None, as_json: AsJson = False) -> None:
    """Follow a job to its end: a progress bar of generations, best cost and ETA; exit 1 unless it succeeds."""
    with _client(url, token) as client:
        _finish_watch(client, job_id, as_json=as_json)


# ----------------------------------------------------------------------------- reading
@app.command()
@_reports_errors
def status(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None, as_json: AsJson = False) -> None:
    """Show a job: its state, spec, progress, times and error."""
    from .render import job_lines

    with _client(url, token) as client:
        job = client.job(job_id)
    if as_json:
        _print_json(job)
    else:
        typer.echo("\n".join(job_lines(job)))


@app.command("list")
@_reports_errors
def list_jobs(
    url: Url = DEFAULT_URL,
    token: Token = None,
    status: Annotated[str | None, typer.Option(help="Only jobs in this state (queued, running, succeeded, …).")] = None,
    limit: Annotated[int, typer.Option(min=1, help="Jobs per page.")] = 20,
    offset: Annotated[int, typer.Option(min=0, help="Jobs to skip (newest first).")] = 0,
    as_json: AsJson = False,
) -> None:
    """List jobs, newest first."""
    from .render import jobs_table

    with _client(url, token) as client:
        page = client.jobs(status=status, limit=limit, offset=offset)
    if as_json:
        _print_json(page)
        return
    jobs, count = page["data"], page["count"]
    if not jobs:
        typer.echo("no jobs" + (f" {status}" if status else "") + (f" past {offset}" if offset and count else ""))
        return
    title = f"jobs {offset + 1}–{offset + len(jobs)} of {count}"
    _stdout().print(jobs_table(jobs, title=title))


@app.command()
@_reports_errors
def history(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None, as_json: AsJson = False) -> None:
    """Show every generation of a job: evaluations, best / mean / median cost, divergences, time."""
    from .render import history_table

    with _client(url, token) as client:
        rows = client.history(job_id)
    if as_json:
        _print_json(rows)
    elif not rows:
        typer.echo(f"job {job_id} has no generation yet")
    else:
        _stdout().print(history_table(rows, title=f"job {job_id}: {len(rows)} generation(s)"))


def _finished_job(client: Client, job_id: int) -> dict:
    job = client.job(job_id)
    if not job.get("result"):
        progress = job.get("progress") or {}
        raise CommandError(
            f"job {job_id} has no result ({job['status']}, generation {progress.get('generation') or 0}/"
            f"{progress.get('generations', '?')}); `hexarot-tune watch {job_id}` waits for it"
        )
    return job


@app.command()
@_reports_errors
def result(
    job_id: JobId,
    url: Url = DEFAULT_URL,
    token: Token = None,
    as_json: AsJson = False,
    toml: Annotated[
        Path | None, typer.Option("--toml", help="Write the tuned gains to this TOML file.", show_default=False)
    ] = None,
) -> None:
    """Show a finished job's best gains per joint [SI], its cost J and e_MS, and the torque effort."""
    from .export import gains_toml
    from .render import cost, result_tables

    with _client(url, token) as client:
        job = _finished_job(client, job_id)
    best = job["result"]
    if toml is not None:
        try:
            toml.parent.mkdir(parents=True, exist_ok=True)
            toml.write_text(gains_toml(job), encoding="utf-8")
        except OSError as exc:
            raise CommandError(f"cannot write {toml}: {exc.strerror or exc}") from exc
    if as_json:
        _print_json(best)
    else:
        console = _stdout()
        spec = job["spec"]
        console.print(
            f"job {job_id}: {spec['controller']} on the {spec['scenario']['trajectory']}, {spec['layout']} gains, "
            f"{best['engine']} engine"
        )
        console.print(
            f"best J {cost(best['cost'], digits=10)}   e_MS {cost(best.get('e_ms'))} deg²   "
            f"diverged {'yes' if best['diverged'] else 'no'}"
        )
        for table in result_tables(best):
            console.print(table)
        if best.get("at_bound"):
            console.print(f"at a bound of its box (widen it?): {', '.join(best['at_bound'])}")
        console.print(f"spec hash {best['spec_hash']}")
    if toml is not None:
        typer.echo(f"wrote the tuned gains to {toml}", err=True)


@app.command()
@_reports_errors
def cancel(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None, as_json: AsJson = False) -> None:
    """Cancel a job: a queued one at once, a running one at its next generation boundary."""
    with _client(url, token) as client:
        job = client.cancel(job_id)
    if as_json:
        _print_json(job)
    elif job["status"] == "cancelled":
        typer.echo(f"job {job_id} cancelled")
    else:
        typer.echo(f"job {job_id} {job['status']}: cancel requested; it stops at the next generation boundary")


@app.command()
@_reports_errors
def delete(job_id: JobId, url: Url = DEFAULT_URL, token: Token = None) -> None:
    """Delete a finished job and its history (a running job cannot be deleted: cancel it first)."""
    with _client(url, token) as client:
        client.delete(job_id)
    typer.echo(f"job {job_id} deleted")


@app.command()
@_reports_errors
def health(
    url: Url = DEFAULT_URL,
    token: Token = None,
    wait: Annotated[float, typer.Option(min=0.0, help="[s] keep trying this long while the service is not up.")] = 0.0,
) -> None:
    """Check that the service answers and its store is reachable and migrated."""
    deadline = time.monotonic() + wait
    with _client(url, token) as client:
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


# ----------------------------------------------------------------------------- checking
def _best_of(job: dict, client: Client) -> tuple[dict, float, str | None]:
    """The best gains, their stored cost and engine: the result's, else the latest generation's."""
    if job.get("result"):
        best = job["result"]
        return best["gains"], best["cost"], best["engine"]
    progress = job.get("progress") or {}
    if progress.get("best_gains"):
        return progress["best_gains"], progress["best_cost"], None
    rows = client.history(job["id"])
    if not rows:
        raise CommandError(f"job {job['id']} ({job['status']}) has no generation yet: nothing to verify")
    return rows[-1]["best_gains"], rows[-1]["best_cost"], None


def relative_difference(stored: float, recomputed: float) -> float:
    """|stored - recomputed| / |stored| (the absolute difference when the stored cost is 0)."""
    if stored == recomputed:
        return 0.0
    if not (math.isfinite(stored) and math.isfinite(recomputed)):
        return math.inf
    return abs(stored - recomputed) / (abs(stored) or 1.0)


@app.command()
@_reports_errors
def verify(
    job_id: JobId,
    url: Url = DEFAULT_URL,
    token: Token = None,
    local: Annotated[
        bool, typer.Option("--local", help="Re-simulate in this process (sim.evaluate), not through POST /evaluate.")
    ] = False,
) -> None:
    """Re-simulate a job's best gains and compare with its stored best cost.

    Exit status 1 if the relative difference exceeds 1e-9; the figures are printed either way.
    """
    with _client(url, token) as client:
        job = client.job(job_id)
        gains, stored, stored_engine = _best_of(job, client)
        engine = stored_engine or job["spec"]["scenario"]["engine"]
        if local:
            from .local import simulate

            scenario = dict(job["spec"]["scenario"], engine=engine)
            again = simulate(dict(job["spec"], scenario=scenario), gains)
            recomputed, e_ms, used, by = float(again.cost[0]), float(again.e_ms[0]), again.engine, "in this process"
        else:
            scenario = dict(job["spec"]["scenario"], engine=engine)
            answer = client.evaluate(controller=job["spec"]["controller"], scenario=scenario, gains=gains)
            recomputed, e_ms, used, by = answer["cost"], answer.get("e_ms"), answer.get("engine"), f"by {client.url}"
    difference = relative_difference(stored, recomputed)
    reproduced = difference <= REPRODUCE_RTOL
    typer.echo(f"job {job_id} ({job['status']}), {engine} engine")
    typer.echo(f"  stored best J   {stored!r}")
    typer.echo(f"  re-simulated J  {recomputed!r}  ({used} engine, {by})")
    if e_ms is not None and math.isfinite(e_ms):
        typer.echo(f"  re-simulated e_MS {e_ms!r} deg²")
    verdict = "reproduced" if reproduced else "NOT reproduced"
    typer.echo(f"  relative difference {difference:.3g} (tolerance {REPRODUCE_RTOL:g}): {verdict}")
    if not reproduced:
        raise typer.Exit(1)


@app.command()
@_reports_errors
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
    with _client(url, token) as client:
        job = client.job(job_id)
        rows = client.history(job_id)
        if not rows:
            raise CommandError(f"job {job_id} ({job['status']}) has no generation yet: nothing to plot")
        errors = None
        if tracking:
            gains, _, engine = _best_of(job, client)
            scenario = dict(job["spec"]["scenario"], engine=engine or job["spec"]["scenario"]["engine"])
            if local:
                from .local import simulate

                errors = tracking_errors(simulate(dict(job["spec"], scenario=scenario), gains, series=True).series)
            else:
                answer = client.evaluate(
                    controller=job["spec"]["controller"], scenario=scenario, gains=gains, series=True
                )
                errors = tracking_errors(answer["series"])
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


@app.command()
@_reports_errors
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
    log = _stderr().print
    if local:
        _, tables = run_compare(out=out, local=True, sweep=sweep, campaign=campaign, command=command, log=log)
    else:
        with _client(url, token) as client:
            _, tables = run_compare(
                out=out, local=False, sweep=sweep, campaign=campaign, client=client, command=command, log=log
            )
    for table in tables:  # the files hold full precision; the terminal gets the Markdown
        typer.echo(report.tables.to_markdown(table))


def main() -> None:
    """Console-script entry point. An unexpected failure is one line too (HEXAROT_DEBUG=1 shows the traceback)."""
    try:
        app(prog_name="hexarot-tune")
    except Exception as exc:  # noqa: BLE001 - the last guard between a bug and the user's terminal
        if os.environ.get("HEXAROT_DEBUG"):
            raise
        typer.echo(f"error: unexpected {type(exc).__name__}: {exc} (set HEXAROT_DEBUG=1 for the traceback)", err=True)
        sys.exit(1)


if __name__ == "__main__":
    main()
