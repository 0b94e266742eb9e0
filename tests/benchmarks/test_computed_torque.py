"""benchmarks/computed_torque.py: its boxes on hand-made values, and the committed record behind
docs/model.md's computed-torque section: its tables are the record's, the page quotes them, the
declared default box is the one the record narrowed to, and its runs re-simulate to the figures it
reports (one job re-run from its spec, in the slow tier)."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import pytest

import workers
from sim.controllers.registry import REGISTRY
from tests.helpers.recorded import approx_recorded

ROOT = Path(__file__).resolve().parents[2]
PATH = ROOT / "benchmarks" / "computed_torque.py"
COMMITTED = ROOT / "docs" / "computed_torque"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("benchmarks_computed_torque", PATH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


@pytest.fixture(scope="module")
def record():
    return json.loads((COMMITTED / "record.json").read_text())


def test_the_wide_box_is_three_decades_around_a_20_hz_loop(bench):
    box = bench.wide_box()
    omega = 2.0 * math.pi * 20.0
    for name, centre in (("K_P", math.log10(omega**2)), ("K_D", math.log10(2.0 * omega))):
        lo, hi = box[name]
        assert lo <= centre - 3.0 < lo + 0.05 and hi - 0.05 < centre + 3.0 <= hi
    observer = REGISTRY["observer_pd"].box()
    assert box["L_P"] == (observer["L_P"][0] - 1.5, observer["L_P"][1] + 1.5)


def test_the_narrowed_box_is_a_decade_around_the_best_gains_or_their_range(bench):
    assert bench.narrowed_box({"K_P": [2.78, 2.77, 2.79]}) == {"K_P": (2.25, 3.3)}
    # seeds that spread over more than a decade keep 0.1 beyond the outermost
    assert bench.narrowed_box({"K_D": [1.0, 2.4]}) == {"K_D": (0.9, 2.5)}


def test_the_declared_box_is_the_one_the_record_narrowed_to(bench, record):
    box = record["box"]
    assert {name: tuple(bound) for name, bound in box["wide"].items()} == bench.wide_box()
    best = {name: [math.log10(run["result"]["gains"][name][0]) for run in box["runs"]] for name in box["wide"]}
    assert best == approx_recorded(box["best_log10"])
    narrowed = bench.narrowed_box(best)
    assert narrowed == {name: tuple(bound) for name, bound in box["narrowed"].items()}
    assert REGISTRY["computed_torque"].box() == narrowed
    # docs/model.md: the outer loop the GA wants is about 4 Hz and under-damped, ζ about 0.5
    for K_P, K_D in zip(best["K_P"], best["K_D"], strict=True):
        omega = math.sqrt(10.0**K_P)
        assert 3.5 < omega / (2.0 * math.pi) < 4.5 and 0.35 < 10.0**K_D / (2.0 * omega) < 0.6
    for run in box["runs"]:  # the wide box's runs searched the wide box, none ended on its bounds
        assert run["spec"]["bounds"] == {name: list(bound) for name, bound in box["wide"].items()}
        assert run["result"]["at_bound"] == []


def test_the_committed_tables_are_the_record_s_and_the_page_quotes_them(bench, record):
    assert record["summary"] == approx_recorded(bench.summarise(record["comparison"]))
    assert (COMMITTED / "table.md").read_text() == bench.tables(record)
    page = (ROOT / "docs" / "model.md").read_text()
    assert bench.summary_table(record["summary"]) in page
    assert bench.box_table(record["box"]) in page
    runs = {(run["variant"], run["seed"]) for run in record["comparison"]}
    assert runs == {(variant, seed) for variant in bench.VARIANTS for seed in bench.COMPARISON_SEEDS}
    # the page's reading: computed torque ahead of the full feedforward on e_MS and RMS torque, and the
    # gravity feedforward saturating on about a third of the samples
    rows = {row["variant"]: row for row in record["summary"]}
    for figure in ("e_ms", "torque_rms"):
        assert rows["computed_torque"][figure]["max"] < rows["model_based_full"][figure]["min"]
        assert rows["model_based_full"][figure]["max"] < rows["model_based_gravity"][figure]["min"]
    assert 0.25 < rows["model_based_gravity"]["saturation"]["median"] < 0.4


@pytest.mark.parametrize("index", [0, 4, 8])
def test_a_run_re_simulates_to_its_recorded_figures(bench, record, index):
    """A run's best gains on its validation seeds: e_MS, RMS and peak torque, saturation, to 1e-9."""
    run = record["comparison"][index]
    spec = workers.validate_spec(run["spec"])
    assert list(spec.validation.noise_seeds) == list(bench.VALIDATION_SEEDS)
    assert bench.validation_figures(spec, run["result"]["gains"]) == approx_recorded(run["validation"])


@pytest.mark.slow
def test_a_run_re_tuned_from_its_spec_gives_its_recorded_result(bench, record):
    run = record["comparison"][0]
    _, result = workers.run(workers.validate_spec(run["spec"]))
    got = result.model_dump(mode="json")
    for name in ("cost", "e_ms", "torque_rms", "saturation", "gains"):
        assert got[name] == approx_recorded(run["result"][name]), name
