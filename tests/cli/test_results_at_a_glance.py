"""Results an engineer can read at a glance, from the CLI against the real service in this process:
an infeasible job and a saturated one say so in `list`, `watch`, `history`, `status` and `result`;
a job without constraints says so; `result` of three ids side by side; a pareto job's knee and
ends; and `simulate` of an exported gains file reproduces the job's cost, effort and validation
cost to 1e-9.
"""

from __future__ import annotations

import json
import tomllib

import pytest
from fastapi.testclient import TestClient

from app.api.main import create_app
from app.api.settings import ApiSettings
from app.cli import options
from app.cli.check import relative_difference
from app.cli.client import Client
from app.cli.render import scenario_labels
from tests.helpers.jobs import ENGINE
from workers.runtime.worker import Worker
from workers.settings import Settings
from workers.spec.verdicts import SATURATED_SHARE

pytestmark = pytest.mark.filterwarnings("ignore:You should not use the .timeout. argument")

QUEUE = {"lease_seconds": 5.0, "heartbeat_seconds": 0.5, "poll_seconds": 0.05}
SMALL = ["--population", "8", "--generations", "3", "--duration", "0.4", "--seed", "4", "--engine", ENGINE]


@pytest.fixture(scope="module")
def jobs(tmp_path_factory):
    """The app on a fresh store and five finished jobs: {name: id} (unconstrained, infeasible, saturated,
    too heavy, pareto),
    and a function that runs the CLI on that app."""
    folder = tmp_path_factory.mktemp("glance")
    url = f"sqlite:///{folder / 'jobs.db'}"
    weak, heavy = folder / "weak.toml", folder / "heavy.toml"
    weak.write_text("[robot]\ntau_max = 200.0\n")
    heavy.write_text("m_p = 3000.0\n")
    from typer.testing import CliRunner

    import app.cli as cli

    runner = CliRunner()
    with TestClient(create_app(ApiSettings(database_url=url, events_poll_seconds=0.05, **QUEUE))) as http:
        mp = pytest.MonkeyPatch()
        mp.setattr(options, "connect", lambda _url, token: Client(url=str(http.base_url), token=token, http=http))
        mp.setattr(Client, "close", lambda self: None)  # the TestClient outlives each command

        def run(*args: str):
            return runner.invoke(cli.app, list(args), catch_exceptions=False)

        submissions = {
            "plain": [],
            "infeasible": ["--torque-rms-max", "1"],  # no gains hold the platform with 1 N·m RMS
            "saturated": ["--robot", str(weak)],  # a robot too weak for the spiral
            "heavy": ["--robot", str(heavy)],  # a platform too heavy for it
            "pareto": ["--objective", "pareto", "--population", "12"],
        }
        ids = {}
        for name, extra in submissions.items():
            done = run("submit", *SMALL, *extra, "-q")
            assert done.exit_code == 0, done.output
            ids[name] = int(done.stdout)
        store = http.app.state.store
        assert Worker(store, settings=Settings(database_url=url, **QUEUE), name="glance").run(once=True) == 5
        yield ids, run
        mp.undo()


def _list_status(run) -> dict[int, str]:
    lines = run("list").stdout.splitlines()
    rows = [[cell.strip() for cell in line.strip("│").split("│")] for line in lines if line.startswith("│")]
    return {int(row[0]): row[1] for row in rows}


def test_list_marks_the_infeasible_and_the_saturated_job(jobs):
    ids, run = jobs
    shown = _list_status(run)
    assert shown[ids["plain"]] == "succeeded"
    assert shown[ids["infeasible"]] == "succeeded · infeasible"
    assert shown[ids["saturated"]] == "succeeded · saturated"
    assert shown[ids["heavy"]] == "succeeded · saturated · cannot follow"


