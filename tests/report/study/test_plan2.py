"""Plan 2 of the study (issue 26) on the tiny study (conftest's `tiny_run`): the search on seeds
of its own and held to its rule, the plausibility bound, the random path tuned whole, the paper's
FIC with friction for all four, computed torque beside the ranking, the structural numbers, the
page; and the incremental FIC's linear closed loop on its own."""

import math

import numpy as np
import pytest

from report.study import Study
from report.study.families import anchor
from report.study.fic_loop import incremental_radius, outside_linear_share
from report.study.page import page_path
from report.study.parts import INCREMENTAL_FIC
from report.study.plan import FRICTION, FRICTIONLESS_FIC, PLAUSIBLE_NOISE, Condition
from report.study.record import RECORD, load_study
from report.study.tables import study_tables
from report.study.tables_plan2 import reach


@pytest.mark.slow
def test_the_search_scores_on_its_own_seeds_disjoint_from_the_evaluations(tiny_run):
    result, _ = tiny_run
    study = result.study
    assert not set(study.search_seeds) & set(study.evaluation_seeds)
    searched = [e for e in result.evaluations if e.part == "search" or e.what == "search:confirm"]
    assert searched and all(e.seeds == list(study.search_seeds) for e in searched)
    others = [
        e for e in result.evaluations if e.part not in ("search", "rejected", "paper") and e.what != "search:confirm"
    ]
    assert others and all(not set(study.search_seeds) & set(e.seeds) for e in others)
    with pytest.raises(ValueError, match="search_seeds"):
        Study(search_seeds=(1000, 3000))


@pytest.mark.slow
def test_the_search_picks_by_its_rule_and_confirms_with_every_ga_seed(tiny_run):
    result, _ = tiny_run
    [picked] = [p for p in result.search if p["noise_std"] == result.operating_noise]
    assert sum(picked["diverged"].values()) == 0 and picked["rejected"] is None
    eligible = [p for p in result.search if not p["rejected"] and math.isfinite(p["distance"])]
    assert picked["distance"] == min(p["distance"] for p in eligible)
    # the operating point's own GA seeds at that σ, scored on the search seeds, none diverged
    assert picked["confirm_diverged"] is not None and not any(picked["confirm_diverged"].values())
    confirm = [e for e in result.evaluations if e.what == "search:confirm" and e.noise_std == result.operating_noise]
    assert {e.variant for e in confirm} == {"pid", "fic", "observer_pd", "model_based"}
    assert all(len(e.e_ms) == result.study.seeds_at(result.operating_noise, result.operating_noise) for e in confirm)


@pytest.mark.slow
def test_the_plausibility_bound_is_stated_and_applied(tiny_run):
    result, directory = tiny_run
    bound = result.study.plausible_noise
    assert bound == PLAUSIBLE_NOISE == 1e-2
    assert all(p["plausible"] == (p["noise_std"] <= bound) for p in result.search)
    assert anchor(result) == 1e-2 <= bound
    tables = {t.name: t for t in study_tables(result)}
    claims = tables["claims"]
    assert claims.headers[-1] == "verdict at σ = 0.01 (plausible)"
    assert all(row[-1] for row in claims.rows[:-1])  # every claim read at the anchor too
    for row in tables["magnitudes"].rows:
        assert row[-1] in ("within", "beyond", "nowhere")
    pid = [row for row in tables["magnitudes"].rows if row[0].startswith("PID e_MS")][0]
    at = reach(result, "pid", 55.0)
    assert pid[-1] == ("nowhere" if at is None else ("within" if at <= bound else "beyond"))
    page = page_path(directory).read_text()
    assert "plausibility bound" in page and "σ ≤ 1e-2 rad" in page


@pytest.mark.slow
def test_the_random_path_is_tuned_on_what_it_is_evaluated_on(tiny_run):
    result, _ = tiny_run
    random = {c: t for c, t in result.tuned.items() if c.path == "random" and c.part in ("random", "operating")}
    assert {c.noise_std for c in random} == {*result.study.random_noise, result.operating_noise}
    for tuned in random.values():
        for job in tuned.jobs:
            assert job.spec["scenario"]["duration"] == result.study.duration  # the evaluation's length
    assert Study().tuned_duration("random") is None
    whole = Study().spec(Condition(part="random", variant="pid", path="random", noise_std=1e-2), ga_seed=1)
    assert "duration" not in whole["scenario"]


