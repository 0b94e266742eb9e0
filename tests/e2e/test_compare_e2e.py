"""`hexarot-tune compare` on the real service and worker, against the same campaign run locally."""

from __future__ import annotations

import json

import pytest

# slow: the service and a worker as real processes
pytestmark = [pytest.mark.processes, pytest.mark.slow]

REDUCED = ["--population", "16", "--generations", "3", "--duration", "0.5", "--noise-seeds", "1"]


def test_compare_on_the_service_equals_compare_local(service, tmp_path):
    on_service = service.cli("compare", *REDUCED, "--out", str(tmp_path / "service"), timeout=600)
    assert on_service.returncode == 0, on_service.stderr + service.logs()
    local = service.cli("compare", "--local", *REDUCED, "--out", str(tmp_path / "local"), timeout=600)
    assert local.returncode == 0, local.stderr

    record = json.loads((tmp_path / "service" / "campaign.json").read_text())
    assert all(isinstance(job["job_id"], int) for job in record["jobs"])  # the service ran every job
    assert "hexarot-tune compare --population 16" in (tmp_path / "service" / "report.md").read_text()
    # the same specs and seeds give the same gains, wherever they run, so the same tables
    for name in ("tuning.csv", "e_ms.csv", "sine_peak_error.csv", "robustness.csv"):
        service_rows = (tmp_path / "service" / name).read_text().splitlines()
        local_rows = (tmp_path / "local" / name).read_text().splitlines()
        if name == "tuning.csv":  # the last column is the compute time of each job
            service_rows = [row.rsplit(",", 1)[0] for row in service_rows]
            local_rows = [row.rsplit(",", 1)[0] for row in local_rows]
        assert service_rows == local_rows, name
