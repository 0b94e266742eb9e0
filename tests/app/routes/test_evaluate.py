"""POST /evaluate: the figures of sim.evaluate for one set of gains, exactly, and its bounds."""

from __future__ import annotations

import math

import pytest

import sim
import workers
from tests.helpers.jobs import ENGINE
from tests.helpers.service import SPEC, make_client, run_jobs
from workers.tuning.tuner import Tuner

GAINS = {"K_P": [1e5] * 6, "K_D": [1e3] * 6, "L_P": [3e5] * 6, "L_D": [1e3] * 6}
SCENARIO = {"duration": 0.3, "engine": ENGINE}


def _direct(controller, scenario, gains, **kwargs):
    spec = workers.JobSpec(controller=controller, scenario=scenario)
    return sim.evaluate(Tuner(workers.validate_spec(spec)).scenario, gains, **kwargs)


def test_the_answer_is_sim_evaluate_exactly(sqlite_client):
    response = sqlite_client.post("/evaluate", json={"scenario": SCENARIO, "gains": GAINS})
    assert response.status_code == 200, response.text
    body = response.json()
    direct = _direct("model_based", SCENARIO, GAINS)
    assert body["cost"] == direct.cost[0]
    assert body["e_ms"] == direct.e_ms[0]
    assert body["diverged"] is bool(direct.diverged[0]) is False
    assert body["torque_peak"] == direct.torque_peak[0].tolist()
    assert body["torque_rms"] == direct.torque_rms[0].tolist()
    assert body["engine"] == ENGINE and body["series"] is None


def test_a_jobs_best_gains_reproduce_its_best_cost(sqlite_client):
    """What `hexarot-tune verify` does: POST the job's scenario and best gains, compare."""
    job = sqlite_client.post("/jobs", json=SPEC).json()
    run_jobs(sqlite_client)
    job = sqlite_client.get(f"/jobs/{job['id']}").json()
    spec, result = job["spec"], job["result"]
    body = {"controller": spec["controller"], "scenario": spec["scenario"], "gains": result["gains"]}
    answer = sqlite_client.post("/evaluate", json=body).json()
    assert answer["cost"] == result["cost"] and answer["e_ms"] == result["e_ms"]
    assert answer["torque_peak"] == result["torque_peak"]


def test_the_series(sqlite_client):
    response = sqlite_client.post("/evaluate", params={"series": "true"}, json={"scenario": SCENARIO, "gains": GAINS})
    series = response.json()["series"]
    direct = _direct("model_based", SCENARIO, GAINS, series=True).series
    assert series["t"] == direct.t.tolist() and len(series["t"]) == 300
    for name in ("X", "X_ref", "psi", "psi_ref", "tau"):
        assert series[name] == direct[name][:, 0, :].tolist(), name


def test_a_diverging_run_has_null_where_json_has_no_number(sqlite_client):
    gains = {"K_P": [1e12] * 6, "K_I": [0.0] * 6, "K_D": [0.0] * 6}  # a proportional gain far too high
    scenario = {"engine": ENGINE, "duration": 2.0}
    body = {"controller": "pid", "scenario": scenario, "gains": gains}
    response = sqlite_client.post("/evaluate", params={"series": "true"}, json=body)
    assert response.status_code == 200 and "NaN" not in response.text and "Infinity" not in response.text
    answer = response.json()
    assert answer["diverged"] is True and answer["e_ms"] is None and math.isfinite(answer["cost"])
    assert answer["cost"] == _direct("pid", scenario, gains).cost[0]
    assert answer["series"]["X"][-1] == [None] * 6  # after the divergence


