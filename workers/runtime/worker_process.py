"""One worker process's body: load the kernel, then run a `Worker` until it is stopped.

`process.run_pool` runs it in its own process (`concurrency` 1) or in each process it forks
(`child`). SIGTERM or SIGINT asks the worker to stop: it finishes its current generation, writes
it, releases its job back to the queue and returns. The kernel is compiled, or loaded from its
cache (`sim.engines.warm`), before the first claim, and the log says which; before that, the
process takes its number of simulation threads (`threads.kernel_threads`). The worker's store is
`Store.for_worker`: on PostgreSQL its sessions are bounded by the lease.
"""

from __future__ import annotations

import logging
import sys
import threading

import numba

from sim.engines import warm

from ..settings import Settings, get_settings
from ..store.database import Store
from .startup import configure_logging, stop_on_signals
from .worker import Worker

__all__ = ["work", "child", "use_threads"]

log = logging.getLogger(__name__)


def use_threads(threads: int) -> int:
    """Run the compiled engine on `threads` threads in this process (at most numba's
    `NUMBA_NUM_THREADS`), before the kernel first runs: numba's count is the calling thread's, and
    the worker simulates on the main thread. Returns the count taken."""
    taken = min(threads, numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(taken)
    log.info("simulating on %d thread(s) (HEXAROT_WORKER_THREADS)", taken)
    return taken


def _load_kernel() -> None:
    """Compile the simulation kernel, or load it from its cache, before the first claim: a job
    claimed by a worker that then compiles would show "running" for a minute with nothing done."""
    cached, path = warm.cached_build_exists()
    if not cached:
        log.info("compiling the simulation kernel (once: about a minute) into %s", path)
    log.info("%s", warm.describe(warm.load_kernel()))


def work(*, once: bool, settings: Settings, threads: int) -> int:
    """Load the kernel and run a worker until stopped (with `once`, until no job is ready), simulating
    on `threads` threads; the exit status."""
    stop = threading.Event()
    stop_on_signals(stop)
    use_threads(threads)
    _load_kernel()
    store = Store.for_worker(settings)
    try:
        held = Worker(store, settings=settings, stop=stop).run(once=once)
    finally:
        store.dispose()
    log.info("worker stopped after %d job(s)", held)
    return 0


def child(once: bool, threads: int) -> None:
    """The body of a process of the pool: `work`, with the settings of the environment it inherited
    and the `threads` the parent gave it (`threads.kernel_threads`)."""
    settings = get_settings()  # the child reads the same environment as the parent
    configure_logging(settings.log_level)
    sys.exit(work(once=once, settings=settings, threads=threads))
