"""A tiny study (conftest's `tiny_run`): its record holds every job and evaluation, every number of
its tables is recomputed from the stored gains, and run again it tunes nothing."""

import math

import numpy as np
import pytest

from report.study import JobCache, ProcessTuning, run_study
from report.study.conditions import widened_box
from report.study.evaluate import REPRODUCES_TO, end_effector_errors, rerun, running_rms
from report.study.findings import paper_order
from report.study.jobs import spec_key, tune_specs
from report.study.output import to_markdown
from report.study.paper import TABLE_4
from report.study.plan import Condition, Study
from report.study.record import RECORD, load_study
from report.study.records import EndEffector, Evaluation, Job
from report.study.run import distance
from report.study.tables import study_tables
from report.tuning import LocalTuning
from sim.engines.rounding import fingerprint


@pytest.mark.slow
def test_every_evaluation_is_recomputed_from_the_stored_gains(tiny_run):
    _, directory = tiny_run
    loaded, record = load_study(directory / RECORD)
    assert record["rounding"] == fingerprint()  # where it ran: its evaluations compare bit for bit here
    jobs = {job["result"]["spec_hash"]: Job.from_json(job) for job in record["jobs"]}
    kinds = set()
    for entry in loaded.evaluations:
        kinds.add(entry.what.split(":")[0])
        if isinstance(entry, EndEffector):  # the shipped gains' error, one run per seed
            [job] = [jobs[h] for h in entry.jobs]
            rms = []
            for seed in entry.seeds:
                t, error = end_effector_errors(
                    job.spec,
                    job.gains,
                    path=entry.path,
                    noise_std=entry.noise_std,
                    seed=seed,
                    duration=entry.duration,
                )
                rms.append(float(np.sqrt(np.mean(error**2))))
            assert rms == pytest.approx(entry.ee_rms, rel=REPRODUCES_TO)
            continue
        fresh = rerun(entry, jobs)
        for row, stored in zip(fresh.e_ms, entry.e_ms, strict=True):
            assert [math.inf if v is None else v for v in row] == pytest.approx(
                [math.inf if v is None else v for v in stored], rel=REPRODUCES_TO
            )
    assert kinds == {"tuned", "paper", "ablation", "sensitivity", "end_effector", "search", "frictionless"}


@pytest.mark.slow
def test_every_run_of_the_tiny_study_goes_through_the_reports_evaluator(tiny_run, tiny_evaluator):
    """The study asks the same `Evaluator` as the quick campaign for every run: the evaluations in
    batches, the end-effector errors and the figures' curves one run at a time."""
    result, _ = tiny_run
    batched = sum(len(e.e_ms) * len(e.seeds) for e in result.evaluations if isinstance(e, Evaluation))
    end_effector = sum(len(e.seeds) for e in result.evaluations if isinstance(e, EndEffector))
    curves = sum(len(variants) for variants in result.curves.values())
    linear = len(result.extras["fic_linear"])  # one run each, with its series
    assert tiny_evaluator.batched == batched > 0
    assert tiny_evaluator.single == end_effector + curves + linear > 0


@pytest.mark.slow
def test_the_tables_are_computed_again_from_the_record_alone(tiny_run):
    result, directory = tiny_run
    loaded, record = load_study(directory / RECORD)
    assert record["command"] == "hexarot-tune compare --full (tiny)"
    for table in study_tables(loaded):
        assert (directory / f"{table.name}.md").read_text() == to_markdown(table)
    assert [to_markdown(t) for t in study_tables(result)] == [to_markdown(t) for t in study_tables(loaded)]


@pytest.mark.slow
def test_evaluation_seeds_are_neither_tuning_nor_validation_seeds(tiny_run):
    result, _ = tiny_run
    evaluation = set(result.study.evaluation_seeds)
    for tuned in result.tuned.values():
        for job in tuned.jobs:
            assert not evaluation & set(job.spec["robust"]["noise_seeds"])
            assert not evaluation & set(job.spec["validation"]["noise_seeds"])
            path = job.spec["scenario"]["trajectory"]
            assert job.spec["robust"]["noise_seeds"] == list(result.study.tuned_seeds(path))
    with pytest.raises(ValueError, match="disjoint"):
        Study(tuning_seeds=(0, 1), evaluation_seeds=(1, 2))


@pytest.mark.slow
def test_each_condition_has_its_ga_seeds_and_the_operating_point_and_focus_noise_more(tiny_run):
    result, _ = tiny_run
    study = result.study
    for condition, tuned in result.tuned.items():
        if condition.part == "search":
            want = 1
        elif condition.part in ("effort", "sensitivity"):
            want = study.ga_seeds
        else:  # five (here three) at σ = 1e-3 and at the operating point, the fewer elsewhere
            focus = condition.noise_std in study.focus_noise or condition.noise_std == result.operating_noise
            want = study.ga_seeds_operating if focus else study.ga_seeds
        assert [job.spec["ga"]["seed"] for job in tuned.jobs] == list(range(1, want + 1)), condition
    assert study.seeds_at(1e-2) == study.ga_seeds < study.seeds_at(1e-3) == study.seeds_at(0.2, 0.2)
    parts = {c.part for c in result.tuned} - {"rejected"}
    assert parts == {"map", "search", "operating", "effort", "sensitivity", "random", "friction"}
    effort = [c for c in result.tuned if c.part == "effort"]
    assert all(c.torque_rms_max == result.effort_limit for c in effort)


