"""docs/api.md's "Margin constraints" against docs/margin_constraint.json, the record
benchmarks/margin_constraint.py wrote: the table's numbers are the record's, the constants the
code's; the record's constrained job says feasible with reported margins that meet its limit; and
(slow) the constrained default job run again gives the record's figures bit for bit, on a machine
whose engine rounds as the recording one did (`sim.engines.rounding`: a GA amplifies the last bits)."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import workers
from sim.engines.rounding import fingerprint
from sim.margins.population import TIE
from workers.tuning.margin_bound import least_alpha

ROOT = Path(__file__).resolve().parents[2]
RECORD = json.loads((ROOT / "docs" / "margin_constraint.json").read_text())
PAGE = (ROOT / "docs" / "api.md").read_text()
SECTION = PAGE[PAGE.index("#### Margin constraints") :].split("\n## ")[0]

sys.path.insert(0, str(ROOT / "benchmarks"))
import margin_constraint  # noqa: E402


def _row(label, r):
    return (
        f"| {label} | {'yes' if r['feasible'] else 'no'} | {r['J']:.4g} | {r['e_ms_deg2']:.4g} | "
        f"{r['torque_rms_max_joint']:.1f} | {r['disk_gain_margin_db']:.2f} | {r['disk_phase_margin_deg']:.1f} |"
    )


def test_the_table_is_the_records():
    results = RECORD["results"]
    assert _row("default job", results["unconstrained"]) in SECTION
    assert _row("`disk_gain_margin_min_db` = 6", results["constrained"]) in SECTION
    ratio = results["constrained"]["e_ms_deg2"] / results["unconstrained"]["e_ms_deg2"]
    assert f"at a {ratio:.1f} times larger e_MS" in SECTION
    times = RECORD["times"]
    assert f"{times['wall_ratio']:.2f} times the unconstrained one's wall time" in SECTION
    assert f"{times['cpu_ratio']:.2f} times its CPU time" in SECTION
    runs = len(times["runs"]["constrained"])
    assert f"medians of {runs} runs each" in SECTION
    loads = [times["load_average"]["before"][0], times["load_average"]["after"][0]]
    assert f"a load average of {min(loads):.1f} to {max(loads):.1f} on two cores" in SECTION
    m = times["medians"]["constrained"]
    bound = f"the bound took {m['bound cpu']:.2f} s ({m['bound wall']:.2f} s of wall time)"
    assert f"Of its {m['cpu']:.2f} s of CPU time {bound}" in SECTION
    assert f"{m['grid cpu']:.2f} s its grid,\n{m['refinement cpu']:.2f} s its refinement" in SECTION
    assert f"({m['discs cpu']:.2f} s\nof CPU on the threads" in SECTION
    assert f"{m['stability cpu']:.2f} s the eigenvalues where the discs do not decide" in SECTION
    assert f"{m['forms cpu']:.2f} s its gain sets' linear forms" in SECTION
    individuals = sum(m[f"stage {stage}"] for stage in ("grid", "refined", "unstable", "met"))
    proved = m["stage grid"] + m["stage unstable"]
    assert f"The bound proved {proved} of the job's\n{individuals} individuals" in SECTION
    within = "within" if times["wall_ratio"] <= 1.3 else "above"
    assert f"on two cores), {within} the target of 1.3" in SECTION


def test_the_constants_are_the_codes():
    tie = f"{TIE:.0e}".replace("e-0", "e-")  # 1e-7
    assert f"within {tie} of it, shrunk by {tie}" in SECTION and f"(to {tie})" in SECTION
    assert f"6 dB is\nα ≥ {least_alpha('disk_gain_margin_min_db', 6.0):.3f}" in SECTION
    assert f"45° is α ≥ {least_alpha('disk_phase_margin_min_deg', 45.0):.3f}" in SECTION


def test_the_record_is_of_the_benchmarks_jobs_and_says_what_the_issue_asks():
    assert RECORD["specs"] == margin_constraint.specs(1)
    constrained = RECORD["results"]["constrained"]
    limit = RECORD["specs"]["constrained"]["constraints"]["disk_gain_margin_min_db"]
    if constrained["feasible"]:
        assert constrained["stable"] and constrained["disk_gain_margin_db"] >= limit
    else:
        assert constrained["constraint_violation"]["disk_gain_margin_min_db"] > 0


@pytest.mark.slow
def test_the_constrained_default_job_gives_the_record_again():
    if RECORD.get("rounding") != fingerprint():
        pytest.skip(f"the record was made where the engine rounds as {RECORD.get('rounding')}, here {fingerprint()}")
    _, result = workers.run(workers.validate_spec(RECORD["specs"]["constrained"]))
    found = margin_constraint.outcome(result)
    for key, value in RECORD["results"]["constrained"].items():
        if isinstance(value, float):
            assert np.float64(found[key]) == np.float64(value), key
        else:
            assert found[key] == value, key
