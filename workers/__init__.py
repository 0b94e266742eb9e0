"""The GA tuning workers and the job store; knows nothing of HTTP.

Data flows one way: a spec (`JobSpec`, validated by `validate_spec`) → a stored job
(`workers.store`) → a claimed job (`workers.queue`) → generations (`workers.tuning`, one batched
`sim.evaluate` per generation) → history rows and a result, read back with `get` and `history`.

Library API (what the HTTP service calls): `submit(spec) -> job id`, `get(job_id)`,
`history(job_id)`, `cancel(job_id)`, and for the service `submit_once(spec, key=...)`,
`list_jobs(status=, limit=, offset=)`, `delete(job_id)`, `list_workers()`; each with a keyword-only
`store=` or `session=`. Workers:
`hexarot-tune worker` (`workers.process.serve`) or `Worker(store).run()` in-process.

Gains are per joint, in SI units (name -> six values, joints 1…6); bounds are log10 of the SI
gain. Errors are `WorkersError` subclasses, each also the built-in it refines.

Names are imported on first use, so `import workers.settings` stays light (no numpy, pymoo, sim).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__all__ = [
    # the library API
    "submit",
    "submit_once",
    "get",
    "list_jobs",
    "history",
    "cancel",
    "delete",
    "list_workers",
    # specs
    "JobSpec",
    "ScenarioSpec",
    "GASpec",
    "validate_spec",
    "spec_hash",
    "default_bounds",
    # records
    "Job",
    "JobStatus",
    "HistoryRow",
    "TuningResult",
    "WorkerSeen",
    # the engine and the store
    "Tuner",
    "run",
    "Store",
    "get_store",
    "upgrade",
    "Worker",
    "Settings",
    "get_settings",
    # errors
    "WorkersError",
    "InvalidSpec",
    "JobNotFound",
    "JobNotFinished",
    "JobFinished",
    "IdempotencyConflict",
    "StoreError",
    "SchemaOutdated",
    "LeaseLost",
    "IncompatibleCheckpoint",
]

_HOMES = {
    "submit": "api",
    "get": "api",
    "history": "api",
    "cancel": "api",
    "submit_once": "api",
    "list_jobs": "api",
    "delete": "api",
    "list_workers": "api",
    "JobSpec": "spec",
    "ScenarioSpec": "spec",
    "GASpec": "spec",
    "spec_hash": "spec",
    "default_bounds": "spec",
    "validate_spec": "validation",
    "Job": "records",
    "JobStatus": "states",
    "HistoryRow": "records",
    "TuningResult": "records",
    "WorkerSeen": "records",
    "Tuner": "tuning",
    "run": "tuning",
    "Store": "store",
    "get_store": "store",
    "upgrade": "migrate",
    "Worker": "worker",
    "Settings": "settings",
    "get_settings": "settings",
    "WorkersError": "errors",
    "InvalidSpec": "errors",
    "JobNotFound": "errors",
    "JobNotFinished": "errors",
    "JobFinished": "errors",
    "IdempotencyConflict": "errors",
    "StoreError": "errors",
    "SchemaOutdated": "errors",
    "LeaseLost": "errors",
    "IncompatibleCheckpoint": "errors",
}


def __getattr__(name: str):
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'workers' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:
    from .api import cancel, delete, get, history, list_jobs, list_workers, submit, submit_once
    from .errors import (
        IdempotencyConflict,
        IncompatibleCheckpoint,
        InvalidSpec,
        JobFinished,
        JobNotFinished,
        JobNotFound,
        LeaseLost,
        SchemaOutdated,
        StoreError,
        WorkersError,
    )
    from .migrate import upgrade
    from .records import HistoryRow, Job, TuningResult, WorkerSeen
    from .settings import Settings, get_settings
    from .spec import GASpec, JobSpec, ScenarioSpec, default_bounds, spec_hash
    from .states import JobStatus
    from .store import Store, get_store
    from .tuning import Tuner, run
    from .validation import validate_spec
    from .worker import Worker
