"""The quickstart's flow on a cold kernel cache: the quickstart compiles the kernel once, and a plain
`hexarot-tune worker` started afterwards (no NUMBA_CACHE_DIR, a new store) loads it from the same
default place and runs its first job without compiling again.

The cache here is a fresh `$XDG_CACHE_HOME`, as on a machine that never ran the project: the test
pays one cold compile (about a minute on two cores).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

import workers
from tests.helpers.jobs import REPO, spec_dict
from workers.store import migrate
from workers.store.database import Store

pytestmark = [pytest.mark.processes, pytest.mark.slow]


def _quickstart_warm_up() -> list[str]:
    """The command the quickstart runs to make the kernel ready, as its arguments after `python`."""
    script = (REPO / "scripts" / "quickstart.sh").read_text()
    assert "NUMBA_CACHE_DIR=" not in script  # it uses the default place, as a plain worker does
    (line,) = re.findall(r"^\.venv/bin/python (-m sim\.engines\.warm)$", script, flags=re.MULTILINE)
    return line.split()


def _files(folder) -> dict:
    return {path: path.stat().st_mtime_ns for path in folder.rglob("*") if path.is_file()}


def test_a_plain_worker_after_the_quickstart_loads_the_kernel_instead_of_compiling(tmp_path):
    env = {name: value for name, value in os.environ.items() if name not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env.update(XDG_CACHE_HOME=str(tmp_path / "cache"), PYTHONPATH=str(REPO), HEXAROT_POLL_SECONDS="0.1")
    cache = tmp_path / "cache" / "hexarot-tune" / "numba"

    warmed = subprocess.run(
        [sys.executable, *_quickstart_warm_up()], cwd=REPO, env=env, capture_output=True, text=True, timeout=900
    )
    assert warmed.returncode == 0, warmed.stderr
    assert "compiled the simulation kernel" in warmed.stdout, warmed.stdout
    built = _files(cache)
    assert any(path.suffix == ".nbi" for path in built), sorted(map(str, built))

    url = f"sqlite:///{tmp_path / 'new.db'}"
    store = Store(url)
    migrate.upgrade(store)
    job_id = workers.submit(spec_dict(population=8, generations=2, duration=0.2), store=store)
    worker = subprocess.run(
        [sys.executable, "-m", "app.cli", "worker", "--once"],
        cwd=tmp_path,
        env={**env, "HEXAROT_DATABASE_URL": url},
        capture_output=True,
        text=True,
        timeout=600,
    )
    log = worker.stderr
    assert worker.returncode == 0, log
    assert "loaded the simulation kernel from " + str(cache) in log, log
    assert "compiling the simulation kernel" not in log and "compiled the simulation kernel" not in log, log
    assert log.index("loaded the simulation kernel") < log.index(f"job {job_id}: claimed"), log
    assert workers.get(job_id, store=store).status == "succeeded"
    assert _files(cache) == built  # nothing written to the cache: not even a stale index replaced
    store.dispose()
