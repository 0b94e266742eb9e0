"""The queue's cost per job: 200 tiny jobs drained by four worker processes from one store. Asserts nothing.

Workload: a fresh store (SQLite in a temporary folder, or a throwaway PostgreSQL database created on
the server of HEXAROT_TEST_POSTGRES_URL, default `postgresql+psycopg://postgres@127.0.0.1:5432/test`,
and dropped at the end), migrated and filled with `--jobs` tiny jobs (population 4, one generation,
the first 0.05 s of the default spiral, a seed each) before the clock starts. Then
`hexarot-tune worker --concurrency 4` starts, as the product starts it (the pool applies the
migrations, spawns its processes, each loads the kernel from the numba cache and claims), and the
clock runs from its start to the last job's `finished_at`: worker start-up included.

Every job must have run exactly once: succeeded, claimed once (`attempts` = 1, no release), one
generation row (generation 1, attempt 1), and one "claimed" line in the workers' logs. A run that
breaks this is reported as such, not timed.

`--baseline DIR` runs another checkout (a `git worktree` of an older commit) the same way,
alternately with this one (its own sources first on the path of this interpreter, or `--baseline-python`),
`--repeat` times each, so that a busy machine blurs both alike. Each run prints its wall time,
jobs/s, when the workers were ready (start-up), the workers' CPU time per job (which load on
the machine blurs less than the wall time), and how busy the machine was meanwhile (the CPU time
of everything else, in cores).

`--store-only` measures the store's part alone (`benchmarks/queue_store.py`).

Run: `python benchmarks/queue_drain.py [--store sqlite|postgres] [--jobs 200] [--workers 4]
[--repeat 3] [--baseline DIR] [--store-only]` from the repository root (about ten seconds a run).
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from sqlalchemy import create_engine, text  # noqa: E402

from benchmarks._serving import fresh_store  # noqa: E402

TINY = {"scenario": {"duration": 0.05}, "ga": {"population": 4, "generations": 1}}

# run by the checkout's interpreter, so that the jobs are that version's (`workers.submit` and
# `workers.upgrade(store)` are public names of every version this compares)
_FILL = """
import json, sys
import workers
store = workers.Store(sys.argv[1])
workers.upgrade(store)
spec, jobs = json.loads(sys.argv[2]), int(sys.argv[3])
for seed in range(1, jobs + 1):
    workers.submit({**spec, "ga": {**spec["ga"], "seed": seed}}, store=store)
store.dispose()
"""

_STAMP = re.compile(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3}) ")
_READY = re.compile(r"worker \S+ ready: claiming jobs")
_CLAIMED = re.compile(r"job (\d+): claimed \(attempt (\d+)\)")


def _environment(checkout: Path, url: str) -> dict:
    env = {**os.environ, "HEXAROT_DATABASE_URL": url, "HEXAROT_LOG_LEVEL": "INFO"}
    # the checkout's own packages first: an editable install of another checkout stays behind them
    env["PYTHONPATH"] = os.pathsep.join([str(checkout), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


def _busy_jiffies() -> tuple[int, int]:
    """(busy, total) CPU jiffies of the whole machine so far (Linux: /proc/stat)."""
    fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    idle = fields[3] + fields[4]  # idle and iowait
    return sum(fields) - idle, sum(fields)


def _processes() -> dict[int, tuple[str, int, float]]:
    """pid -> (name, parent pid, [s] user + system CPU time so far with that of the children it
    reaped) of every process (Linux: /proc)."""
    ticks = os.sysconf("SC_CLK_TCK")
    out = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:  # gone meanwhile
            continue
        name, fields = stat[stat.index("(") + 1 : stat.rindex(")")], stat.rsplit(")", 1)[1].split()
        out[int(entry.name)] = (name, int(fields[1]), sum(int(v) for v in fields[11:15]) / ticks)
    return out


def _postgres_cpu() -> float:
    """[s] CPU time so far of the PostgreSQL server's processes on this machine (every client's)."""
    return sum(cpu for name, _, cpu in _processes().values() if name.startswith("postgres"))


def _tree_cpu(root: int) -> float:
    """[s] CPU time so far of process `root` and all its descendants, with the children they
    reaped. A fork server is a child of the pool's parent that the parent never reaps, so the
    rusage of this process's children would miss it and its workers."""
    processes = _processes()
    parents = {pid: parent for pid, (_, parent, _) in processes.items()}
    times = {pid: cpu for pid, (_, _, cpu) in processes.items()}
    total = 0.0
    for pid, cpu in times.items():
        ancestor = pid
        while ancestor not in (root, 0, 1) and ancestor in parents:
            ancestor = parents[ancestor]
        if ancestor == root:
            total += cpu
    return total


