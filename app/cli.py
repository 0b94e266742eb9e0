"""The `hexarot-tune` command line.

Commands today: `hexarot-tune worker [--concurrency N] [--once]` runs tuning workers, and
`hexarot-tune db upgrade` migrates the job store. Client commands (submit, status, history …)
join this same app later. Heavy imports live inside the commands, so `--help` stays fast and a
client command never loads the GA or the plant.
"""

from __future__ import annotations

import typer

__all__ = ["app", "db_app", "main"]

app = typer.Typer(
    name="hexarot-tune",
    help="Tune the controller gains of a hexarot parallel manipulator by genetic algorithm.",
    no_args_is_help=True,
    add_completion=False,
)
db_app = typer.Typer(help="The job store (HEXAROT_DATABASE_URL; default an SQLite file).", no_args_is_help=True)
app.add_typer(db_app, name="db")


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
    from workers.process import serve

    try:
        status = serve(concurrency=concurrency, once=once)
    except StoreError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(1) from exc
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
        store.upgrade(revision)
        current = migrate.current_revision(store)
    except StoreError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(1) from exc
    typer.echo(f"job store {store.display_url} is at revision {current}")


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
