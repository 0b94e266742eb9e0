"""docs/results.md quotes the study's tables as `hexarot-tune compare --full` wrote them, shows its
figures, and the committed record behind them reproduces: its tables are computed again from it
alone, and its evaluations are re-simulated from the stored gains."""

import math
from pathlib import Path

import pytest

from report.study.evaluate import REPRODUCES_TO, rerun
from report.study.figures import FIGURES
from report.study.output import to_markdown
from report.study.record import RECORD, load_study
from report.study.records import Evaluation
from report.study.tables import study_tables
from sim.engines.rounding import fingerprint

RESULTS = Path(__file__).resolve().parents[3] / "docs" / "results"
COMMAND = "hexarot-tune compare --full --local --out docs/results --cache out/study-cache"


@pytest.fixture(scope="module")
def committed():
    return load_study(RESULTS / RECORD)


def test_the_page_quotes_every_table_of_the_study(committed):
    result, _ = committed
    page = (RESULTS.parent / "results.md").read_text()
    for table in study_tables(result):
        text = (RESULTS / f"{table.name}.md").read_text()
        assert text == to_markdown(table), f"{table.name}.md is not what the record gives"
        assert text in page, f"results.md does not quote {table.name}.md"


def test_the_page_shows_every_figure_of_the_study():
    page = (RESULTS.parent / "results.md").read_text()
    for name in FIGURES:
        assert f"(results/{name})" in page and (RESULTS / name).stat().st_size > 10_000


WALL_LIMIT_S = {1: 1800.0, 2: 3600.0}
"""[s] the wall time each plan's study must run within on two cores (plan 2: issue 26's hour)."""


def test_the_committed_study_ran_with_the_documented_command_and_the_page_says_how_long(committed):
    _, record = committed
    page = (RESULTS.parent / "results.md").read_text()
    assert record["command"] == COMMAND
    assert COMMAND in page
    assert f"({record['wall_time_s']:,.0f} s) of wall time" in page


def test_the_committed_study_ran_within_its_limit(committed):
    result, record = committed
    assert record["wall_time_s"] <= WALL_LIMIT_S[result.study.plan]


def test_the_committed_evaluations_reproduce(committed):
    result, record = committed
    if record["rounding"] != fingerprint():
        # saturated, noisy and marginal runs amplify the last bits another CPU rounds otherwise
        # (the page says so): compared only where the engine rounds as it did where the study ran
        pytest.skip(f"the study ran where the engine rounds as {record['rounding']}, here {fingerprint()}")
    jobs = {job.spec_hash: job for tuned in result.tuned.values() for job in [*tuned.jobs, *tuned.superseded]}
    sample = [e for e in result.evaluations if isinstance(e, Evaluation)][::40]
    for entry in sample:
        fresh = rerun(entry, jobs)
        for row, stored in zip(fresh.e_ms, entry.e_ms, strict=True):
            assert [math.inf if v is None else v for v in row] == pytest.approx(
                [math.inf if v is None else v for v in stored], rel=REPRODUCES_TO
            )