def _stamp(line: str) -> float | None:
    found = _STAMP.match(line)
    if found is None:
        return None
    return datetime.strptime(found.group(1), "%Y-%m-%d %H:%M:%S,%f").timestamp()


def _check_exactly_once(url: str, jobs: int, logs: str | None) -> list[str]:
    """What breaks "each job ran exactly once", as sentences; empty when none does (`logs`: the
    workers' log, whose claims are checked too; None: no log to check)."""
    engine = create_engine(url)
    try:
        with engine.connect() as connection:
            rows = connection.execute(text("SELECT id, status, attempts, releases FROM jobs ORDER BY id")).all()
            generations = connection.execute(
                text("SELECT job_id, generation, attempt FROM generations ORDER BY job_id")
            ).all()
    finally:
        engine.dispose()
    faults = []
    if len(rows) != jobs:
        faults.append(f"{len(rows)} jobs stored, {jobs} submitted")
    bad = [r.id for r in rows if (r.status, r.attempts, r.releases) != ("succeeded", 1, 0)]
    if bad:
        faults.append(f"jobs not succeeded at their first claim: {bad[:10]}")
    written: dict[int, list] = {}
    for g in generations:
        written.setdefault(g.job_id, []).append((g.generation, g.attempt))
    wrong = [r.id for r in rows if written.get(r.id) != [(1, 1)]]
    if wrong:
        faults.append(f"jobs without exactly one generation row (1, attempt 1): {wrong[:10]}")
    if logs is None:
        return faults
    claims: dict[int, int] = {}
    for found in _CLAIMED.finditer(logs):
        claims[int(found.group(1))] = claims.get(int(found.group(1)), 0) + 1
    twice = [job for job, n in claims.items() if n != 1]
    if twice or len(claims) != jobs:
        faults.append(f"claims in the logs: {len(claims)} jobs, claimed more than once: {twice[:10]}")
    return faults


def _last_finished(url: str) -> float:
    engine = create_engine(url)
    try:
        with engine.connect() as connection:
            latest = connection.execute(text("SELECT max(finished_at) FROM jobs")).scalar_one()
    finally:
        engine.dispose()
    if isinstance(latest, str):  # SQLite hands the stored text back
        latest = datetime.fromisoformat(latest)
    return latest.timestamp()


def _unfinished(url: str) -> int:
    engine = create_engine(url)
    try:
        with engine.connect() as connection:
            return connection.execute(
                text("SELECT count(*) FROM jobs WHERE status NOT IN ('succeeded', 'failed', 'cancelled')")
            ).scalar_one()
    finally:
        engine.dispose()


def drain(
    checkout: Path,
    python: str,
    kind: str,
    jobs: int,
    workers: int,
    timeout: float,
    keep_log: Path | None = None,
    nice: int | None = None,
) -> dict:
    """One run: fill a fresh store of `kind` with `jobs` tiny jobs, drain it with `workers` processes
    of `checkout`; the figures of the run (see the module docstring)."""
    import json

    with (
        tempfile.TemporaryDirectory(prefix="queue-drain-") as tmp,
        fresh_store(kind, Path(tmp), prefix="hexarot_drain") as url,
    ):
        env = _environment(checkout, url)
        if nice is not None:  # the benchmark sets it, for a checkout of any age alike
            env["HEXAROT_WORKER_NICE"] = "0"
        subprocess.run([python, "-c", _FILL, url, json.dumps(TINY), str(jobs)], cwd=checkout, env=env, check=True)
        log_path = Path(tmp) / "workers.log"
        busy_before, total_before = _busy_jiffies()
        postgres_before = _postgres_cpu()
        with open(log_path, "w") as log:
            started = time.time()
            pool = subprocess.Popen(
                [python, "-m", "app.cli", "worker", "--concurrency", str(workers)],
                cwd=checkout,
                env=env,
                stdout=log,
                stderr=subprocess.STDOUT,
                preexec_fn=None if nice is None else (lambda: os.nice(nice)),
            )
            try:
                deadline = time.monotonic() + timeout
                while _unfinished(url) and time.monotonic() < deadline and pool.poll() is None:
                    time.sleep(0.25)
                # before the stop: the workers' shutdown is not their jobs' cost
                cpu, postgres = _tree_cpu(pool.pid), _postgres_cpu() - postgres_before
            finally:
                pool.send_signal(signal.SIGTERM)
                try:
                    pool.wait(timeout=60)
                except subprocess.TimeoutExpired:
                    pool.kill()
                    pool.wait()
        busy_after, total_after = _busy_jiffies()
        logs = log_path.read_text()
        if keep_log is not None:
            keep_log.write_text(logs)
        faults = _check_exactly_once(url, jobs, logs)
        wall = _last_finished(url) - started if not faults else float("nan")
    ready = [_stamp(line) for line in logs.splitlines() if _READY.search(line)]
    ready = [t - started for t in ready if t is not None]
    ticks = os.sysconf("SC_CLK_TCK")
    elapsed_cores = (total_after - total_before) / ticks  # [core·s] of the whole run, all cores
    busy_cores = (busy_after - busy_before) / ticks
    span = elapsed_cores / (os.cpu_count() or 1)
    return {
        "wall": wall,
        "rate": jobs / wall,
        "ready_first": min(ready) if ready else float("nan"),
        "ready_last": max(ready) if ready else float("nan"),
        "cpu_per_job_ms": cpu / jobs * 1000,
        "postgres_per_job_ms": postgres / jobs * 1000,
        "others_cores": max(0.0, busy_cores - cpu - postgres) / span if span > 0 else float("nan"),
        "faults": faults,
    }