def test_watch_says_whether_a_feasible_point_exists(jobs):
    ids, run = jobs
    watched = run("watch", str(ids["infeasible"]))
    assert watched.exit_code == 0, watched.output
    assert "best J" in watched.stderr and "(no feasible point yet)" in watched.stderr
    outcome = watched.stdout.strip().splitlines()[0]
    assert outcome.startswith(f"job {ids['infeasible']} succeeded · infeasible: best J ")
    assert "NOT feasible: torque_rms_max 1: missed by " in outcome
    plain = run("watch", str(ids["plain"]))
    assert "feasible" not in plain.stderr and "feasible" not in plain.stdout  # nothing to say without constraints


def test_watch_and_result_show_the_warnings_of_a_saturated_job(jobs):
    ids, run = jobs
    job = json.loads(run("status", str(ids["saturated"]), "--json").stdout)
    assert job["result"]["saturation"] > SATURATED_SHARE
    assert [warning["code"] for warning in job["warnings"]] == ["torque_above_max", "saturated"]  # submission's first
    watched = run("watch", str(ids["saturated"])).stdout
    assert f"job {ids['saturated']} succeeded · saturated:" in watched
    shown = run("result", str(ids["saturated"])).stdout
    for text in (watched, shown):
        assert "warning (saturated): the best gains' torque is clipped at tau_max on 100 % of the samples" in text
    assert "torque SATURATED" in shown
    heavy = run("result", str(ids["heavy"])).stdout
    assert "warning (cannot_follow): the robot does not follow its path" in heavy


def test_history_has_a_feasibility_column_for_a_constrained_job(jobs):
    ids, run = jobs
    shown = run("history", str(ids["infeasible"])).stdout
    assert "no feasible best yet" in shown
    header = next(line for line in shown.splitlines() if "generation" in line and "best J" in line)
    assert "feasible" in header
    rows = [line for line in shown.splitlines() if line.startswith("│")]
    assert len(rows) == 3 and all("│       no │" in row or " no " in row for row in rows)
    rows_json = json.loads(run("history", str(ids["infeasible"]), "--json").stdout)
    assert [row["feasible"] for row in rows_json] == [False, False, False]
    assert "feasible" not in run("history", str(ids["plain"])).stdout


def test_result_and_status_say_what_the_job_was_tuned_for(jobs):
    ids, run = jobs
    plain = run("result", str(ids["plain"])).stdout
    assert f"job {ids['plain']} succeeded:" in plain
    assert "tuned for: no constraints; one scenario (noise seed 0)" in plain
    assert "feasible (no constraints)" in plain
    infeasible = run("result", str(ids["infeasible"])).stdout
    assert f"job {ids['infeasible']} succeeded · infeasible:" in infeasible
    assert "tuned for: torque_rms_max ≤ 1 N·m" in infeasible and "NOT feasible" in infeasible
    status = run("status", str(ids["infeasible"])).stdout
    assert f"job {ids['infeasible']}: succeeded · infeasible" in status
    assert "goals     eq12 + constraints; torque_rms_max ≤ 1 N·m; one scenario" in status


def test_result_of_three_jobs_side_by_side(jobs):
    ids, run = jobs
    chosen = [ids["plain"], ids["infeasible"], ids["saturated"]]
    shown = run("result", *map(str, chosen))
    assert shown.exit_code == 0, shown.output
    lines = shown.stdout.splitlines()
    assert lines[0].strip() == "3 jobs side by side (≠: the row differs between them)"
    header = next(line for line in lines if "job " in line and "┃" in line)
    assert [f"job {i}" in header for i in chosen] == [True] * 3

    def row(label: str) -> list[str]:
        found = next(line for line in lines if f" {label} " in line)
        return [cell.strip() for cell in found.strip("│").split("│")]

    assert row("status") == [
        "≠",
        "status",
        "succeeded",
        "succeeded · infeasible",
        "succeeded · saturated",
    ]
    assert row("controller") == ["", "controller", "model_based", "model_based", "model_based"]
    assert row("constraints")[0] == "≠" and row("constraints")[3] == "torque_rms_max ≤ 1 N·m"
    assert row("robot")[0] == "≠" and row("robot")[4] == "custom: tau_max 200.0"
    assert row("K_P [SI]")[0] == "≠"  # each job's own gains
    assert "feasible (no constraints)" in row("feasibility")[2]
    listed = json.loads(run("result", *map(str, chosen), "--json").stdout)
    assert [job["id"] for job in listed] == chosen
    refused = run("result", *map(str, chosen), "--toml", "x.toml")
    assert refused.exit_code == 1 and "give one job id" in refused.stderr