@pytest.mark.slow
def test_the_papers_fic_is_tuned_with_friction_beside_the_other_three_on_one_plant(tiny_run):
    result, _ = tiny_run
    friction = {c: t for c, t in result.tuned.items() if c.part == "friction"}
    plants = {}
    for c, tuned in friction.items():
        for job in tuned.jobs:
            scenario = job.spec["scenario"]
            plants.setdefault(c.variant, set()).add(scenario["robot"]["b"])
            if job.spec["controller"] == "fic":
                assert scenario["fic_form"] == "incremental"
    assert plants.pop(FRICTIONLESS_FIC) == {0.0}
    assert set(plants) == {"pid_b100", "fic_incremental_b100", "observer_pd_b100", "model_based_b100"}
    assert all(b == {FRICTION} for b in plants.values())
    [same] = [e for e in result.evaluations if e.what == "frictionless" and e.variant == INCREMENTAL_FIC]
    assert same.changes["robot"]["b"] == 0.0
    claims = study_tables(result)[0]
    assert claims.rows[-1][0].startswith("the FIC beats PID on the spiral, the paper's FIC (incremental)")


@pytest.mark.slow
def test_computed_torque_is_tuned_beside_the_ranking_not_in_it(tiny_run):
    result, _ = tiny_run
    parts = {c.part for c in result.tuned if c.variant == "computed_torque"}
    assert parts == {"map", "operating"}
    tables = {t.name: t for t in study_tables(result)}
    assert not any("computed" in h for h in tables["ranking_map"].headers)
    assert len(tables["computed_torque"].rows) == len(result.study.map_noise) * 2 + len(result.study.paths)


@pytest.mark.slow
def test_the_record_keeps_the_structure_and_the_margins_of_every_shipped_gain_set(tiny_run):
    result, directory = tiny_run
    loaded, _ = load_study(directory / RECORD)
    assert loaded.study.plan == 2 and loaded.extras == result.extras
    shipped = [c for c in result.tuned if c.part in ("map", "random", "friction", "operating", "effort")]
    assert len(result.extras["margins"]) == len(shipped)
    for row in result.extras["fic_structure"]:
        assert row["rho_frictionless"] > 0 and row["rho_friction"] > 0
    for row in result.extras["fic_linear"]:
        assert 0.0 <= row["outside_share"] <= 1.0
        assert row["kp"] == pytest.approx(row["S_e"] * row["S_u"])


def test_the_committed_record_is_plan_2_at_the_papers_budget_with_its_own_search_seeds():
    from pathlib import Path

    result, _ = load_study(Path(__file__).resolve().parents[3] / "docs" / "results" / RECORD)
    study = result.study
    assert study.plan == 2 and study.generations == 20 and study.population == 100
    assert not set(study.search_seeds) & set(study.evaluation_seeds)
    for tuned in result.tuned.values():
        for job in tuned.jobs:
            assert job.spec["ga"]["generations"] == 20


GRID = [
    {"S_e": [10.0**a] * 6, "S_d": [10.0**b] * 6, "S_u": [10.0**c] * 6}
    for a in (0, 1, 2)
    for b in (-2, -1, 0)
    for c in (0, 1, 2)
]


def test_the_incremental_fics_linear_loop_cannot_be_stable_without_friction_and_can_with_it():
    """ρ ≥ 1 for every gain set of a wide grid on the frictionless plant (an integrator on an
    undamped inertia, marginal at best), below 1 with b = 100 for some."""
    without = np.array(incremental_radius(GRID, 0.0, duration=0.5))
    with_friction = np.array(incremental_radius(GRID, FRICTION, duration=0.5))
    assert np.all(without >= 1.0 - 1e-12)
    assert np.any(with_friction < 1.0)
    stable = int(np.argmin(with_friction))
    assert with_friction[stable] < 1.0 <= without[stable]  # the same gains: friction makes the difference


def test_a_positional_fic_inside_or_outside_its_linear_region():
    spec = {"controller": "fic", "scenario": {"trajectory": "spiral"}}
    where = dict(path="spiral", noise_std=1e-3, seed=1000, duration=0.2)
    small = {"S_e": [1.0] * 6, "S_d": [1e-3] * 6, "S_u": [1e5] * 6}
    assert outside_linear_share(spec, small, **where) == 0.0
    large = {"S_e": [1e4] * 6, "S_d": [1.0] * 6, "S_u": [100.0] * 6}
    assert outside_linear_share(spec, large, **where) > 0.9