def _row(label: str, r: dict) -> str:
    if r["faults"]:
        return f"{label:10} NOT EXACTLY ONCE: " + "; ".join(r["faults"])
    return (
        f"{label:10} {r['wall']:7.2f} {r['rate']:7.1f} {r['ready_first']:7.2f} {r['ready_last']:7.2f} "
        f"{r['cpu_per_job_ms']:9.1f} {r['postgres_per_job_ms']:8.1f} {r['others_cores']:8.2f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--store", choices=["sqlite", "postgres"], default="postgres")
    parser.add_argument("--jobs", type=int, default=200)
    parser.add_argument("--workers", type=int, default=4)
    parser.add_argument("--repeat", type=int, default=1, help="runs of each checkout, alternately")
    parser.add_argument("--baseline", type=Path, help="another checkout to run alternately with this one")
    parser.add_argument("--baseline-python", default=sys.executable, help="the baseline's interpreter")
    parser.add_argument("--logs", type=Path, help="a folder to keep each run's worker log in")
    parser.add_argument(
        "--nice",
        type=int,
        help=(
            "run the workers at this niceness, whatever the checkout (default: as the product starts them, at "
            "HEXAROT_WORKER_NICE, 10; older checkouts did not lower it), so a busy machine blurs both alike"
        ),
    )
    parser.add_argument("--timeout", type=float, default=300.0, help="[s] longest wait for the queue to drain")
    parser.add_argument("--store-only", action="store_true", help="the store's part of a job alone, in one process")
    args = parser.parse_args()
    checkouts = [("this", REPO, sys.executable)]
    if args.baseline is not None:
        checkouts.append(("baseline", args.baseline.resolve(), args.baseline_python))
    if args.store_only:
        from queue_store import store_only_runs

        store_only_runs(args, checkouts)
        return
    print(
        f"{args.jobs} jobs (population 4, 1 generation, 0.05 s) × {args.workers} workers, {args.store}, "
        f"cpus: {os.cpu_count()}, load average before: {os.getloadavg()[0]:.2f}"
    )
    print(
        f"{'checkout':10} {'wall s':>7} {'jobs/s':>7} {'ready1 s':>7} {'readyN s':>7} "
        f"{'cpu ms/job':>9} {'pg ms/job':>8} {'others':>8}"
    )
    rates: dict[str, list[float]] = {label: [] for label, _, _ in checkouts}
    if args.logs is not None:
        args.logs.mkdir(parents=True, exist_ok=True)
    for run in range(args.repeat):
        for label, checkout, python in checkouts:
            keep = None if args.logs is None else args.logs / f"{label}-{run + 1}.log"
            r = drain(checkout, python, args.store, args.jobs, args.workers, args.timeout, keep, args.nice)
            print(_row(label, r), flush=True)
            if not r["faults"]:
                rates[label].append(r["rate"])
    for label, values in rates.items():
        if values:
            spread = f"{min(values):.1f}–{max(values):.1f}"
            print(f"{label}: median {statistics.median(values):.1f} jobs/s over {len(values)} runs ({spread})")


if __name__ == "__main__":
    main()
