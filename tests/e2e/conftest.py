"""Real processes: `hexarot-tune serve` and `hexarot-tune worker` on a fresh SQLite file and a free
port, driven by the CLI as a user runs it (each command a subprocess of its own).

The processes share this process's numba cache (`NUMBA_CACHE_DIR`, which CI warms, or the default
place of `sim.engines.cache`; warmed here too), so none of them compiles the kernel. Their logs
are printed when a test fails. `service` is one such pair for the whole session; a test that kills
its service starts its own (`start_stack`).
"""

from __future__ import annotations

import pytest

from tests.helpers.processes import stop_all
from tests.helpers.stack import Service, start_stack


@pytest.fixture(scope="session")
def service(tmp_path_factory):
    """The service and one worker on a fresh SQLite file, for the whole session."""
    running = start_stack(tmp_path_factory.mktemp("e2e"))
    yield running
    stop_all(running.processes)


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if report.when == "call" and report.failed:
        for value in getattr(item, "funcargs", {}).values():
            if isinstance(value, Service):
                report.sections.append(("service and worker logs", value.logs()))
