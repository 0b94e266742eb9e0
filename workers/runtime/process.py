"""The `hexarot-tune worker` process: migrations, signals, and N worker processes.

SIGTERM or SIGINT asks every worker to stop: each finishes its current generation, writes it,
releases its job back to the queue (another worker resumes it from that generation) and exits
with status 0. Each worker process compiles the simulation kernel, or loads it from its cache
(`sim.engines.warm`), before it claims a job, and logs which (`worker_process`). With
`concurrency` > 1 the parent starts that many worker processes and forwards the signal to them.
They are forked from a fork server, a fresh interpreter (so none inherits the parent's database
connections) that has imported what each of them needs once (`preload`), while the parent applied
the migrations; where there is no fork server (Windows), they are spawned and each imports it all.
The processes run at a lower scheduling priority (`HEXAROT_WORKER_NICE`, default 10), so that a
service on the same host keeps answering while they simulate, and each simulates on its share of
the host's cores (`threads`: one thread each when there are as many processes as cores or more;
`HEXAROT_WORKER_THREADS`). Each worker's store is
`Store.for_worker`: on PostgreSQL its sessions are bounded by the lease; the migrations run in a
plain session first.
"""

from __future__ import annotations

import logging
import multiprocessing
import multiprocessing.connection
import multiprocessing.context
import multiprocessing.forkserver
import os
import threading

from ..settings import Settings, get_settings
from ..store.database import Store
from ..store.migrate import upgrade
from .startup import configure_logging, stop_on_signals
from .threads import kernel_threads

__all__ = ["run_pool"]

log = logging.getLogger(__name__)

PRELOAD = f"{__package__}.preload"
"""The module the fork server imports before it forks the worker processes."""


def _lower_priority(nice: int) -> None:
    # simulating is batch work: a service (or a shell) on the same cores should not wait behind it.
    # Children inherit the niceness, so the pool's processes all run at it
    if nice > 0 and hasattr(os, "nice"):
        os.nice(nice)
        log.info("running at niceness %d (HEXAROT_WORKER_NICE)", os.nice(0))


def _pool_context() -> multiprocessing.context.BaseContext:
    """The fork server, started now with `PRELOAD` (it loads while the caller goes on), or spawn where there is none."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload([PRELOAD])
    multiprocessing.forkserver.ensure_running()
    return context


def _worker_process():
    # imported on first use, for start-up speed: a pool's parent runs none of the worker's code (the
    # tuner, pymoo, numba), which its fork server loads meanwhile
    from . import worker_process

    return worker_process


def _child(once: bool, threads: int) -> None:
    """The target of a pool's process (the worker process's body, imported already by the fork server)."""
    _worker_process().child(once, threads)


def run_pool(*, concurrency: int = 1, once: bool = False, settings: Settings | None = None) -> int:
    """Apply the migrations, then run `concurrency` workers until stopped; returns the exit status.

    With `once`, each worker runs jobs until none is ready to claim, then exits.
    """
    settings = settings or get_settings()
    configure_logging(settings.log_level)
    _lower_priority(settings.worker_nice)
    context = _pool_context() if concurrency > 1 else None
    store = Store.from_settings(settings)
    upgrade(store)
    log.info("job store %s is at the current schema", store.display_url)
    store.dispose()
    threads = kernel_threads(settings.worker_threads, concurrency)
    if context is None:
        return _worker_process().work(once=once, settings=settings, threads=threads)

    stop = threading.Event()
    stop_on_signals(stop)
    children = [
        context.Process(target=_child, args=(once, threads), name=f"worker-{i + 1}") for i in range(concurrency)
    ]
    for child in children:
        child.start()
    forwarded = False
    while any(child.exitcode is None for child in children):
        if stop.is_set() and not forwarded:
            for child in children:
                if child.exitcode is None:
                    child.terminate()  # SIGTERM: the child finishes its generation and releases its job
            forwarded = True
        multiprocessing.connection.wait([c.sentinel for c in children if c.exitcode is None], timeout=0.2)
    for child in children:
        child.join()
    failed = [child.name for child in children if child.exitcode != 0]
    if failed:
        log.error("worker processes %s exited with errors", ", ".join(failed))
    return 1 if failed else 0
