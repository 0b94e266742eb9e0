"""The default tuning job in-process, through the store: where the wall time goes. Asserts nothing.

Workload: the default job (model_based on the 2 s spiral, σ = 1e-3 rad, population 100,
20 generations, seed 1) submitted to a fresh SQLite store (or `--database-url`) and run by an
in-process worker, exactly as `hexarot-tune worker` runs it. Prints the wall time of the job,
the time inside `sim.evaluate`, and the overhead outside it (the GA, the history rows, the
checkpoints and the store writes), with the target: overhead under 5 % of the wall time.

The engine is the spec's default, `compiled`, or `--engine numpy`; the compiled kernel is
compiled (or loaded from the numba cache) before timing. Heartbeats are disabled by a long
lease so that they do not compete with the measured writes.

Run: `python benchmarks/tuning.py` from the repository root (a few seconds with the compiled
engine, about two and a half minutes with numpy).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import sim  # noqa: E402
import workers  # noqa: E402
from workers import migrate  # noqa: E402
from workers import problem as problem_module  # noqa: E402
from workers.settings import Settings  # noqa: E402
from workers.store import Store  # noqa: E402
from workers.tuning import Tuner  # noqa: E402
from workers.worker import Worker  # noqa: E402

TARGET = 0.05


class _Clock:
    """Seconds spent inside sim.evaluate, inside the GA's steps, and in the main thread's store writes."""

    def __init__(self):
        self.evaluate = 0.0
        self.steps = 0.0
        self.writes = 0.0


class _TimedStore(Store):
    def __init__(self, url: str, clock: _Clock):
        super().__init__(url)
        self.clock = clock

    @contextlib.contextmanager
    def write(self):
        start = time.perf_counter()
        with super().write() as session:
            yield session
        if threading.current_thread() is threading.main_thread():
            self.clock.writes += time.perf_counter() - start


@contextlib.contextmanager
def _timing(clock: _Clock):
    """Time sim.evaluate (as the GA's problem calls it) and Tuner.step, then put them back."""
    evaluate, step = sim.evaluate, Tuner.step

    def timed_evaluate(*args, **kwargs):
        start = time.perf_counter()
        try:
            return evaluate(*args, **kwargs)
        finally:
            clock.evaluate += time.perf_counter() - start

    def timed_step(self):
        start = time.perf_counter()
        try:
            return step(self)
        finally:
            clock.steps += time.perf_counter() - start

    problem_module.sim.evaluate, Tuner.step = timed_evaluate, timed_step
    try:
        yield
    finally:
        problem_module.sim.evaluate, Tuner.step = evaluate, step


def run_once(url: str, spec: dict) -> tuple[float, _Clock, workers.Job]:
    clock = _Clock()
    store = _TimedStore(url, clock)
    migrate.upgrade(store)
    job_id = workers.submit(spec, store=store)
    settings = Settings(database_url=url, lease_seconds=3600, heartbeat_seconds=1800)
    worker = Worker(store, settings=settings)
    claim = worker.claim()
    clock.writes = 0.0  # the submission and the claim are not part of the job's run
    with _timing(clock):
        start = time.perf_counter()
        worker.run_claim(claim)
        wall = time.perf_counter() - start
    job = workers.get(job_id, store=store)
    store.dispose()
    return wall, clock, job


def _line(label: str, seconds: float, wall: float) -> str:
    return f"  {label:<40} {seconds:7.3f} s {seconds / wall:7.1%}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engine", choices=sim.ENGINES, default="compiled")
    parser.add_argument("--database-url", help="store to use (default: a fresh SQLite file); it is migrated")
    parser.add_argument("--repeat", type=int, default=3, help="runs; the median run is reported")
    args = parser.parse_args()

    spec = {"scenario": {"engine": args.engine}, "ga": {"seed": 1}}
    checked = workers.validate_spec(spec)
    # compile (or load from the numba cache) and build the trajectory caches outside the timing
    workers.run(checked.model_copy(update={"ga": checked.ga.model_copy(update={"population": 4, "generations": 1})}))

    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            url = args.database_url or f"sqlite:///{Path(tmp) / f'bench-{i}.db'}"
            runs.append(run_once(url, spec))
    runs.sort(key=lambda run: run[0])
    wall, clock, job = runs[len(runs) // 2]
    overhead = wall - clock.evaluate
    ga = clock.steps - clock.evaluate
    backend = "sqlite" if args.database_url is None else args.database_url.split(":", 1)[0]
    result = job.result
    print(
        f"default job: {checked.controller} on the {checked.scenario.trajectory}, population {checked.ga.population}, "
        f"{checked.ga.generations} generations, engine {args.engine}, store {backend}"
    )
    print(f"job {job.status}: best cost {result.cost:.6g}, e_ms {result.e_ms:.4g} deg², at bound {result.at_bound}")
    print(f"{args.repeat} runs, wall times {', '.join(f'{run[0]:.3f}' for run in runs)} s; the median run:")
    print(_line("wall time", wall, wall))
    print(_line("inside sim.evaluate", clock.evaluate, wall))
    print(_line(f"overhead (GA + store), target < {TARGET:.0%}", overhead, wall))
    print(_line("  the GA: pymoo ask/tell, history rows", ga, wall))
    print(_line("  store writes, with the checkpoints", clock.writes, wall))
    print(_line("  the rest (checkpoint load, result)", overhead - ga - clock.writes, wall))
    print(f"  overhead per generation: {overhead / checked.ga.generations * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
