"""How many simulation threads each worker process runs: the host's cores shared among the pool's processes.

The compiled engine runs a call's lanes on numba's threads (GNU OpenMP here), all the host's cores
by default. A pool of as many worker processes as cores, or more, then runs more threads than there
are cores, and each thread that waits for its team at the end of a parallel loop spins on a core
another process needs: four workers on two cores spent about a fifth of their CPU time so on
tiny jobs (`benchmarks/queue_drain.py`). So each process gets its share, `cores // concurrency`
and at least one, unless `HEXAROT_WORKER_THREADS` says otherwise. A job's numbers do not depend
on it: the engine's lanes are independent, each the same bits on any number of threads
(`sim.engines.compiled`).

Pure Python: the pool's parent decides, and each worker process applies it before its kernel loads
(`worker_process`).
"""

from __future__ import annotations

import os

__all__ = ["host_cores", "kernel_threads"]


def host_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one), at least 1."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def kernel_threads(setting: int, concurrency: int, cores: int | None = None) -> int:
    """Simulation threads per worker process: `setting` (`HEXAROT_WORKER_THREADS`) when it is not 0,
    else the `cores` (default: `host_cores()`) shared among `concurrency` processes, at least one each."""
    if setting > 0:
        return setting
    cores = host_cores() if cores is None else cores
    return max(1, cores // max(1, concurrency))
