"""The queue's cost per job without the simulation: the store's part of a tiny job alone. Asserts nothing.

In one process of each checkout, the same tiny jobs as `benchmarks/queue_drain.py`'s are claimed and
ended one after the other as a worker does (`Worker.claim`, its heartbeat and generation writer,
`GenerationWriter.finish_job`), each job's one generation, result and checkpoint those of one tiny
job run before the clock starts, so that no simulation is counted. It prints that process's CPU
time per job (`time.process_time`, which a busy machine blurs less than the wall time) and its wall
time per job, every job checked to have run exactly once.

Run: `python benchmarks/queue_drain.py --store-only [--store sqlite|postgres] [--jobs 200] [--repeat 3]
[--baseline DIR]` from the repository root.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import tempfile
from pathlib import Path

from queue_drain import TINY, _check_exactly_once, _environment, fresh_store

# the store's part of a tiny job alone (`--store-only`), run by the checkout's interpreter; prints
# "<cpu s> <wall s> <jobs>" of the claims and ends (the names are those of every version this compares)
_STORE_ONLY = """
import json, logging, os, sys, time
import workers
from workers.runtime.outcome import result_warnings
from workers.runtime.worker import Heartbeat, Worker
from workers.runtime.writer import GenerationWriter
from workers.settings import get_settings
from workers.store.database import Store
from workers.tuning.tuner import Tuner, provenance
logging.basicConfig(level=logging.INFO, filename=os.devnull)  # the claim's log line is paid for, as in a worker
url, spec, jobs = sys.argv[1], json.loads(sys.argv[2]), int(sys.argv[3])
store = Store(url)
workers.upgrade(store)
for seed in range(1, jobs + 1):
    workers.submit({**spec, "ga": {**spec["ga"], "seed": seed}}, store=store)
store.dispose()
tuner = Tuner(workers.validate_spec({**spec, "ga": {**spec["ga"], "seed": 1}}))
row = tuner.step()
result = tuner.result()
ending = dict(result=result, warnings=result_warnings(result, tuner.scenario), provenance=provenance(tuner.spec))
state, front = tuner.checkpoint(), tuner.front()
settings = get_settings()
store = Store.for_worker(settings)
worker = Worker(store, settings=settings)
log = logging.getLogger("workers.runtime.worker")
cpu, wall, done = time.process_time(), time.perf_counter(), 0
while (claim := worker.claim()) is not None:
    log.info("job %d: claimed (attempt %d) by %s", claim.job_id, claim.attempt, worker.name)
    lease = settings.lease_seconds
    heartbeat = Heartbeat(store, claim, lease_seconds=lease, period=settings.heartbeat_seconds, health=worker.health)
    writer = GenerationWriter(store, claim, lease_seconds=lease, health=worker.health, generations=1)
    with heartbeat, writer:
        writer.drain()
        writer.finish_job(row, state, front, **ending)
    done += 1
print(time.process_time() - cpu, time.perf_counter() - wall, done)
store.dispose()
"""


def store_only(checkout: Path, python: str, kind: str, jobs: int) -> dict:
    """One `--store-only` run of `checkout` on a fresh store of `kind`: its figures per job."""
    with (
        tempfile.TemporaryDirectory(prefix="queue-store-") as tmp,
        fresh_store(kind, Path(tmp), prefix="hexarot_store") as url,
    ):
        env = _environment(checkout, url)
        done = subprocess.run(
            [python, "-c", _STORE_ONLY, url, json.dumps(TINY), str(jobs)],
            cwd=checkout,
            env=env,
            check=True,
            capture_output=True,
            text=True,
        )
        cpu, wall, ended = done.stdout.split()
        faults = _check_exactly_once(url, jobs, None) if int(ended) == jobs else [f"{ended} of {jobs} jobs ended"]
    return {"cpu_ms": float(cpu) / jobs * 1000, "wall_ms": float(wall) / jobs * 1000, "faults": faults}


def store_only_runs(args, checkouts) -> None:
    print(
        f"store only: {args.jobs} tiny jobs claimed and ended in one process, {args.store}, "
        f"load average before: {os.getloadavg()[0]:.2f}"
    )
    print(f"{'checkout':10} {'cpu ms/job':>10} {'wall ms/job':>11}")
    cpus: dict[str, list[float]] = {label: [] for label, _, _ in checkouts}
    for _ in range(args.repeat):
        for label, checkout, python in checkouts:
            r = store_only(checkout, python, args.store, args.jobs)
            if r["faults"]:
                print(f"{label:10} NOT EXACTLY ONCE: " + "; ".join(r["faults"]), flush=True)
                continue
            print(f"{label:10} {r['cpu_ms']:10.3f} {r['wall_ms']:11.3f}", flush=True)
            cpus[label].append(r["cpu_ms"])
    for label, values in cpus.items():
        if values:
            spread = f"{min(values):.3f}–{max(values):.3f}"
            print(
                f"{label}: median {statistics.median(values):.3f} ms of CPU per job over {len(values)} runs ({spread})"
            )
