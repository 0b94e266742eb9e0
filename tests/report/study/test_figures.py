"""The study's figures: every one is written, in `FIGURES` order, and is more than a blank canvas."""

import math

import pytest

from report.study.figures import FIGURES, _log_ticks, _tick_label, write_study_figures


@pytest.mark.slow
def test_every_figure_is_written_in_order(tiny_study, tmp_path):
    written = write_study_figures(tiny_study, tmp_path / "figures")
    assert [p.name for p in written] == list(FIGURES)
    for path in written:
        assert path.parent == tmp_path / "figures"
        assert path.stat().st_size > 10_000, path.name


@pytest.mark.parametrize(
    ("value", "text"),
    [(0.02, "0.02"), (0.05, "0.05"), (1.0, "1"), (300.0, "300"), (1e-5, "$10^{-5}$"), (2e-5, "$2\\cdot10^{-5}$")],
)
def test_tick_labels_are_short(value, text):
    assert _tick_label(value) == text


@pytest.mark.parametrize(("low", "high"), [(0.012, 0.3), (0.5, 3.0), (4.0, 7.0), (1e-6, 1e3)])
def test_a_log_axis_has_labelled_ticks_within_its_limits(low, high):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.set_yscale("log")
    ax.set_ylim(low, high)
    _log_ticks(ax)
    inside = [v for v in ax.yaxis.get_major_locator()() if low <= v <= high]
    plt.close(fig)
    assert 2 <= len(inside) <= 12
    # the old figure's fault: a decade and a half with one labelled tick, none below 0.1
    if high / low < 1e3:
        assert min(inside) < low * math.sqrt(10)