@pytest.mark.slow
def test_the_operating_point_is_the_searched_noise_nearest_the_papers(tiny_run):
    result, _ = tiny_run
    best = min(result.search, key=lambda row: row["distance"])
    assert result.operating_noise == best["noise_std"]
    assert len(result.search) > len(result.study.search_noise)  # the refinement added points


@pytest.mark.slow
def test_run_again_it_tunes_nothing_and_gives_the_same_numbers(tiny_run, tiny_plan, tiny_cache):
    result, _ = tiny_run

    class Refuses:
        def tune(self, specs, *, on_done=None):
            raise AssertionError(f"asked to tune {len(specs)} jobs that are in the cache")

    again = run_study(tiny_plan, backend=Refuses(), cache=JobCache(tiny_cache), log=lambda line: None)
    assert again.evaluations == result.evaluations
    assert again.operating_noise == result.operating_noise


@pytest.mark.slow
def test_worker_processes_tune_exactly_as_this_process(tmp_path):
    plan = Study(population=6, generations=2, duration=0.05)
    specs = [
        plan.spec(Condition(part="map", variant=k, path="spiral", noise_std=1e-3), ga_seed=1) for k in ("pid", "fic")
    ]
    here = tune_specs(specs, backend=LocalTuning(), cache=JobCache(None), log=lambda line: None, what="here")
    cache = JobCache(tmp_path)
    there = tune_specs(specs, backend=ProcessTuning(2), cache=cache, log=lambda line: None, what="there")
    for a, b in zip(here, there, strict=True):
        assert a.result == b.result
        assert [row["best_cost"] for row in a.history] == [row["best_cost"] for row in b.history]
    assert sorted(p.stem for p in tmp_path.glob("*.json")) == sorted(spec_key(s) for s in specs)


def _job(gains, bounds, at_bound):
    return Job(spec={"bounds": bounds}, history=[], result={"gains": gains, "at_bound": at_bound})


def test_a_box_widens_at_the_bound_most_ga_seeds_end_at():
    plan = Study(widen_decades=1.0)
    bounds = {"K_P": [3.0, 5.0], "K_D": [1.0, 3.0]}
    high = _job({"K_P": [1e5] * 6, "K_D": [100.0] * 6}, bounds, ["K_P"])
    low = _job({"K_P": [1e4] * 6, "K_D": [10.0] * 6}, bounds, ["K_D"])
    inside = _job({"K_P": [1e4] * 6, "K_D": [100.0] * 6}, bounds, [])
    assert widened_box(plan, [high]) == {"K_P": [3.0, 6.0], "K_D": [1.0, 3.0]}
    assert widened_box(plan, [high, high, low]) == {"K_P": [3.0, 6.0], "K_D": [1.0, 3.0]}
    assert widened_box(plan, [low, low, high]) == {"K_P": [3.0, 5.0], "K_D": [0.0, 3.0]}
    assert widened_box(plan, [high, low, inside]) is None  # one seed at a bound: the GA's luck
    assert widened_box(plan, [inside]) is None


def test_distance_is_zero_at_the_papers_figures_and_grows_with_the_log_ratio():
    paper = {"pid": 55.0, "fic": 20.0, "observer_pd": 12.0, "model_based": 4.0}
    assert distance(paper) == 0.0
    assert distance({k: v / 10 for k, v in paper.items()}) == pytest.approx(1.0)
    assert distance({**paper, "model_based": 7.0}) == 0.0  # the paper's other figure
    assert distance({**paper, "pid": math.inf}) == math.inf


def test_the_papers_ranking_holds_in_full_in_part_or_not():
    assert paper_order(["model_based", "observer_pd", "fic", "pid"]) == "holds"
    assert paper_order(["model_based", "fic", "observer_pd", "pid"]) == "partly"
    assert paper_order(["pid", "model_based", "observer_pd", "fic"]) == "no"


def test_running_rms_is_the_rms_over_the_window():
    t = np.arange(10) * 0.1
    error = np.arange(10.0)
    rms = running_rms(t, error, 0.3)
    assert rms[5] == pytest.approx(np.sqrt(np.mean(error[3:6] ** 2)))
    assert rms[0] == 0.0 and rms[1] == pytest.approx(np.sqrt(0.5))
    error[7] = np.nan
    assert np.isnan(running_rms(t, error, 0.3)[8])


def test_the_papers_gains_are_table_4s_pattern():
    for gains in TABLE_4.values():
        for values in gains.values():
            assert values == values[::-1]  # [a, b, c, c, b, a]
    assert TABLE_4["pid"]["K_P"][:3] == [1e5, 1e6, 2e5]
    assert TABLE_4["observer_pd"]["L_D"][:3] == pytest.approx([0.02, 0.08, 0.05])
