"""Submit to result through the service against the same job in-process. Asserts nothing.

Workload: the default tuning job (model_based on the 2 s spiral, population 100, 20 generations,
seed 1, the compiled engine). Through the service: `hexarot-tune serve` and one `hexarot-tune
worker`, both started here on a fresh SQLite store (or `--database-url`) and warmed by a small
job first; each run is `hexarot-tune submit --wait` as a user types it, timed from its start to
its exit. In-process: the same job submitted to a fresh store of the same backend and run by a
`Worker` in this process (as `benchmarks/tuning.py` runs it), timed from the claim to the end of
`run_claim`. The two are interleaved, run by run, so that a load on the machine weighs on both.

Prints both medians, their difference (the target: under 0.5 s) and where the service's extra
time goes: starting the CLI, the wait from submission to the worker's claim, the run on the
worker, and the rest (the result reaching the CLI and its exit).

Run: `python benchmarks/service.py` from the repository root (about a minute).
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import httpx  # noqa: E402

import workers  # noqa: E402
from workers import migrate  # noqa: E402
from workers.settings import Settings  # noqa: E402
from workers.store import Store  # noqa: E402
from workers.worker import Worker  # noqa: E402

TARGET = 0.5
SPEC = {"ga": {"seed": 1}}
CLI = [sys.executable, "-m", "app.cli"]


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _wait_healthy(url: str, server: subprocess.Popen, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if server.poll() is not None:
            raise SystemExit(f"the service exited with status {server.returncode}")
        try:
            if httpx.get(f"{url}/healthz", timeout=2.0).status_code == 200:
                return
        except httpx.TransportError:
            pass
        time.sleep(0.1)
    raise SystemExit(f"the service at {url} did not become healthy in {timeout:g} s")


def _submit_wait(url: str, env: dict, *args: str) -> float:
    """[s] wall time of `hexarot-tune submit --wait` (the default job unless `args` say otherwise)."""
    start = time.perf_counter()
    done = subprocess.run(
        [*CLI, "submit", "--wait", "--quiet", "--url", url, *args], cwd=REPO, env=env, capture_output=True, text=True
    )
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"submit --wait failed: {done.stderr.strip()}")
    return wall


def _seconds(later: datetime, earlier: datetime) -> float:
    return (later - earlier).total_seconds()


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
        port = _free_port()
        url = f"http://127.0.0.1:{port}"
        env = {**os.environ, "HEXAROT_DATABASE_URL": service_url, "HEXAROT_PORT": str(port)}
        env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        log = open(Path(tmp) / "service.log", "wb")  # noqa: SIM115 - closed below
        server = subprocess.Popen([*CLI, "serve"], cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT)
        worker = subprocess.Popen([*CLI, "worker"], cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT)
        try:
            _wait_healthy(url, server)
            # compile (or load) the kernel in the worker and here, outside the timing
            _submit_wait(url, env, "--population", "4", "--generations", "1")
            in_process(f"sqlite:///{Path(tmp) / 'warm.db'}")
            status = [*CLI, "status", "1", "--url", url]
            startup = statistics.median(
                _timed(lambda: subprocess.run(status, cwd=REPO, env=env, capture_output=True)) for _ in range(3)
            )
            store = Store(service_url)
            local, remote, queued, running = [], [], [], []
            for i in range(args.repeat):
                local_url = args.database_url if args.database_url else f"sqlite:///{Path(tmp) / f'local-{i}.db'}"
                local.append(in_process(local_url))
                remote.append(_submit_wait(url, env))
                job = workers.list_jobs(limit=1, store=store)[0][0]
                queued.append(_seconds(job.started_at, job.created_at))
                running.append(_seconds(job.finished_at, job.started_at))
            store.dispose()
        finally:
            for process in (worker, server):
                process.send_signal(signal.SIGTERM)
            for process in (worker, server):
                process.wait(timeout=60)
            log.close()

    backend = service_url.split(":", 1)[0]
    differences = [r - t for r, t in zip(remote, local, strict=True)]
    rest = [r - q - w for r, q, w in zip(remote, queued, running, strict=True)]
    print(f"default job (population 100, 20 generations, compiled), store {backend}, {args.repeat} runs each")
    print(f"  in-process, claim to end               {statistics.median(local):6.3f} s  ({_list(local)})")
    print(f"  submit --wait through the service      {statistics.median(remote):6.3f} s  ({_list(remote)})")
    print(f"  difference, run by run                 {statistics.median(differences):6.3f} s  ({_list(differences)})")
    print(f"    target: under {TARGET:g} s")
    print("  the service's run, medians:")
    print(f"    submitted -> claimed                 {statistics.median(queued):6.3f} s")
    print(f"    claimed -> finished (the worker)     {statistics.median(running):6.3f} s")
    print(f"    the rest: the CLI, HTTP, the stream  {statistics.median(rest):6.3f} s")
    print(f"      of it, `hexarot-tune status` alone {startup:6.3f} s (start, one request, exit)")


def _list(values) -> str:
    return ", ".join(f"{value:.3f}" for value in values)


def _timed(call) -> float:
    start = time.perf_counter()
    call()
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
