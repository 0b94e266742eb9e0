"""Exceptions of the `workers` package: one root, each refining the built-in it specialises.

Callers may catch `WorkersError` for anything this package raises on purpose, or the built-in
(`ValueError`, `LookupError`, `RuntimeError`) when they do not care where it came from.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = [
    "WorkersError",
    "InvalidSpec",
    "JobNotFound",
    "JobNotFinished",
    "JobFinished",
    "IdempotencyConflict",
    "StoreError",
    "StoreUnavailable",
    "SchemaOutdated",
    "LeaseLost",
    "IncompatibleCheckpoint",
    "JobNotPareto",
    "spec_field_path",
]


# the spec's fields that are unions of models told apart by a tag field: field -> tag
_TAGGED_UNIONS = {"algorithm": "name"}


class WorkersError(Exception):
    """The tuning workers or the job store could not do what was asked."""

    def __init__(self, message: str | None = None):
        super().__init__(message or self.__doc__)


class InvalidSpec(WorkersError, ValueError):
    """The job spec is invalid; nothing was stored.

    `errors` lists (field, message) pairs; a field is a dotted path into the spec's JSON
    (`bounds.K_P`, `scenario.trajectory_params.radius`, `ga.population`).
    """

    def __init__(self, errors: Iterable[tuple[str, str]]):
        self.errors: tuple[tuple[str, str], ...] = tuple((str(field), str(message)) for field, message in errors)
        text = "; ".join(f"{field}: {message}" if field else message for field, message in self.errors)
        super().__init__(f"invalid job spec: {text}")

    @classmethod
    def from_pydantic(cls, error) -> InvalidSpec:
        """Convert a `pydantic.ValidationError` into field paths and messages."""
        pairs = []
        for item in error.errors(include_url=False):
            field = ".".join(str(part) for part in spec_field_path(item["loc"], item))
            pairs.append((field, item["msg"]))
        return cls(pairs)


def spec_field_path(loc: Iterable, item) -> list:
    """The path of the spec's field a pydantic error `item` (of a JobSpec) is about, from its `loc`
    inside the spec: a tagged union's member tag left out, the tag named where it is the error,
    and the key of an error about one key of a mapping (or of a check of the whole spec) appended."""
    loc = list(loc)
    if loc and loc[0] in _TAGGED_UNIONS:
        if item["type"].startswith("union_tag_"):  # the tag itself is missing or unknown
            loc.append(_TAGGED_UNIONS[loc[0]])
        elif len(loc) > 1:  # pydantic puts the chosen member's tag in the path: not a field
            del loc[1]
    if "key" in (item.get("ctx") or {}):  # an error about one key of a mapping field (dotted: nested)
        loc += str(item["ctx"]["key"]).split(".")
    return loc


class JobNotFound(WorkersError, LookupError):
    """No job with this id is in the store."""

    def __init__(self, job_id: int):
        self.job_id = job_id
        super().__init__(f"no job with id {job_id!r} in the store")


class JobNotFinished(WorkersError, ValueError):
    """The job is queued or running: only a finished job can be deleted (cancel it first)."""

    def __init__(self, job):
        self.job = job
        super().__init__(f"job {job.id} is {job.status}: only a finished job can be deleted; cancel it first")


class JobFinished(WorkersError, ValueError):
    """The job has finished (succeeded, failed or cancelled): there is nothing to cancel."""

    def __init__(self, job):
        self.job = job
        super().__init__(f"job {job.id} has finished ({job.status}): nothing to cancel")


class IdempotencyConflict(WorkersError, ValueError):
    """This idempotency key was used before with another spec."""

    def __init__(self, key: str, job_id: int):
        self.key, self.job_id = key, job_id
        super().__init__(f"the idempotency key {key!r} was used for job {job_id} with another spec")


class StoreError(WorkersError, RuntimeError):
    """The job store failed; the message says what it was doing."""


class StoreUnavailable(StoreError):
    """The job store cannot take the request now (connection refused or dropped, server restart,
    locked past the busy timeout, disk full, read-only): the same request may succeed later."""


class SchemaOutdated(StoreError):
    """The job store's schema is missing or older than this code: run `hexarot-tune db upgrade`."""


class LeaseLost(WorkersError, RuntimeError):
    """This worker no longer holds the job's lease (it expired and another worker may run the job).

    Its message begins with the job and the claim, "job N: attempt A …", so a log line quotes it whole.
    """


class IncompatibleCheckpoint(WorkersError, RuntimeError):
    """The job's checkpoint was written by other software versions and cannot be resumed bit for bit."""


class JobNotPareto(WorkersError, ValueError):
    """The job's objective is not `pareto`: it has no front (its result is one best individual)."""

    def __init__(self, job_id: int, kind: str):
        self.job_id, self.kind = job_id, kind
        super().__init__(f"job {job_id} has a {kind} objective: only a pareto job has a front")
