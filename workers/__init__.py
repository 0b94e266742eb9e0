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

Names are imported on first use, from the one table below, so `import workers.settings` and the
CLI's `import workers.states` stay light (no numpy, pymoo, SQLAlchemy or sim).
"""

import importlib

# Each public name and the module that holds it, in the order of `__all__`.
_HOMES = {
    # the library API
    "submit": "api",
    "submit_once": "api",
    "get": "api",
    "list_jobs": "api",
    "history": "api",
    "cancel": "api",
    "delete": "api",
    "list_workers": "api",
    # specs
    "JobSpec": "spec",
    "ScenarioSpec": "spec",
    "GASpec": "spec",
    "validate_spec": "validation",
    "spec_hash": "spec",
    "default_bounds": "spec",
    # records
    "Job": "records",
    "JobStatus": "states",
    "HistoryRow": "records",
    "TuningResult": "records",
    "WorkerSeen": "records",
    # the engine and the store
    "Tuner": "tuning",
    "run": "tuning",
    "Store": "store",
    "get_store": "store",
    "upgrade": "migrate",
    "Worker": "worker",
    "Settings": "settings",
    "get_settings": "settings",
    # errors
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

__all__ = list(_HOMES)


def __getattr__(name: str):
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'workers' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
