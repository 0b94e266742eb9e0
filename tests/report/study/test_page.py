"""docs/results.md is rendered from the committed record alone: `compare --full --render-only`
rebuilds the page, the tables and the figures from study.json.gz without tuning or simulating,
and gives the committed page and tables; docs/model.md's σ sentence comes from the same record.

The figures are checked to be drawn (PNG, more than a blank canvas), not byte for byte: their
bytes follow matplotlib's version and fonts, which the page's numbers do not."""

import re
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

import sim
from app.cli import app
from report.study.figures import FIGURES
from report.study.page import TEMPLATES, model_sigma_sentence, render_page
from report.study.record import RECORD, load_study
from report.study.tables import study_tables

DOCS = Path(__file__).resolve().parents[3] / "docs"
RESULTS = DOCS / "results"


@pytest.fixture(scope="module")
def committed():
    return load_study(RESULTS / RECORD)


def test_render_only_rebuilds_the_committed_page_tables_and_figures_from_the_record(tmp_path, monkeypatch):
    out = tmp_path / "results"
    out.mkdir()
    shutil.copy(RESULTS / RECORD, out / RECORD)

    def refuse(*args, **kwargs):
        raise AssertionError("render-only simulated")

    monkeypatch.setattr(sim, "evaluate", refuse)
    monkeypatch.setattr(sim, "evaluate_scenarios", refuse)
    answer = CliRunner().invoke(app, ["compare", "--full", "--render-only", "--out", str(out)])
    assert answer.exit_code == 0, answer.output
    assert (tmp_path / "results.md").read_text() == (DOCS / "results.md").read_text()
    result, _ = load_study(out / RECORD)
    for table in study_tables(result):
        for suffix in (".md", ".csv"):
            name = table.name + suffix
            assert (out / name).read_text() == (RESULTS / name).read_text(), name
    for name in FIGURES:
        data = (out / name).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 10_000, name


def test_render_only_needs_full_and_a_record(tmp_path):
    answer = CliRunner().invoke(app, ["compare", "--render-only", "--out", str(tmp_path)])
    assert answer.exit_code != 0 and "--full" in answer.output
    answer = CliRunner().invoke(app, ["compare", "--full", "--render-only", "--out", str(tmp_path)])
    assert answer.exit_code != 0 and "no study record" in answer.output


def test_the_page_is_what_the_record_gives(committed):
    result, record = committed
    assert render_page(result, record, directory_name="results") == (DOCS / "results.md").read_text()


@pytest.mark.slow
def test_the_tiny_study_renders_plan_2s_page(tiny_run):
    """Plan 2's template, every field filled from a record (the tiny study's covers the page)."""
    result, directory = tiny_run
    loaded, record = load_study(directory / RECORD)
    page = render_page(loaded, record, directory_name=directory.name)
    assert page == (directory.parent / f"{directory.name}.md").read_text()
    for section in (
        "## 10. The paper's FIC, with friction",
        "## 11. The random path, tuned whole",
        "## 12. Computed torque, beside the ranking",
        "## 13. Stability margins",
    ):
        assert section in page


def test_model_md_says_the_sigma_the_record_gives(committed):
    result, _ = committed
    text = " ".join((DOCS / "model.md").read_text().split())
    assert model_sigma_sentence(result) in text
    # what sim.names.MAX_NOISE_STD's docstring says of the study
    assert max(result.study.search_noise) == 0.1 and result.operating_noise < 0.1


def test_the_corrected_statements_are_generated(committed):
    """The statements a referee found wrong, as the record now gives them."""
    result, _ = committed
    page = " ".join((DOCS / "results.md").read_text().split())
    assert "within 0.3 s" not in page and "all within 0.45 s" in page  # the latest divergence of any run
    if result.study.plan == 1:  # plan 2's page reads magnitudes and ratios off its own tables instead
        assert "paper's FIC figure (20 deg²)" in page
        assert "observer-PD is 3.7 times better" in page and "model-based 1.4–2.4 times" in page
    assert "a few per cent" not in page and "never separated" not in page and "ranking survives" not in page
    assert "is not the paper's order" in page
    assert "not established over GA seeds" in page


# The few numbers the page's template may type, each a documented constant no code of the study
# computes: the machine of the committed run, the paper's spiral radius, the earlier 20-generation
# run of the study (313 jobs, not part of the record), the noise level of the default boxes (and
# this project's earlier assumption), the ddof of the sample std, and an earlier figure's axis.
TYPED_BOTH = (
    "on a 2-core machine",
    "spiral of radius 250 mm",
    "were found at σ = 1e-3 rad",
    "σ = 1e-3 rad was this project's assumption",
    "ddof = 1",
    "tick below 10⁻¹",
)
TYPED = {
    1: (
        *TYPED_BOTH,
        "in an earlier run of this study with 20 generations (313 jobs, not",
        "the last five lowered the best cost by 0.12 % in the median job and 1.6 % at\n  the 90th percentile",
    ),
    2: TYPED_BOTH,
}
"""Per plan's template (`report.study.page.TEMPLATES`)."""
# what names a part of the paper or of the page, a figure's file, a unit, or the base of a power
# of ten whose exponent is a field, not a quantity (matched once the fields are taken out)
REFERENCES = re.compile(
    r"\b(?:Figs?\.|Eqs?\.|Table|section) \d+(?: and \d+)?|^#+ \d+\.|\(/\w+\.png\)|!\[\w+\]|[a-zA-Z]²|\b10\^",
    re.MULTILINE,
)


def _stray_digits(template: str, typed=TYPED_BOTH) -> list[str]:
    text = re.sub(r"\$\{\w+\}", "", template)
    for phrase in typed:
        text = text.replace(phrase, "")
    text = REFERENCES.sub("", text)
    return [line.strip() for line in text.splitlines() if re.search(r"[0-9⁰¹²³⁴⁵⁶⁷⁸⁹]", line)]


@pytest.mark.parametrize("plan", sorted(TEMPLATES))
def test_the_template_types_no_number_but_the_documented_constants(plan):
    template = TEMPLATES[plan].read_text()
    for phrase in TYPED[plan]:
        assert phrase in template, f"the allowed phrase is gone from the template: {phrase!r}"
    assert _stray_digits(template, TYPED[plan]) == []


def test_the_digit_scan_finds_a_typed_number():
    assert _stray_digits("model-based is about 4 times better (Fig. 8, Eq. 12)") == [
        "model-based is about 4 times better (, )"
    ]
    assert _stray_digits("within ${sigma} rad, Table 4, K_P to 10^${k}, ![fig3](${dir}/fig3.png), deg²") == []