def test_result_of_a_pareto_job_shows_its_knee_and_ends(jobs):
    ids, run = jobs
    front = json.loads(run("result", str(ids["pareto"]), "--json").stdout)
    assert front["feasible"]
    shown = run("result", str(ids["pareto"])).stdout
    rows = [line for line in shown.splitlines() if line.startswith("│") and ("lowest" in line or "knee" in line)]
    labels = [line.rstrip("│ ").split("│")[-1].strip() for line in rows]
    assert labels[0].startswith("lowest J") and labels[-1].endswith("lowest E") and any("knee" in x for x in labels)
    assert len(rows) <= 3 and "the knee's gains [SI] per joint (point" in shown
    every = run("result", str(ids["pareto"]), "--all").stdout
    count = int(every.split("Pareto front: ")[1].split(" point")[0])
    points = [line for line in every.split("Pareto front: ")[1].splitlines() if line.startswith("│")]
    assert len(points) >= count >= len(rows)


def test_simulate_of_an_exported_file_reproduces_the_jobs_figures(jobs, tmp_path):
    ids, run = jobs
    for name in ("plain", "infeasible", "saturated"):
        path = tmp_path / f"{name}.toml"
        assert run("result", str(ids[name]), "--toml", str(path)).exit_code == 0
        document = tomllib.loads(path.read_text())
        assert document["format"] == 2 and document["job"] == ids[name]
        assert {"scenario", "objective", "robust", "validation"} <= set(document)
        job = json.loads(run("status", str(ids[name]), "--json").stdout)
        simulated = run("simulate", str(path), "--json")
        assert simulated.exit_code == 0, simulated.output
        answer = json.loads(simulated.stdout)
        result = job["result"]
        assert relative_difference(result["cost"], answer["figures"]["cost"]) <= 1e-9
        assert relative_difference(result["effort"], answer["figures"]["effort"]) <= 1e-9
        assert relative_difference(result["validation"]["mean"], answer["validation_cost"]) <= 1e-9
        assert answer["figures"]["feasible"] == result["feasible"]
        assert [c["figure"] for c in answer["compared"]] == ["J", "E", "validation J"]
        assert all(c["relative_difference"] <= 1e-9 for c in answer["compared"])
        assert [s["scenario"] for s in answer["scenarios"]] == scenario_labels(job["spec"])
        shown = run("simulate", str(path)).stdout
        assert "reproduces the file's figures (tolerance 1e-09)" in shown


def test_simulate_on_another_path_and_robot_with_plots(jobs, tmp_path):
    ids, run = jobs
    path = tmp_path / "plain.toml"
    run("result", str(ids["plain"]), "--toml", str(path))
    robot = tmp_path / "heavy.toml"
    robot.write_text("m_p = 150.0\n")
    plots = tmp_path / "plots"
    simulated = run(
        "simulate", str(path), "--trajectory", "sine", "--robot", str(robot), "--noise-std", "0", "--seed", "7",
        "--plot", str(plots), "--json",
    )  # fmt: skip
    assert simulated.exit_code == 0, simulated.output
    answer = json.loads(simulated.stdout)
    assert answer["spec"]["scenario"]["trajectory"] == "sine" and answer["spec"]["scenario"]["robot"] == {"m_p": 150.0}
    assert answer["spec"]["scenario"]["seed"] == 7 and answer["compared"] == []  # other scenarios: nothing to compare
    assert (plots / "tracking.png").stat().st_size > 20_000 and (plots / "torque.png").stat().st_size > 20_000
    broken = tmp_path / "none.toml"
    broken.write_text("cost = 1.0\n")
    refused = run("simulate", str(broken))
    assert refused.exit_code == 1 and "has no [gains] table" in refused.stderr
