"""benchmarks/optimisers.py: its aggregation on hand-made runs, one tiny real benchmark whose
summary is recomputed from its own per-job records, and the committed record behind
docs/optimisers.md: the page quotes its table, it re-aggregates to that table, and a sample of its
best gains re-simulates to the J and validation cost it reports."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import workers

ROOT = Path(__file__).resolve().parents[2]
PATH = ROOT / "benchmarks" / "optimisers.py"
COMMITTED = ROOT / "docs" / "optimisers"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("benchmarks_optimisers", PATH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


def _run(bench, controller, optimiser, seed, best, validation, evaluations=(4, 8, 12), curve=None):
    return bench.Run(
        controller=controller,
        optimiser=optimiser,
        seed=seed,
        best_cost=best,
        validation_cost=validation,
        gap=None if validation is None else validation - best,
        e_ms=None,
        evaluations=evaluations[-1],
        diverged_share=0.0,
        at_bound="",
        wall_s=1.0,
        monotone=True,
        curve_evaluations=list(evaluations),
        curve_best=list(curve if curve is not None else (3 * best, 2 * best, best)),
    )


def test_spread_of_five_values(bench):
    s = bench.spread([5.0, 1.0, 4.0, 2.0, 3.0])
    assert s == {"median": 3.0, "q1": 2.0, "q3": 4.0, "min": 1.0, "max": 5.0, "n": 5}


def test_spread_drops_missing_values(bench):
    s = bench.spread([None, 2.0, float("nan"), 4.0])
    assert (s["median"], s["q1"], s["q3"], s["n"]) == (3.0, 2.5, 3.5, 2)
    assert math.isnan(bench.spread([None])["median"])


def test_best_at_is_the_last_row_at_or_before_each_count(bench):
    values = bench.best_at([4, 8, 12], [3.0, 2.0, 1.0], [2, 4, 7, 8, 100])
    np.testing.assert_array_equal(values, [np.nan, 3.0, 3.0, 2.0, 1.0])


def test_median_curve_starts_where_every_run_has_a_row(bench):
    a = _run(bench, "pid", "ga", 1, 1.0, None, evaluations=(4, 8), curve=(5.0, 1.0))
    b = _run(bench, "pid", "ga", 2, 2.0, None, evaluations=(6, 10), curve=(4.0, 2.0))
    c = _run(bench, "pid", "ga", 3, 3.0, None, evaluations=(5, 9), curve=(3.0, 3.0))
    grid, median, low, high = bench.median_curve([a, b, c])
    np.testing.assert_array_equal(grid, [6, 8, 9, 10])
    # a, b, c at 6: 5, 4, 3; at 8 and 9: 1, 4, 3; at 10: 1, 2, 3
    np.testing.assert_array_equal(median, [4.0, 3.0, 3.0, 2.0])
    np.testing.assert_array_equal(low, [3.0, 1.0, 1.0, 1.0])
    np.testing.assert_array_equal(high, [5.0, 4.0, 4.0, 3.0])


def test_summarise_groups_and_measures_against_the_lowest_cost_of_the_controller(bench):
    runs = [
        _run(bench, "pid", "ga", 1, 1.0, 1.5),
        _run(bench, "pid", "ga", 2, 3.0, 2.5),
        _run(bench, "pid", "ga", 3, 2.0, 9.0),
        _run(bench, "pid", "de", 1, 0.5, 2.0),
        _run(bench, "pid", "de", 2, 0.8, 4.0),
        _run(bench, "fic", "ga", 1, 4.0, None),
    ]
    rows = {(row["controller"], row["optimiser"]): row for row in bench.summarise(runs, within=1.0)}
    assert list(rows) == [("pid", "ga"), ("pid", "de"), ("fic", "ga")]
    ga, de, fic = rows[("pid", "ga")], rows[("pid", "de")], rows[("fic", "ga")]
    assert ga["seeds"] == [1, 2, 3] and ga["reference_cost"] == de["reference_cost"] == 0.5
    assert (ga["best_cost"]["median"], ga["best_cost"]["min"], ga["best_cost"]["max"]) == (2.0, 1.0, 3.0)
    assert ga["excess_pct"]["median"] == pytest.approx(300.0)  # 2.0 against the lowest, DE's 0.5
    assert de["excess_pct"]["max"] == pytest.approx(60.0)
    assert ga["validation_cost"]["median"] == 2.5 and de["validation_cost"]["median"] == 3.0
    assert ga["validation_excess_pct"]["min"] == 0.0  # 1.5, the lowest validation cost of pid
    assert de["validation_excess_pct"]["median"] == pytest.approx(100.0)  # of 2 and 4 against 1.5
    assert ga["gap"]["median"] == pytest.approx(0.5)  # of 0.5, -0.5, 7.0
    # curves 3b, 2b, b at 4, 8, 12 evaluations for a best b; within 100 % of 0.5 is at most 1.0
    assert ga["evaluations_to_within"] == [12, None, None]
    assert de["evaluations_to_within"] == [8, 12]
    assert fic["reference_cost"] == 4.0 and fic["validation_cost"]["n"] == 0
    assert "| pid | GA (paper) | 2 [1–3] | 300.000 [100.000–500.000] | 2.5 [1.5–9] |" in bench.table(
        bench.summarise(runs, within=1.0), within=1.0
    )


@pytest.fixture(scope="module")
def tiny(bench, tmp_path_factory):
    """A real benchmark: PID with the GA and CMA-ES, two seeds, 2 generations × 4 on 0.1 s of the spiral."""
    out = tmp_path_factory.mktemp("optimisers")
    argv = ["--seeds", "1", "2", "--controllers", "pid", "--optimisers", "ga", "cmaes", "--population", "4"]
    bench.main([*argv, "--generations", "2", "--duration", "0.1", "--out", str(out), "--quiet"])
    return out


def test_tiny_benchmark_summary_is_recomputed_from_its_jobs(tiny):
    record = json.loads((tiny / "record.json").read_text())
    assert len(record["jobs"]) == len(record["runs"]) == 4
    for run, job in zip(record["runs"], record["jobs"], strict=True):
        assert job["spec"]["algorithm"]["name"] == run["optimiser"] and job["spec"]["ga"]["seed"] == run["seed"]
        assert run["best_cost"] == job["result"]["cost"] == job["history"][-1]["best_cost"]
        assert run["validation_cost"] == job["result"]["validation"]["mean"]
        assert run["evaluations"] == job["history"][-1]["evaluations"] == 8
    with open(tiny / "summary.csv") as f:
        summary = {(row["controller"], row["optimiser"]): row for row in csv.DictReader(f)}
    assert set(summary) == {("pid", "ga"), ("pid", "cmaes")}
    for (_, optimiser), row in summary.items():
        mine = [run for run in record["runs"] if run["optimiser"] == optimiser]
        assert float(row["best_cost_median"]) == pytest.approx(np.median([r["best_cost"] for r in mine]), rel=1e-12)
        assert float(row["validation_cost_max"]) == max(r["validation_cost"] for r in mine)
    assert (tiny / "convergence.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tiny / "table.md").read_text().count("| pid |") == 2


def test_the_page_quotes_the_generated_table_and_shows_the_figure():
    page = (ROOT / "docs" / "optimisers.md").read_text()
    assert (COMMITTED / "table.md").read_text() in page
    assert "(optimisers/convergence.png)" in page and (COMMITTED / "convergence.png").stat().st_size > 10_000


@pytest.fixture(scope="module")
def committed(bench):
    return bench.from_record(COMMITTED / "record.json")


def test_the_committed_record_re_aggregates_to_the_table(bench, committed):
    runs, jobs, settings = committed
    assert (settings["population"], settings["generations"], settings["seeds"]) == (100, 20, [1, 2, 3, 4, 5])
    assert {(r.controller, r.optimiser) for r in runs} == {
        (c, o) for c in ("pid", "fic", "observer_pd", "model_based") for o in ("ga", "de", "cmaes", "pso")
    }
    assert len(runs) == 80
    for run, job in zip(runs, jobs, strict=True):
        assert run.best_cost == job["result"]["cost"] and run.evaluations == 2000
        assert run.validation_cost == job["result"]["validation"]["mean"]
    assert bench.table(bench.summarise(runs)) == (COMMITTED / "table.md").read_text()


def test_a_sample_of_the_committed_best_gains_reproduces(committed):
    _, jobs, _ = committed
    sample = jobs[::21]  # seeds outermost, then controllers, then optimisers: each of both once
    assert {job["spec"]["algorithm"]["name"] for job in sample} == {"ga", "de", "cmaes", "pso"}
    assert {job["spec"]["controller"] for job in sample} == {"pid", "fic", "observer_pd", "model_based"}
    for job in sample:
        result = job["result"]
        fresh = workers.reevaluate(workers.validate_spec(job["spec"]), result["gains"])[0]
        assert fresh.cost == pytest.approx(result["cost"], rel=1e-9)
        assert np.mean(fresh.validation_costs) == pytest.approx(result["validation"]["mean"], rel=1e-9)
