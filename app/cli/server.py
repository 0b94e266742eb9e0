"""The commands that start the pieces: `serve` (the REST service), `worker` (tuning workers) and
`db upgrade` (the job store's migrations). Each imports what it runs inside its own body (the
service, the workers, the store), so that the client commands and `--help` load none of them."""

from __future__ import annotations

from typing import Annotated

import typer

from .options import fail
from .plain import PlainCommand, PlainGroup

__all__ = ["db_app", "run_service", "run_workers", "upgrade_store"]

db_app = typer.Typer(
    help="Manage the job store.\n\nThe store of HEXAROT_DATABASE_URL (default an SQLite file).",
    no_args_is_help=True,
    rich_markup_mode=None,
    cls=PlainGroup,
)


def run_service(
    host: Annotated[str | None, typer.Option(help="Address to listen on (HEXAROT_HOST; default 127.0.0.1).")] = None,
    port: Annotated[int | None, typer.Option(min=0, max=65535, help="Port (HEXAROT_PORT; default 8000).")] = None,
) -> None:
    """Run the REST service on the job store.

    FastAPI under uvicorn, on the job store of HEXAROT_DATABASE_URL. Migrates the store first. A
    non-loopback --host needs HEXAROT_API_TOKEN, unless HEXAROT_ALLOW_NO_TOKEN=1 declares the
    network trusted. SIGTERM or Ctrl-C stops it.
    """
    import pydantic

    from app.api.main import RefusedToListen, run_server
    from app.api.settings import ApiSettings, get_settings
    from workers.errors import StoreError

    overrides = {name: value for name, value in {"host": host, "port": port}.items() if value is not None}
    try:
        # explicit options win over HEXAROT_HOST / HEXAROT_PORT; the rest still comes from the environment
        settings = ApiSettings(**overrides) if overrides else get_settings()
        run_server(settings)
    except pydantic.ValidationError as exc:
        problems = "; ".join(f"HEXAROT_{'.'.join(map(str, e['loc'])).upper()}: {e['msg']}" for e in exc.errors())
        raise fail(f"invalid settings: {problems}") from None
    except (RefusedToListen, StoreError) as exc:
        raise fail(str(exc)) from None


def run_workers(
    concurrency: int = typer.Option(1, "--concurrency", "-c", min=1, max=64, help="Worker processes to run."),
    once: bool = typer.Option(False, "--once", help="Run jobs until none is ready to claim, then exit."),
) -> None:
    """Run tuning workers that claim and run queued jobs.

    Each claims a queued job, runs its GA and writes every generation back. SIGTERM finishes the
    current generation, hands the job back to the queue and exits. Settings come from HEXAROT_*
    variables (HEXAROT_DATABASE_URL, HEXAROT_LEASE_SECONDS, …).
    """
    from workers.errors import StoreError
    from workers.runtime import process

    try:
        status = process.run_pool(concurrency=concurrency, once=once)
    except StoreError as exc:
        raise fail(str(exc)) from exc
    raise typer.Exit(status)


@db_app.command("upgrade", cls=PlainCommand)
def upgrade_store(
    revision: str = typer.Argument("head", help="Revision to migrate to."),
) -> None:
    """Apply the job store's migrations.

    Creates the schema in an empty database, or brings an older one up to date.
    """
    from workers.errors import StoreError
    from workers.store import migrate
    from workers.store.database import Store

    try:
        store = Store.from_settings()
        migrate.upgrade(store, revision)
        current = migrate.current_revision(store)
    except StoreError as exc:
        raise fail(str(exc)) from exc
    typer.echo(f"job store {store.display_url} is at revision {current}")
