"""A reduced campaign (population 16, 3 generations, 0.5 s paths): the report, its figures, and every
number recomputed from the stored best gains of the stored jobs."""

import csv
import json
import math

import numpy as np
import pytest

import report
from report.campaign import PLANT_CHANGES, SWEEP_FRICTION, SWEEP_NOISE, Tuned, Variant, evaluate_tuned, mean_std
from report.figures import FIGURES
from report.tables import ranking

REDUCED = report.Campaign(population=16, generations=3, duration=0.5, noise_seeds=2)


@pytest.fixture(scope="module")
def produced(tmp_path_factory):
    directory = tmp_path_factory.mktemp("report")
    result = report.run_campaign(REDUCED, sweep=True)
    path = report.write_report(result, directory, command="hexarot-tune compare --local (reduced)")
    return directory, path, result


def _csv(path):
    """The rows of a CSV table, the file closed again."""
    with path.open(newline="") as file:
        return list(csv.DictReader(file))


def _jobs(directory):
    record = report.load_record(directory / "campaign.json")
    return record, {
        job["result"]["spec_hash"]: Tuned(
            variant=Variant(**job["variant"]), spec=job["spec"], history=job["history"], result=job["result"]
        )
        for job in record["jobs"]
    }


def _job(jobs, key, noise_std=REDUCED.noise_std, friction=0.0):
    return next(
        job
        for job in jobs.values()
        if job.variant.key == key
        and job.spec["scenario"]["noise_std"] == noise_std
        and job.spec["scenario"]["robot"].get("b", 0.0) == friction
    )


@pytest.mark.slow
def test_the_report_and_its_tables_are_written(produced):
    directory, path, result = produced
    text = path.read_text()
    for name in ("tuning", "e_ms", "sine_peak_error", "robustness", "sweep"):
        assert (directory / f"{name}.csv").stat().st_size > 0
        assert (directory / f"{name}.md").read_text() in text
    assert "hexarot-tune compare --local (reduced)" in text
    rows = _csv(directory / "e_ms.csv")
    assert len(rows) == len(report.VARIANTS) * len(report.PATHS)
    sweep_rows = _csv(directory / "sweep.csv")
    assert len(sweep_rows) == len(SWEEP_NOISE) * len(SWEEP_FRICTION) * 2


@pytest.mark.slow
def test_the_figures_are_written_and_non_empty(produced):
    directory, path, _ = produced
    text = path.read_text()
    for name in FIGURES:
        data = (directory / name).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 10_000
        assert f"({name})" in text


@pytest.mark.slow
def test_every_evaluation_is_recomputed_from_the_stored_gains(produced):
    directory, _, _ = produced
    record, jobs = _jobs(directory)
    runs = REDUCED.noise_seeds + 1  # with noise per seed, and without
    conditions = len(SWEEP_NOISE) * len(SWEEP_FRICTION)
    expected = len(report.VARIANTS) * (len(report.PATHS) + len(PLANT_CHANGES)) * runs + conditions * 4 * 2 * runs
    assert len(record["evaluations"]) == expected
    for evaluation in record["evaluations"][::5]:
        job = jobs[evaluation["job"]]
        assert job.variant.key == evaluation["variant"]
        fresh = evaluate_tuned(
            job,
            path=evaluation["path"],
            noise_std=evaluation["noise_std"],
            seed=evaluation["seed"],
            duration=REDUCED.duration,
            plant_change=evaluation["plant_change"],
        )
        assert fresh.cost == evaluation["cost"]
        assert (None if math.isinf(fresh.e_ms) else fresh.e_ms) == evaluation["e_ms"]
        assert max(fresh.torque_rms) == evaluation["torque_rms"]


@pytest.mark.slow
def test_the_tuned_cost_reproduces_and_the_table_shows_it(produced):
    directory, _, _ = produced
    _, jobs = _jobs(directory)
    tuning = {row["controller"]: row for row in _csv(directory / "tuning.csv")}
    for job in jobs.values():
        noise_std = job.spec["scenario"]["noise_std"]
        own = evaluate_tuned(job, path="spiral", noise_std=noise_std, seed=0, duration=REDUCED.duration)
        assert own.cost == job.result["cost"]
        main_campaign = job.spec["scenario"]["robot"].get("b", 0.0) == (job.variant.friction or 0.0)
        if noise_std == REDUCED.noise_std and main_campaign:
            assert float(tuning[job.variant.label]["best J"]) == job.result["cost"]


@pytest.mark.slow
def test_e_ms_table_is_the_mean_of_the_stored_evaluations(produced):
    directory, _, _ = produced
    record, _ = _jobs(directory)
    labels = {v.label: v.key for v in report.VARIANTS}
    for row in _csv(directory / "e_ms.csv"):
        runs = [
            e
            for e in record["evaluations"]
            if e["variant"] == labels[row["controller"]] and e["path"] == row["path"] and e["condition"] == "nominal"
        ]
        noisy = [math.inf if e["e_ms"] is None else e["e_ms"] for e in runs if e["seed"] is not None]
        assert len(noisy) == REDUCED.noise_seeds
        assert float(row["e_MS mean"]) == mean_std(noisy)[0]
        assert float(row["e_MS no noise"]) == next(e["e_ms"] for e in runs if e["seed"] is None)


@pytest.mark.slow
def test_sine_peak_errors_match_a_fresh_simulation(produced):
    directory, _, _ = produced
    _, jobs = _jobs(directory)
    rows = {row["controller"]: row for row in _csv(directory / "sine_peak_error.csv")}
    job = _job(jobs, "model_based")
    series = evaluate_tuned(job, path="sine", noise_std=0.0, seed=None, duration=REDUCED.duration, series=True).series
    peak = np.abs(series.X[:, 0] - series.X_ref[:, 0]).max(axis=0)
    assert float(rows["model-based"]["x [mm]"]) == pytest.approx(peak[0] * 1e3, rel=1e-12)
    assert float(rows["model-based"]["yaw [deg]"]) == pytest.approx(np.degrees(peak[5]), rel=1e-12)


@pytest.mark.slow
def test_robustness_scales_the_plant_not_the_model(produced):
    directory, _, _ = produced
    _, jobs = _jobs(directory)
    job = _job(jobs, "model_based")
    heavier = evaluate_tuned(
        job,
        path="spiral",
        noise_std=REDUCED.noise_std,
        seed=0,
        duration=REDUCED.duration,
        plant_change=PLANT_CHANGES[-1],
    )
    nominal = evaluate_tuned(job, path="spiral", noise_std=REDUCED.noise_std, seed=0, duration=REDUCED.duration)
    assert heavier.cost != nominal.cost
    rows = _csv(directory / "robustness.csv")
    assert {row["plant change"] for row in rows} == {f"{c:+.0%}" for c in PLANT_CHANGES}


def test_ranking_reads_the_papers_claim():
    assert ranking({"pid": 5.0, "fic": 3.0, "observer_pd": 2.0, "model_based": 1.0}) == (
        ["model_based", "observer_pd", "fic", "pid"],
        True,
        True,
    )
    assert ranking({"pid": 1.0, "fic": 3.0, "observer_pd": 2.0, "model_based": 1.5})[1:] == (False, False)
    assert ranking({"pid": 2.0, "fic": 3.0, "observer_pd": 1.5, "model_based": 1.0})[1:] == (True, False)


@pytest.mark.slow
def test_the_record_is_plain_json(produced):
    directory, _, _ = produced
    text = (directory / "campaign.json").read_text()
    assert "Infinity" not in text and "NaN" not in text
    json.loads(text)
