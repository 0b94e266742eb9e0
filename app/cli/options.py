"""What the commands share: the service's URL and token options, a job id, `--json`, the one-line
error report, the consoles, and `connect()`, the client every command that talks to a service uses.

Light on purpose (typer only): everything heavier is imported by the command that needs it.
"""

from __future__ import annotations

import functools
import json
import os
from typing import TYPE_CHECKING, Annotated, Any

import typer

from .errors import ClientError, CommandError, LocalError, SpecInputError

if TYPE_CHECKING:
    from rich.console import Console

    from .client import Client

__all__ = [
    "DEFAULT_URL",
    "Url",
    "Token",
    "JobId",
    "AsJson",
    "DEFAULT_RETRY_SECONDS",
    "RetrySeconds",
    "fail",
    "reports_errors",
    "connect",
    "stdout",
    "stderr",
    "print_json",
]

DEFAULT_URL = "http://127.0.0.1:8000"
"""Where `hexarot-tune serve` listens by default (HEXAROT_URL overrides it for the client)."""

Url = Annotated[
    str,
    typer.Option(
        "--url", envvar="HEXAROT_URL", metavar="URL", help="Base URL of the hexarot-tune service.", show_envvar=True
    ),
]
Token = Annotated[
    str | None,
    typer.Option(
        "--token",
        envvar="HEXAROT_API_TOKEN",
        metavar="TOKEN",
        help="Bearer token of the service.",
        show_envvar=True,
        show_default=False,
    ),
]
JobId = Annotated[int, typer.Argument(min=1, help="The job's id.", show_default=False)]

DEFAULT_RETRY_SECONDS = 60.0
"""[s] how long a follower of a job waits for a service that stopped answering (HEXAROT_CLIENT_RETRY_SECONDS)."""


def _finite_seconds(value: float) -> float:
    if value != value or value == float("inf"):  # click's range check lets nan and inf through
        raise typer.BadParameter(f"{value} is not a finite number of seconds")
    return value


RetrySeconds = Annotated[
    float,
    typer.Option(
        "--retry-seconds",
        envvar="HEXAROT_CLIENT_RETRY_SECONDS",
        metavar="SECONDS",
        min=0.0,
        callback=_finite_seconds,
        help="[s] While following a job, wait this long for a service that stops answering (a restart: the job "
        "goes on in the workers), then give up; 0: give up at once.",
        show_envvar=True,
    ),
]
AsJson = Annotated[bool, typer.Option("--json", help="Print the service's JSON instead of a table.")]


def fail(message: str, *, status: int = 1) -> typer.Exit:
    """Print `error: message` on stderr; the `typer.Exit(status)` to raise."""
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(status)


def reports_errors(command):
    """Turn the failures a user can meet into one line on stderr and exit status 1."""

    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        try:
            return command(*args, **kwargs)
        except (ClientError, CommandError, LocalError, SpecInputError) as exc:
            raise fail(str(exc)) from None
        except KeyboardInterrupt:
            typer.echo("interrupted", err=True)
            raise typer.Exit(130) from None

    return wrapper


def connect(url: str, token: str | None) -> Client:
    """The client the commands use (tests replace this to talk to a fake or an in-process app)."""
    from .client import Client  # httpx: loaded by the commands that talk to a service, not by --help

    return Client(url=url, token=token)


def stdout() -> Console:
    """A console for the tables: no markup, and wide enough on a pipe not to fold their columns."""
    from rich.console import Console

    # markup off: the tables' units read [s], [SI], which rich would take for style tags
    console = Console(highlight=False, markup=False)
    if not console.is_terminal and "COLUMNS" not in os.environ:
        # a pipe or a file has no width; rich's 80 columns would fold the tables' columns
        console.width = 160
    return console


def stderr() -> Console:
    """A console on stderr, for progress and the campaign's log."""
    from rich.console import Console

    return Console(stderr=True, highlight=False, markup=False, soft_wrap=True)  # a log line stays one line


def print_json(value: Any) -> None:
    """The service's JSON, indented (no NaN: the service never sends one)."""
    typer.echo(json.dumps(value, indent=2, allow_nan=False))
