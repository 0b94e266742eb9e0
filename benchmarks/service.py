"""Submit to result through the service against the same job in-process. Asserts nothing.

Workload: the default tuning job (model_based on the 2 s spiral, population 100, 20 generations,
seed 1, the compiled engine). Through the service: `hexarot-tune serve` and one `hexarot-tune
worker`, both started here on a fresh SQLite store (or `--database-url`, which is migrated) and
warmed by a small job first; each run is `hexarot-tune submit --wait` as a user types it, timed
from its start to its exit. In-process: the same job submitted to a fresh SQLite store and run
by a `Worker` in this process (as `benchmarks/tuning.py` runs it), timed from the claim to the
end of `run_claim`. The two alternate, run by run, so that a load on the machine weighs on both.

Prints both medians and their difference run by run (the target: under 0.5 s), then where a
service run's time goes, from the CLI's clock and the job's timestamps (one clock, one host):
the CLI's start to the job's submission, the submission to the worker's claim, the worker's run,
and the job's end to the CLI's exit; "outside the worker's run" is the time the service adds
whatever the speed of the simulation, the part of the difference a loaded machine cannot blur.

Run: `python benchmarks/service.py` from the repository root (about a minute).
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


import workers  # noqa: E402
from benchmarks._serving import free_port, wait_healthy  # noqa: E402
from workers.runtime.worker import Worker  # noqa: E402
from workers.settings import Settings  # noqa: E402
from workers.store import migrate  # noqa: E402
from workers.store.database import Store  # noqa: E402

TARGET = 0.5
SPEC = {"ga": {"seed": 1}}
CLI = [sys.executable, "-m", "app.cli"]


def _submit_wait(url: str, env: dict, *args: str) -> tuple[float, float]:
    """`hexarot-tune submit --wait` (the default job unless `args` say otherwise): when it started
    and when it exited, [s] of the wall clock (the service's timestamps are of the same clock)."""
    start = time.time()
    done = subprocess.run(
        [*CLI, "submit", "--wait", "--quiet", "--url", url, *args], cwd=REPO, env=env, capture_output=True, text=True
    )
    end = time.time()
    if done.returncode != 0:
        raise SystemExit(f"submit --wait failed: {done.stderr.strip()}")
    return start, end


def in_process(url: str) -> float:
    """[s] wall time of the job run by a worker in this process, from its claim to its end."""
    store = Store(url)
    migrate.upgrade(store)
    workers.submit(SPEC, store=store)
    worker = Worker(store, settings=Settings(database_url=url, lease_seconds=3600, heartbeat_seconds=1800))
    claim = worker.claim()
    start = time.perf_counter()
    worker.run_claim(claim)
    wall = time.perf_counter() - start
    store.dispose()
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--database-url", help="the service's store (default: a fresh SQLite file); it is migrated")
    parser.add_argument("--repeat", type=int, default=5, help="runs of each; medians are reported")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        service_url = args.database_url or f"sqlite:///{Path(tmp) / 'service.db'}"
        port = free_port()
        url = f"http://127.0.0.1:{port}"
        env = {**os.environ, "HEXAROT_DATABASE_URL": service_url, "HEXAROT_PORT": str(port)}
        env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        log = open(Path(tmp) / "service.log", "wb")  # noqa: SIM115 - closed below
        server = subprocess.Popen([*CLI, "serve"], cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT)
        worker = subprocess.Popen([*CLI, "worker"], cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT)
        try:
            wait_healthy(url, server)
            # compile (or load) the kernel in the worker and here, outside the timing
            _submit_wait(url, env, "--population", "4", "--generations", "1")
            in_process(f"sqlite:///{Path(tmp) / 'warm.db'}")
            status = [*CLI, "status", "1", "--url", url]
            startup = statistics.median(
                _timed(lambda: subprocess.run(status, cwd=REPO, env=env, capture_output=True)) for _ in range(3)
            )
            store = Store(service_url)
            local, remote, phases = [], [], []
            for i in range(args.repeat):
                local.append(in_process(f"sqlite:///{Path(tmp) / f'local-{i}.db'}"))
                start, end = _submit_wait(url, env)
                job = workers.list_jobs(limit=1, store=store)[0][0]
                created, started, finished = (t.timestamp() for t in (job.created_at, job.started_at, job.finished_at))
                remote.append(end - start)
                phases.append((created - start, started - created, finished - started, end - finished))
            store.dispose()
        finally:
            for process in (worker, server):
                process.send_signal(signal.SIGTERM)
            for process in (worker, server):
                process.wait(timeout=60)
            log.close()

    backend = service_url.split(":", 1)[0]
    differences = [r - t for r, t in zip(remote, local, strict=True)]
    outside = [wall - phase[2] for wall, phase in zip(remote, phases, strict=True)]
    median = statistics.median
    print(f"default job (population 100, 20 generations, compiled), store {backend}, {args.repeat} runs each")
    print(f"  in-process, claim to end               {median(local):6.3f} s  ({_list(local)})")
    print(f"  submit --wait through the service      {median(remote):6.3f} s  ({_list(remote)})")
    print(f"  difference, run by run                 {median(differences):6.3f} s  ({_list(differences)})")
    print(f"    target: under {TARGET:g} s")
    print("  a service run, medians:")
    for k, label in enumerate(
        ["CLI start -> submitted", "submitted -> claimed", "claimed -> finished (worker)", "finished -> CLI exit"]
    ):
        print(f"    {label:<36} {median(phase[k] for phase in phases):6.3f} s")
    print(f"    outside the worker's run             {median(outside):6.3f} s  ({_list(outside)})")
    print(f"    `hexarot-tune status` alone          {startup:6.3f} s (start, one request, exit)")


def _list(values) -> str:
    return ", ".join(f"{value:.3f}" for value in values)


def _timed(call) -> float:
    start = time.perf_counter()
    call()
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