@pytest.mark.parametrize(
    ("body", "loc"),
    [
        ({"gains": {**GAINS, "K_I": [1.0] * 6}}, ["body", "gains", "K_I"]),  # not a gain of model_based
        ({"gains": {"K_P": [1.0] * 6}}, ["body", "gains", "K_D"]),  # missing
        ({"gains": {**GAINS, "K_P": [1.0] * 5}}, ["body", "gains", "K_P"]),
        ({"gains": {**GAINS, "K_P": [-1.0] * 6}}, ["body", "gains", "K_P", 0]),
        ({"gains": {**GAINS, "K_P": [True] * 6}}, ["body", "gains", "K_P", 0]),  # a boolean is not a number
        ({"gains": GAINS, "scenario": {"trajectory_params": {"radius": 0.5}}}, ["body", "scenario", "trajectory"]),
        ({"gains": GAINS, "scenario": {"duration": 0.0005}}, ["body", "scenario", "duration"]),
        ({"gains": GAINS, "controller": "lqr"}, ["body", "controller"]),
        ({"scenario": SCENARIO}, ["body", "gains"]),
    ],
)
def test_bad_requests_are_422_naming_the_field(sqlite_client, body, loc):
    response = sqlite_client.post("/evaluate", json={"scenario": SCENARIO, **body})
    assert response.status_code == 422, response.text
    assert loc in [error["loc"] for error in response.json()["detail"]], response.json()


def test_the_work_is_bounded(sqlite_url):
    with make_client(sqlite_url, evaluate_max_samples=1000, evaluate_max_series_samples=200) as client:
        body = {"gains": GAINS, "scenario": {**SCENARIO, "duration": 1.5}}
        long = client.post("/evaluate", json=body)
        assert long.status_code == 422 and "HEXAROT_EVALUATE_MAX_SAMPLES" in long.text
        # a path whose length only its trajectory knows is counted once built
        whole = client.post("/evaluate", json={"gains": GAINS, "scenario": {"engine": ENGINE}})  # 2 s spiral
        assert whole.status_code == 422 and "2000 samples" in whole.text
        series = client.post("/evaluate", params={"series": True}, json={"gains": GAINS, "scenario": SCENARIO})
        assert series.status_code == 422 and "HEXAROT_EVALUATE_MAX_SERIES_SAMPLES" in series.text
        assert client.post("/evaluate", json={"gains": GAINS, "scenario": SCENARIO}).status_code == 200


def test_a_scenario_a_job_may_not_run_is_refused_before_it_is_built(sqlite_client):
    path = {"trajectory": "random", "trajectory_params": {"duration": 1e6}}
    response = sqlite_client.post("/evaluate", json={"gains": GAINS, "scenario": path})
    assert response.status_code == 422 and "at most 60 s" in response.text


def test_effort_and_saturation_are_sim_evaluates(sqlite_client):
    for torque_ref in (None, 800.0):
        body = {"scenario": SCENARIO, "gains": GAINS, **({"torque_ref": torque_ref} if torque_ref else {})}
        answer = sqlite_client.post("/evaluate", json=body).json()
        scenario = sim.Scenario(controller="model_based", duration=0.3, engine=ENGINE, torque_ref=torque_ref)
        direct = sim.evaluate(scenario, GAINS)
        assert answer["effort"] == direct.effort[0] > 0 and answer["saturation"] == direct.saturation[0]
    default = sqlite_client.post("/evaluate", json={"scenario": SCENARIO, "gains": GAINS}).json()
    # E is the mean squared torque over τ_ref²: τ_ref 800 N·m instead of τ_max = 2000 N·m scales it by 2.5²
    assert answer["effort"] == pytest.approx(default["effort"] * 2.5**2, rel=1e-12)
    bad = sqlite_client.post("/evaluate", json={"scenario": SCENARIO, "gains": GAINS, "torque_ref": 0})
    assert bad.status_code == 422 and ["body", "torque_ref"] in [e["loc"] for e in bad.json()["detail"]]


def test_a_diverged_run_has_no_effort(sqlite_client):
    gains = {"K_P": [1e12] * 6, "K_I": [0.0] * 6, "K_D": [0.0] * 6}
    answer = sqlite_client.post("/evaluate", json={"controller": "pid", "scenario": {"engine": ENGINE}, "gains": gains})
    assert answer.json()["diverged"] is True and answer.json()["effort"] is None
    assert 0.0 <= answer.json()["saturation"] <= 1.0
