"""docs/model.md's margin tables are `report.margins`' output, and the nonlinear plant turns unstable where
the margins say: the loop-gain factor within 10 % of k_max and one sample past the delay margin, for
each controller's shipped gains of a default job at its limiting pose held."""

from __future__ import annotations

import numpy as np
import pytest

import sim
from report import margins
from sim.engines.rounding import fingerprint
from sim.margins import boundary
from sim.margins.report import prepare
from sim.margins.stability import spectral_radius

pytestmark = pytest.mark.slow  # the nonlinear bisections: about two minutes on two cores


@pytest.fixture(scope="module")
def jobs():
    return margins.default_jobs()


@pytest.fixture(scope="module")
def rows(jobs):
    return {row["controller"]: row for row in margins.boundary_rows(jobs)}


def test_every_controller_has_shipped_gains_of_a_default_job(jobs):
    assert list(jobs) == list(sim.names.CONTROLLERS)
    for name, job in jobs.items():
        assert job.scenario.controller == name and job.scenario.noise_std == margins.DEFAULT_NOISE
        assert job.scenario.reference.name == "spiral"


@pytest.mark.parametrize("name", sim.names.CONTROLLERS)
def test_the_plant_turns_unstable_within_ten_percent_of_k_max(rows, name):
    row = rows[name]
    assert row["k_max"] is not None
    assert abs(row["k_held"] / row["k_max"] - 1.0) <= 0.10


@pytest.mark.parametrize("name", sim.names.CONTROLLERS)
def test_the_plant_turns_unstable_one_sample_past_the_delay_margin(rows, name):
    row = rows[name]
    # the long run: stable with the margin's extra delay, unstable with one more
    assert not row["long_at_margin"] and row["long_past_margin"]
    if name == "computed_torque":
        # 3 s cannot tell here (sim.margins.boundary.LONG_DURATION): the 3 s run calls margin + 1 stable
        assert row["delay_held"] == row["delay_margin"] + 2
    else:
        assert row["delay_held"] == row["delay_margin"] + 1


def test_why_three_seconds_cannot_tell_computed_torque_s_delay(jobs, rows):
    job, row = jobs["computed_torque"], rows["computed_torque"]
    _, plant, loop, _ = prepare(None, job.scenario, "computed_torque", job.gains, 0.1)
    at = int(np.flatnonzero(np.isclose(plant.times, row["delay_time"]))[0])
    radii = np.sort(np.abs(np.linalg.eigvals(loop.closed(1.0, row["delay_margin"] + 1)[0, at])))[::-1]
    assert 1.0 < radii[0] < 1.0002  # ρ = 1.0001: growth by 1.4 over 3 s
    assert radii[2] > 0.9997  # a neighbour (each a pair) that decays nearly as slowly
    assert abs(spectral_radius(loop, 1.0, row["delay_margin"] + 1)[0, at] - radii[0]) < 1e-12


def test_the_docs_margin_table_is_generated():
    text = margins.MODEL.read_text()
    assert margins.between(text, "margins") == margins._margins_table(margins.margin_rows())


def test_the_docs_boundary_table_is_generated(rows):
    table = margins.between(margins.MODEL.read_text(), "boundary")
    recorded = margins.recorded_rounding(table)
    assert recorded is not None
    if recorded != fingerprint():
        pytest.skip(
            f"docs/model.md's boundary table was computed where the engine rounds as {recorded}, here {fingerprint()}"
        )
    assert table == margins._boundary_table(list(rows.values()))


def test_the_docs_state_the_check_s_constants():
    text = " ".join(margins.MODEL.read_text().split())
    assert boundary.CANDIDATES == 8 and "eight candidates per step" in text
    assert f"to {100 * boundary.TOLERANCE:g} %" in text
    assert f"past {boundary.GROWN:g} times the offset" in text
    assert f"last second of {boundary.HELD_DURATION:g} s" in text
    assert f"over {boundary.LONG_DURATION:g} s" in text
    assert np.abs(boundary.OFFSET).max() == 1e-4 and "started 1e-4 rad away" in text


def test_the_paper_s_pid_is_held_by_the_torque_limit():
    job = margins._paper()["pid"]
    population = {name: np.asarray(value, dtype=float)[None] for name, value in job.gains.items()}
    plain, _ = boundary._probe(job.scenario)  # noise off, no torque limit
    free, clipped = sim.evaluate_scenarios([plain, plain.replace(robot=job.scenario.robot)], population)
    assert free.diverged[0] and free.diverged_at[0] < 100  # within 0.1 s
    assert not clipped.diverged[0]
    (linear,) = sim.margins.loop_margins(None, job.scenario, "pid", job.gains)
    assert not linear["stable"]
