"""The command line's errors: each is one line on stderr and exit status 1, never a traceback.

A module of its own that imports nothing, so that the commands can name the errors they report
without loading httpx (`hexarot-tune --help` stays fast).
"""

from __future__ import annotations

from typing import Any

__all__ = ["CommandError", "ClientError", "Unreachable", "ServiceError", "LocalError", "SpecInputError"]


class CommandError(RuntimeError):
    """A client command could not run (a bad spec file, a job without a result); one line says why."""


class ClientError(RuntimeError):
    """The service could not do what was asked; the message is one line that says why."""


class Unreachable(ClientError, ConnectionError):
    """The service did not answer at its URL (refused, timed out, or the connection broke).

    `reason`: the failure in a few words ("connection refused", "no answer in time"), for a line
    that names it beside other words (a follower's notice that it is retrying); the message by default.
    """

    def __init__(self, message: str, *, reason: str | None = None):
        super().__init__(message)
        self.reason = reason or message


class ServiceError(ClientError):
    """The service answered with an error status; `status_code` and `detail` are its answer."""

    def __init__(self, message: str, *, status_code: int, detail: Any = None):
        super().__init__(message)
        self.status_code = status_code
        self.detail = detail


class LocalError(ValueError):
    """The stored spec or gains could not be simulated here (e.g. written by another spec version)."""


class SpecInputError(ValueError):
    """The spec file or a spec flag cannot be read; the message says which and why."""
