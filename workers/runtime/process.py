"""The `hexarot-tune worker` process: migrations, signals, and N worker processes.

SIGTERM or SIGINT asks every worker to stop: each finishes its current generation, writes it,
releases its job back to the queue (another worker resumes it from that generation) and exits
with status 0. Each worker process compiles the simulation kernel, or loads it from its cache
(`sim.engines.warm`), before it claims a job, and logs which. With `concurrency` > 1 the parent
starts that many worker processes (spawned, so none inherits the parent's database connections)
and forwards the signal to them. The processes run at a lower scheduling priority
(`HEXAROT_WORKER_NICE`, default 10), so that a service on the same host keeps answering while they
simulate. Each worker's store is `Store.for_worker`: on
PostgreSQL its sessions are bounded by the lease; the migrations run in a plain session first.
"""

from __future__ import annotations

import logging
import multiprocessing
import multiprocessing.connection
import os
import signal
import sys
import threading

from ..settings import Settings, get_settings
from ..store.database import Store
from ..store.migrate import upgrade
from .worker import Worker

__all__ = ["run_pool"]

log = logging.getLogger(__name__)


def _configure_logging(level: str) -> None:
    logging.basicConfig(
        level=level.upper(),
        stream=sys.stderr,
        format="%(asctime)s %(levelname)s %(processName)s %(name)s: %(message)s",
    )
    logging.getLogger("alembic").setLevel(logging.WARNING)  # its plugin chatter at every start


def _stop_on_signals(stop: threading.Event) -> None:
    def handler(signum, _frame):
        log.info("received %s: finishing the current generation, then stopping", signal.Signals(signum).name)
        stop.set()

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)


def _load_kernel() -> None:
    """Compile the simulation kernel, or load it from its cache, before the first claim: a job
    claimed by a worker that then compiles would show "running" for a minute with nothing done."""
    from sim.engines import warm  # numba: loaded by a worker process, not by whoever imports this module

    cached, path = warm.cached_build_exists()
    if not cached:
        log.info("compiling the simulation kernel (once: about a minute) into %s", path)
    log.info("%s", warm.describe(warm.load_kernel()))


def _work(*, once: bool, settings: Settings) -> int:
    stop = threading.Event()
    _stop_on_signals(stop)
    _load_kernel()
    store = Store.for_worker(settings)
    try:
        held = Worker(store, settings=settings, stop=stop).run(once=once)
    finally:
        store.dispose()
    log.info("worker stopped after %d job(s)", held)
    return 0


def _child(once: bool) -> None:
    settings = get_settings()  # the child reads the same environment as the parent
    _configure_logging(settings.log_level)
    sys.exit(_work(once=once, settings=settings))


def _lower_priority(nice: int) -> None:
    # simulating is batch work: a service (or a shell) on the same cores should not wait behind it.
    # Children inherit the niceness, so the pool's processes all run at it
    if nice > 0 and hasattr(os, "nice"):
        os.nice(nice)
        log.info("running at niceness %d (HEXAROT_WORKER_NICE)", os.nice(0))


def run_pool(*, concurrency: int = 1, once: bool = False, settings: Settings | None = None) -> int:
    """Apply the migrations, then run `concurrency` workers until stopped; returns the exit status.

    With `once`, each worker runs jobs until none is ready to claim, then exits.
    """
    settings = settings or get_settings()
    _configure_logging(settings.log_level)
    _lower_priority(settings.worker_nice)
    store = Store.from_settings(settings)
    upgrade(store)
    log.info("job store %s is at the current schema", store.display_url)
    store.dispose()
    if concurrency == 1:
        return _work(once=once, settings=settings)

    stop = threading.Event()
    _stop_on_signals(stop)
    context = multiprocessing.get_context("spawn")
    children = [context.Process(target=_child, args=(once,), name=f"worker-{i + 1}") for i in range(concurrency)]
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
