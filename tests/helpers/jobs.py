"""Small jobs and the queue settings of the tests, on the test engine; waiting and reading logs.

Engine: the compiled one (the default of a job spec); HEXAROT_TEST_ENGINE=numpy runs the tests' jobs on
the numpy reference instead (the physics is the same, only slower). PostgreSQL: the server of
HEXAROT_TEST_POSTGRES_URL (default postgresql+psycopg://postgres@127.0.0.1:5432/test).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

ENGINE = os.environ.get("HEXAROT_TEST_ENGINE", "compiled")


REPO = Path(__file__).resolve().parents[2]


PG_URL = os.environ.get("HEXAROT_TEST_POSTGRES_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/test")


# Fast crash detection in tests: a killed worker's job is claimable again after 2 s.
FAST_QUEUE = {"lease_seconds": 2.0, "heartbeat_seconds": 0.4, "poll_seconds": 0.1, "max_attempts": 3}


def spec_dict(*, population=20, generations=4, duration=0.5, seed=11, **top) -> dict:
    """A small job: the default controller and spiral, `duration` s of it, on the test engine."""
    spec = {
        "scenario": {"engine": ENGINE, "duration": duration},
        "ga": {"population": population, "generations": generations, "seed": seed},
    }
    spec.update(top)
    return spec


SMALL = spec_dict()  # population 20, 4 generations, 0.5 s: a job small enough for every test


TINY = spec_dict(population=4, generations=2, duration=0.1)  # for many jobs at once


def without_elapsed(rows) -> list[dict]:
    """History rows as dicts without `elapsed_s`, the one field that may differ between runs."""
    return [row.model_dump(exclude={"elapsed_s"}) for row in rows]


def loaded_by(statement: str, *, of: tuple[str, ...] = ("pydantic", "pymoo", "sim", "sqlalchemy", "numpy")) -> list:
    """Which modules `of` a fresh interpreter has loaded after running `statement` (imports)."""
    code = f"import json, sys; {statement}; print(json.dumps(sorted(m for m in {list(of)!r} if m in sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


def log_text(process) -> str:
    """What a worker process has logged so far."""
    process.log_file.flush()
    return process.log_path.read_text(errors="replace")


def wait_until(predicate, *, timeout: float, what: str, interval: float = 0.05):
    """Poll `predicate` until it returns a true value; a deadlock guard, not a timing assertion."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(interval)
