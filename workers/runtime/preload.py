"""What every worker process needs, loaded once in the pool's fork server before it forks them.

`hexarot-tune worker --concurrency N` forks its N processes from a fork server that imported this
module (`process`): the worker process's body and with it the worker, the tuner and the store;
the PostgreSQL driver and SQLAlchemy's dialect for it, which each worker's store would otherwise
import when it is made (about 0.15 s of CPU each); the modules of the optimisers (`LIGHT`);
numba's typing and target contexts (`sim.engines.warm.prepare_loader`); and what a job imports on
its first generation (pymoo's and scipy's modules loaded on first use), by running one generation
of a tiny job on the numpy engine. Each forked process then loads only the kernel, in a few
hundredths of a second of CPU, where a spawned one imported all of this anew (about 1.5 s of CPU
each, which four processes on two cores paid before their first claim).

CMA-ES's module is not among them: its library imports scipy.stats, about 1.5 s of CPU, as much as
all the rest of the optimisers and the tuner together, which every start of a pool would pay
whatever its jobs. A worker process imports it at its first CMA-ES job, once; the job's numbers are
the same either way.

The kernel itself is not loaded here: its parallel loop runs on GNU OpenMP, whose threads, started
when the kernel loads, do not survive a fork. Nothing here opens a connection to the store.
"""

from __future__ import annotations

import psycopg  # noqa: F401 - imported for the forked processes' stores
import sqlalchemy.dialects.postgresql.psycopg  # noqa: F401 - the same

from sim.engines import warm

from ..spec.algorithms import REGISTRY
from ..tuning.optimisers.registry import module_of
from ..tuning.tuner import Tuner
from ..tuning.validation import validate_spec
from . import worker_process  # noqa: F401 - imported for its imports: the forked processes run it

__all__ = ["FIRST_GENERATION", "LIGHT"]

LIGHT = tuple(name for name in REGISTRY if name != "cmaes")
"""The optimisers whose modules the fork server imports: all but CMA-ES (module docstring)."""

FIRST_GENERATION = {
    "scenario": {"engine": "numpy", "duration": 0.002},
    "ga": {"population": 4, "generations": 1, "seed": 1},
}
"""The job whose one generation the fork server runs: two individuals, two samples, on the numpy
engine (the compiled one would start OpenMP's threads)."""


def _load() -> None:
    for name in LIGHT:
        module_of(name)
    warm.prepare_loader()
    Tuner(validate_spec(FIRST_GENERATION)).step()


_load()
